"""Put this directory on PYTHONPATH to run unmodified rclpy programs on nh_dds_runtime.

    PYTHONPATH=src/nh_dds_runtime/nh_dds_runtime/shim ./nh python prog.py

Python imports ``sitecustomize`` at start-up; this one installs the import hook of
``nh_dds_runtime.rclpy_shim`` (which leaves a real rclpy alone unless NH_RCLPY_SHIM=1)
and then runs the ``sitecustomize`` this one hides, if there is one.
"""

import importlib.machinery
import importlib.util
import os
import sys


def _install() -> None:
    try:
        from nh_dds_runtime.rclpy_shim import install
    except ImportError as exc:
        print(f"[nh_dds_runtime] rclpy shim not installed: {exc}", file=sys.stderr)
        return
    install()


def _chain() -> None:
    here = os.path.dirname(os.path.abspath(__file__))
    others = [p for p in sys.path if os.path.abspath(p or os.curdir) != here]
    spec = importlib.machinery.PathFinder.find_spec("sitecustomize", others)
    if spec is not None and spec.loader is not None and spec.origin != __file__:
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)


_install()
_chain()
