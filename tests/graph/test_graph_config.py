"""GraphRun refuses what no node could run with, before any process starts."""

from __future__ import annotations

import pytest
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_dds_runtime.network import MAX_DOMAIN_ID, NetworkConfigError


@pytest.mark.parametrize("domain_id", [-1, MAX_DOMAIN_ID + 1, True])
def test_a_domain_id_out_of_range_is_refused(domain_id, tmp_path) -> None:
    with pytest.raises(NetworkConfigError, match="out of range"):
        GraphRun(system="car", run_dir=tmp_path, params_file=CONFIG_DIR / "car.yaml",
                 domain_id=domain_id)


@pytest.mark.parametrize("domain_id", [None, 0, MAX_DOMAIN_ID])
def test_a_domain_id_in_range_is_kept(domain_id, tmp_path) -> None:
    run = GraphRun(system="car", run_dir=tmp_path, params_file=CONFIG_DIR / "car.yaml",
                   domain_id=domain_id)
    assert run.domain_id == domain_id


def test_the_cli_refuses_the_same_domain_ids() -> None:
    import argparse

    from nh_bringup.graph import _domain_id

    assert _domain_id("7") == 7
    for text, needle in ((str(MAX_DOMAIN_ID + 1), "out of range"), ("x1", "not an integer")):
        with pytest.raises(argparse.ArgumentTypeError, match=needle):
            _domain_id(text)


def test_the_cli_composes_in_process_unless_asked_not_to(tmp_path) -> None:
    from nh_bringup.graph import graph_run_from_args, parse_args

    for flags, expected in (([], True), (["--no-intra-process"], False)):
        run = graph_run_from_args(parse_args(["--compose", "--run-dir", str(tmp_path),
                                              *flags]))
        assert run.compose and run.intra_process is expected
