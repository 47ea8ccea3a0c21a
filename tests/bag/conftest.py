"""Fixtures for the bag tests: one Jazzy+nh_msgs typestore and one recorded sample bag."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import pytest
from bag_samples import make_typestore
from bag_testdata import Sent, write_sample_bag


class Sample(NamedTuple):
    path: Path
    sent: list[Sent]


@pytest.fixture(scope="session")
def store() -> object:
    return make_typestore()


@pytest.fixture(scope="session")
def sample(tmp_path_factory: pytest.TempPathFactory, store: object) -> Sample:
    """3 s x 500 Hz x 5 topics (7500 messages) in ~30 chunks of 64 KiB."""
    path = tmp_path_factory.mktemp("bag") / "sample.mcap"
    return Sample(path, write_sample_bag(path, store))
