"""Where a bag's data is: a rosbag2 bag directory, a run directory or one ``.mcap`` file.

``ros2 bag record -s mcap -o NAME`` writes a *bag directory* ``NAME/`` holding
``metadata.yaml`` (``rosbag2_bagfile_information``, rosbag2_storage ``metadata_io.cpp``)
and the storage file ``NAME_0.mcap`` (rosbag2_cpp's ``<dir name>_<split index>``).  A
graph run writes ``<run>/bag/`` that way, with its summaries, logs and figures beside
the bag directory, not inside it.  The project's tools take any of:

* an ``.mcap`` file (also one from a bag directory, or a lone file);
* a bag directory: the file its ``metadata.yaml`` lists first (``relative_file_paths``),
  or, without ``metadata.yaml`` (a killed recorder), the one ``.mcap`` in it;
* a run directory: its ``bag/`` bag directory, else the one ``.mcap`` it holds (runs
  recorded before the bag directory layout have ``run.mcap``).
"""

from __future__ import annotations

import os
from pathlib import Path

import yaml

METADATA_FILE = "metadata.yaml"
RUN_BAG_DIR = "bag"
TOP_KEY = "rosbag2_bagfile_information"


def storage_file_name(bag_dir: str | os.PathLike[str], index: int = 0) -> str:
    """rosbag2's name for the ``index``-th storage file of a bag directory."""
    return f"{Path(bag_dir).name}_{index}.mcap"


def read_metadata_yaml(bag_dir: str | os.PathLike[str]) -> dict | None:
    """The ``rosbag2_bagfile_information`` map of ``bag_dir/metadata.yaml`` (None if absent).

    Raises ValueError when the file exists but is not a rosbag2 metadata file.
    """
    path = Path(bag_dir) / METADATA_FILE
    if not path.is_file():
        return None
    try:
        node = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: not readable YAML ({exc})") from None
    if not isinstance(node, dict) or not isinstance(node.get(TOP_KEY), dict):
        raise ValueError(f"{path}: no '{TOP_KEY}' map")
    return node[TOP_KEY]


def _single_mcap(directory: Path) -> Path | None:
    files = sorted(p for p in directory.glob("*.mcap") if p.is_file())
    if len(files) > 1:
        raise FileNotFoundError(f"{directory}: {len(files)} .mcap files and no metadata.yaml "
                                "saying which one is the bag")
    return files[0] if files else None


def resolve_mcap(path: str | os.PathLike[str]) -> Path:
    """The ``.mcap`` file behind a file, bag directory or run directory path."""
    path = Path(path)
    if not path.is_dir():
        return path  # a file (or a missing path: the caller's open reports it)
    try:
        meta = read_metadata_yaml(path)
    except ValueError:
        meta = None  # a damaged metadata.yaml: fall back to the file in the directory
    if meta is not None:
        names = meta.get("relative_file_paths") or [f.get("path") for f in meta.get("files") or []]
        for name in names:
            if isinstance(name, str) and (path / name).is_file():
                return path / name
    found = _single_mcap(path)
    if found is not None:
        return found
    if (path / RUN_BAG_DIR).is_dir():
        return resolve_mcap(path / RUN_BAG_DIR)
    raise FileNotFoundError(f"{path}: no bag here (no metadata.yaml, no .mcap file, no "
                            f"{RUN_BAG_DIR}/ directory)")


def bag_directory(path: str | os.PathLike[str]) -> Path | None:
    """The rosbag2 bag directory that holds ``path``'s data (None for a lone file)."""
    mcap = resolve_mcap(path)
    parent = mcap.parent
    return parent if (parent / METADATA_FILE).is_file() else None


def bag_label(path: str | os.PathLike[str]) -> str:
    """A short name for a bag in tables: the run's directory name for ``<run>/bag``."""
    path = Path(path)
    mcap = resolve_mcap(path) if path.is_dir() else path
    if mcap.parent.name == RUN_BAG_DIR and mcap.name == storage_file_name(mcap.parent):
        return mcap.parent.parent.name or mcap.stem
    if (mcap.parent / METADATA_FILE).is_file():
        return mcap.parent.name
    return mcap.stem
