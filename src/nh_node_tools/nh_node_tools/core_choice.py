"""The ``core`` parameter (``compiled_core`` in common_parameters.yaml): which of a
node's two cores runs, the pure Python one or its one-state path compiled by numba
(``nh_plant.compiled_core``, ``nh_kinematic_stabilizer.compiled_core``)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from nh_node_tools.node_tools import ParameterError


def chosen_core(node: Any, values: Mapping[str, Any], python_core: Any,
                compiled: Callable[[Any], Any]) -> Any:
    """The core the ``core`` parameter names (``compiled_core`` in
    common_parameters.yaml): ``python_core``, or ``compiled(python_core)``, its one-state
    path compiled (built here, at start-up, not at the first message). Without numba:
    ParameterError (exit code 2) saying so."""
    if values["core"] != "compiled":
        return python_core
    try:
        core = compiled(python_core)
    except ImportError as exc:
        raise ParameterError(f"parameter 'core': {exc}") from None
    how = "loaded from the disk cache" if core.loaded_from_cache else "compiled"
    node.get_logger().info(f"core: compiled ({how} in {core.build_s:.2f} s)")
    return core


__all__ = ["chosen_core"]
