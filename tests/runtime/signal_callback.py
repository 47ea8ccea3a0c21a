"""A node whose timer callback runs long, stopped by SIGINT while it runs
(tests/runtime/test_signals_in_take.py).

    python signal_callback.py MODE      MODE: finish | stuck

Prints ``in callback`` once the callback runs. ``finish``: the callback runs until it
sees the stop (the context shut down, as the signal watcher does at once), then counts
its last step and returns; ``stuck``: it never returns by itself, and prints
``signal waiting`` once the first signal waits for it. At the end the program prints
``stopped <KeyboardInterrupt raised> <steps counted> <callback finished>``.
"""

from __future__ import annotations

import sys
import time

from nh_dds_runtime.seam import Node, rclpy

from nh_dds_runtime import signals


def main() -> None:
    mode = sys.argv[1]
    rclpy.init(args=[])
    node = Node("signal_callback")
    steps = [0]
    finished = [False]

    def long_callback() -> None:
        print("in callback", flush=True)
        announced = False
        while mode == "stuck" or rclpy.ok():
            if signals.deferred and not announced:
                print("signal waiting", flush=True)
                announced = True
            time.sleep(0.001)
        steps[0] += 1  # the bookkeeping a stop must not split from the work
        finished[0] = True

    node.create_timer(0.01, long_callback)
    interrupted = False
    try:
        while True:
            rclpy.spin_once(node, timeout_sec=1.0)
    except KeyboardInterrupt:
        interrupted = True
    print(f"stopped {int(interrupted)} {steps[0]} {int(finished[0])}", flush=True)


if __name__ == "__main__":
    main()
