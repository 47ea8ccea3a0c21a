"""A process that takes samples in a tight loop while a timer signal fires every 200 us
and its handler raises (tests/runtime/test_signals_in_take.py).

    python signal_taker.py MODE SECONDS     MODE: raw | deferred | sigint

- ``raw``: the handler as it is, the binding's take called directly;
- ``deferred``: the handler made ``signals.deferrable``, the runtime's ``take_all``;
- ``sigint``: no timer: the node takes until SIGINT (the runtime's own handler) stops
  it; prints ``taking`` once samples flow.

Prints ``survived <handler calls> <takes>`` at the end (``raw`` is expected to die);
``takes`` counts the binding's takes that returned (a round whose take a tick then
interrupted still took: on a slow machine every round is ticked).
"""

from __future__ import annotations

import signal
import sys
import time

from cyclonedds._clayer import ddspy_take
from nh_dds_runtime.seam import ExternalShutdownException, Node, QoSProfile, import_message, rclpy

from nh_dds_runtime import raw_io, signals


class Tick(Exception):
    """What the timer's handler raises."""


def main() -> None:
    mode, seconds = sys.argv[1], float(sys.argv[2])
    rclpy.init(args=[])
    node = Node("signal_taker")
    Array = import_message("std_msgs/msg/Float64MultiArray")
    qos = QoSProfile(depth=1000)
    pub = node.create_publisher(Array, "/signal_taker_burst", qos)
    sub = node.create_subscription(Array, "/signal_taker_burst", lambda m: None, qos)
    reader = sub._reader._ref
    msg = Array(data=[1.0, 2.0])
    calls = [0]
    armed = [False]  # the handler raises only inside a take (where it is caught)

    def raiser(signum: int, frame: object) -> None:
        if armed[0]:
            calls[0] += 1
            raise Tick()

    returned = [0]

    def counted_take(*args: object) -> object:
        batch = ddspy_take(*args)
        returned[0] += 1
        return batch

    raw_io.ddspy_take = counted_take  # take_all looks it up in its module on every call
    take = ((lambda: counted_take(reader, raw_io.ANY_STATE, raw_io.TAKE_BATCH)) if mode == "raw"
            else (lambda: raw_io.take_all(reader, "burst")))

    def one_round() -> None:
        for _ in range(200):  # delivered at once into the local reader
            pub.publish(msg)
        armed[0] = mode != "sigint"  # a tick raises only while the samples are taken
        take()

    if mode != "sigint":
        handler = signals.deferrable(raiser) if mode == "deferred" else raiser
        signal.signal(signal.SIGALRM, handler)
        signal.setitimer(signal.ITIMER_REAL, 0.0002, 0.0002)
    rounds = 0  # rounds that no tick interrupted
    end = time.monotonic() + seconds
    try:
        while (rclpy.ok() if mode == "sigint" else time.monotonic() < end):
            try:
                one_round()
                rounds += 1
            except Tick:
                pass
            finally:
                armed[0] = False
            if rounds == 1 and mode == "sigint":
                print("taking", flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    signal.setitimer(signal.ITIMER_REAL, 0.0)
    print(f"survived {calls[0]} {returned[0]}", flush=True)


if __name__ == "__main__":
    main()
