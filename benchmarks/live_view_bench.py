"""What the live view costs: a realtime graph with ``--live`` and one viewer on every topic.

The viewer is a Foxglove WebSocket client in this process (websocket-client, subprotocol
``foxglove.sdk.v1``, as Foxglove and Lichtblick connect) that subscribes to every
channel and reads every frame for the whole run. The figure is the bridge process's CPU
from its first frame to its last (``active_cpu_fraction``: every thread, the SDK's server
included), next to the frames it served. Part of ``benchmarks/graph_bench.py``.
"""

from __future__ import annotations

import json
import re
import tempfile
import threading
import time
from pathlib import Path

import targets
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_supervisor import run_graph

#: The issue's target for the bridge: less than this fraction of one core.
TARGET_CPU = targets.LIVE_VIEW.bound


def _viewer(log: Path, stop: threading.Event, out: dict) -> None:
    import websocket

    deadline = time.monotonic() + 60
    port = None
    while port is None and time.monotonic() < deadline and not stop.is_set():
        if log.exists():
            m = re.search(r"ws://127\.0\.0\.1:(\d+)", log.read_text(errors="replace"))
            port = int(m.group(1)) if m else None
        time.sleep(0.1)
    if port is None:
        out["error"] = "the bridge never listened"
        return
    ws = websocket.create_connection(f"ws://127.0.0.1:{port}", timeout=2,
                                     subprotocols=["foxglove.sdk.v1"])
    frames = 0
    subscribed = False
    t0 = None
    while not stop.is_set():
        try:
            msg = ws.recv()
        except websocket.WebSocketTimeoutException:
            continue
        except (websocket.WebSocketConnectionClosedException, OSError):
            break
        if isinstance(msg, str) and not subscribed:
            op = json.loads(msg)
            if op.get("op") == "advertise":
                ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": c["id"], "channelId": c["id"]} for c in op["channels"]]}))
                subscribed = True
        elif isinstance(msg, bytes | bytearray) and msg[:1] == b"\x01":
            frames += 1
            t0 = t0 or time.monotonic()
    out["frames"] = frames
    out["frames_per_s"] = frames / (time.monotonic() - t0) if t0 else 0.0
    try:
        ws.close()
    except OSError:
        pass


def live_view_benchmark(seconds: float, domain_id: int, backend: str = "dds") -> dict:
    """One realtime two-wheel graph (no recorder) with the live view and one viewer."""
    names = ["plant", "kinematic_stabilizer", "adaptive_tracker", "foxglove_bridge"]
    with tempfile.TemporaryDirectory() as tmp:
        run = GraphRun(system="two_wheel", run_dir=Path(tmp), params_file=CONFIG_DIR /
                       "two_wheel.yaml", overrides=["system:=two_wheel", "mode:=realtime",
                                                    f"t_final:={seconds}"],
                       record=False, quiet=True, timeout=600.0, domain_id=domain_id,
                       backends=dict.fromkeys(names, backend), live=True, live_port=0)
        stop = threading.Event()
        viewer: dict = {}
        thread = threading.Thread(target=_viewer, args=(Path(tmp) / "foxglove_bridge.log",
                                                        stop, viewer), daemon=True)
        thread.start()
        try:
            code, summary = run_graph(run)
        finally:
            stop.set()
            thread.join(timeout=10)
    bridge = summary["nodes"].get("foxglove_bridge", {})
    plant = summary["nodes"].get("plant", {})
    return {"exit_code": code, "backend": backend, "seconds": seconds,
            "bridge_cpu_fraction": bridge.get("active_cpu_fraction"),
            "bridge_cpu_fraction_whole_process": bridge.get("cpu_fraction"),
            "sent": bridge.get("sent"), "received": bridge.get("received"),
            "viewer": viewer, "plant_missed_deadline_fraction":
                plant.get("missed_deadline_fraction"),
            "target_cpu_fraction": TARGET_CPU}


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--domain-id", type=int, default=219)
    ap.add_argument("--backend", default="dds", choices=("dds", "rclpy"))
    ns = ap.parse_args()
    print(json.dumps(live_view_benchmark(ns.seconds, ns.domain_id, ns.backend), indent=2))


if __name__ == "__main__":
    main()
