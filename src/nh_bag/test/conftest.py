"""Fixtures for the bag tests: one Jazzy+nh_msgs typestore and one recorded sample bag."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import pytest

if TYPE_CHECKING:
    from bag_testdata import Sent

# The helpers are imported in the fixtures: they need rosbags and mcap (pip-only, see
# package.xml), which each test module requires first with pytest.importorskip, so that a
# Python without them skips the modules instead of failing to load this conftest.


class Sample(NamedTuple):
    path: Path
    sent: list[Sent]


@pytest.fixture(scope="session")
def store() -> object:
    from bag_samples import make_typestore

    return make_typestore()


@pytest.fixture(scope="session")
def sample(tmp_path_factory: pytest.TempPathFactory, store: object) -> Sample:
    """3 s x 500 Hz x 5 topics (7500 messages) in ~30 chunks of 64 KiB."""
    from bag_testdata import write_sample_bag

    path = tmp_path_factory.mktemp("bag") / "sample.mcap"
    return Sample(path, write_sample_bag(path, store))
