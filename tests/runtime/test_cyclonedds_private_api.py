"""The private cyclonedds calls the runtime relies on are still there and still behave.

The ROS-free runtime uses six things cyclonedds (PyPI) does not promise to keep:

* ``cyclonedds._clayer.ddspy_write(writer._ref, bytes)`` -- write serialized CDR bytes
  as they are (publishing ``bytes``, the recorder's and replay's raw path);
* ``cyclonedds._clayer.ddspy_take(reader._ref, mask, n)`` -- take serialized samples with
  their SampleInfo (``valid_data``, ``source_timestamp``: the bag's publish_time);
* ``cyclonedds.idl._main.IdlMeta`` -- the metaclass that builds an ``IdlStruct`` class
  from a computed namespace (message classes generated from .msg definitions);
* ``cyclonedds.idl._support.Endianness`` -- the byte order of the generated codecs;
* ``WaitSet._waitset_wait`` and ``WaitSet.attached`` -- which attached conditions
  triggered (the executor takes only from readers that have data);
* ``DataWriter._get_matched_subscriptions`` / ``DataReader._get_matched_publications``
  (the C calls under the public getters, whose list overruns its buffer when a match
  arrives between its two calls: ``raw_io.matched_handles``).

Supported: cyclonedds 11.0.1 (requirements.lock; the README's "Running without ROS"
says so). Each test below names what changed when one of these goes away, so an
upgrade fails here with a sentence instead of deep inside a graph run.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import time
import warnings

import pytest

SUPPORTED = ("11.0.1",)
INSTALLED = importlib.metadata.version("cyclonedds")


def _private(module: str, name: str):
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        pytest.fail(f"cyclonedds {INSTALLED}: module {module} is gone ({exc}); the runtime "
                    f"needs {module}.{name} (supported: cyclonedds {', '.join(SUPPORTED)})")
    if not hasattr(mod, name):
        pytest.fail(f"cyclonedds {INSTALLED}: {module}.{name} no longer exists; the runtime "
                    f"relies on it (supported: cyclonedds {', '.join(SUPPORTED)})")
    return getattr(mod, name)


def test_pinned_version_is_the_supported_one() -> None:
    """The pin in requirements.lock is a version this file supports (and the README
    names); an installed other version only warns: the tests below say if it works."""
    from pathlib import Path

    lock = (Path(__file__).resolve().parents[2] / "requirements.lock").read_text()
    pinned = [line.split("==", 1)[1].strip() for line in lock.splitlines()
              if line.startswith("cyclonedds==")]
    assert pinned and pinned[0] in SUPPORTED, (pinned, SUPPORTED)
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert f"cyclonedds {pinned[0]}" in readme.replace("\n", " "), "README names no version"
    if INSTALLED not in SUPPORTED:
        warnings.warn(f"cyclonedds {INSTALLED} is not a tested version ({SUPPORTED}); the "
                      "private-API tests in this file say whether it still works", stacklevel=1)


def test_idl_private_names_exist() -> None:
    idl_meta = _private("cyclonedds.idl._main", "IdlMeta")
    endianness = _private("cyclonedds.idl._support", "Endianness")
    from cyclonedds.idl import IdlStruct

    assert isinstance(idl_meta, type) and isinstance(IdlStruct, idl_meta), (
        f"cyclonedds {INSTALLED}: IdlStruct's metaclass is no longer idl._main.IdlMeta")
    for member in ("Little", "Big"):
        assert hasattr(endianness, member), (
            f"cyclonedds {INSTALLED}: idl._support.Endianness has no {member}")


def test_raw_write_and_take_round_trip(domain_id: int) -> None:
    """ddspy_write sends CDR bytes unchanged; ddspy_take returns (bytes, SampleInfo) with
    valid_data and a source timestamp."""
    ddspy_take = _private("cyclonedds._clayer", "ddspy_take")
    ddspy_write = _private("cyclonedds._clayer", "ddspy_write")
    from cyclonedds.core import InstanceState, SampleState, ViewState
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from nh_dds_runtime.interfaces import import_message
    from nh_dds_runtime.network import localhost_config

    String = import_message("std_msgs/msg/String")  # noqa: N806
    domain = Domain(domain_id, localhost_config())
    participant = DomainParticipant(domain_id)
    try:
        topic = Topic(participant, "rt/private_api_check", String)
        qos = Qos(Policy.Reliability.Reliable(max_blocking_time=100_000_000),
                  Policy.History.KeepAll, Policy.DataRepresentation(use_cdrv0_representation=True))
        reader = DataReader(participant, topic, qos=qos)
        writer = DataWriter(participant, topic, qos=qos)
        for entity in (reader, writer):
            assert hasattr(entity, "_ref"), (
                f"cyclonedds {INSTALLED}: {type(entity).__name__} has no _ref handle")
        data = String(data="private api").serialize()
        data += b"\0" * (-len(data) % 4)
        before = time.time_ns()
        ret = ddspy_write(writer._ref, data)
        assert isinstance(ret, int) and ret >= 0, (
            f"cyclonedds {INSTALLED}: ddspy_write(ref, bytes) returned {ret!r}")
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        samples: list = []
        deadline = time.monotonic() + 10.0
        while not samples and time.monotonic() < deadline:
            got = ddspy_take(reader._ref, mask, 16)
            assert isinstance(got, list | int), (
                f"cyclonedds {INSTALLED}: ddspy_take returned {type(got).__name__}")
            if isinstance(got, list):
                samples = [s for s in got if s[1].valid_data]
            time.sleep(0.01)
        assert samples, f"cyclonedds {INSTALLED}: nothing taken with ddspy_take in 10 s"
        raw, info = samples[0]
        assert String.deserialize(bytes(raw)).data == "private api", (
            f"cyclonedds {INSTALLED}: ddspy_take no longer returns the serialized sample")
        assert hasattr(info, "source_timestamp"), (
            f"cyclonedds {INSTALLED}: SampleInfo has no source_timestamp (bag publish_time)")
        assert before - 1_000_000_000 < info.source_timestamp < time.time_ns() + 1_000_000_000
    finally:
        del participant, domain


def test_wait_set_reports_which_conditions_triggered(domain_id: int) -> None:
    """WaitSet keeps ``attached`` as (entity, c_int) pairs, attaches with the c_int's
    address, and ``_waitset_wait`` fills the triggered attachments: the executor takes
    only from readers that have data (raw_io.wait_triggered)."""
    waitset_cls = _private("cyclonedds.core", "WaitSet")
    assert hasattr(waitset_cls, "_waitset_wait"), (
        f"cyclonedds {INSTALLED}: WaitSet._waitset_wait is gone; raw_io.wait_triggered "
        "needs it (else the executor must take from every reader)")
    from cyclonedds.core import GuardCondition, ReadCondition, WaitSet
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from nh_dds_runtime.interfaces import import_message
    from nh_dds_runtime.network import localhost_config
    from nh_dds_runtime.raw_io import ANY_STATE, TriggerList, take_all, wait_triggered

    String = import_message("std_msgs/msg/String")  # noqa: N806
    domain = Domain(domain_id, localhost_config())
    participant = DomainParticipant(domain_id)
    try:
        qos = Qos(Policy.Reliability.Reliable(max_blocking_time=100_000_000),
                  Policy.History.KeepAll, Policy.DataRepresentation(use_cdrv0_representation=True))
        topics = [Topic(participant, f"rt/trigger_check_{i}", String) for i in range(2)]
        readers = [DataReader(participant, t, qos=qos) for t in topics]
        conds = [ReadCondition(r, ANY_STATE) for r in readers]
        guard = GuardCondition(participant)
        ws = WaitSet(participant)
        for entity in (*conds, guard):
            ws.attach(entity)
        assert isinstance(ws.attached, list) and len(ws.attached) == 3, (
            f"cyclonedds {INSTALLED}: WaitSet.attached is not the (entity, arg) list")
        triggers = TriggerList(ws)
        assert wait_triggered(ws, 1_000_000, triggers) == []  # a timeout: nothing
        writer = DataWriter(participant, topics[1], qos=qos)
        writer.write(String(data="x"))
        found = wait_triggered(ws, 10_000_000_000, triggers)
        assert found is not None and [id(e) for e in found] == [id(conds[1])], (
            f"cyclonedds {INSTALLED}: the wait no longer names the triggered condition: "
            f"{found!r}")
        assert take_all(readers[1]._ref, "check")
        guard.set(True)
        found = wait_triggered(ws, 10_000_000_000, triggers)
        assert found is not None and [id(e) for e in found] == [id(guard)], found
    finally:
        del participant, domain


def test_matched_handles_lists_every_match(domain_id: int) -> None:
    """``raw_io.matched_handles`` returns the handles the public getters return, also for
    more matches than its first buffer holds (8), and for none."""
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from nh_dds_runtime.interfaces import import_message
    from nh_dds_runtime.network import localhost_config
    from nh_dds_runtime.raw_io import matched_handles

    for entity, name in (("DataWriter", "_get_matched_subscriptions"),
                         ("DataReader", "_get_matched_publications")):
        cls = _private(f"cyclonedds.{'pub' if entity == 'DataWriter' else 'sub'}", entity)
        assert hasattr(cls, name), (
            f"cyclonedds {INSTALLED}: {entity}.{name} is gone; raw_io.matched_handles needs it")
    String = import_message("std_msgs/msg/String")  # noqa: N806
    domain = Domain(domain_id, localhost_config())
    participant = DomainParticipant(domain_id)
    try:
        topic = Topic(participant, "rt/matched_handles_check", String)
        writer = DataWriter(participant, topic)
        assert matched_handles(writer) == []
        readers = [DataReader(participant, topic) for _ in range(11)]
        deadline = time.monotonic() + 10.0
        while len(writer.get_matched_subscriptions()) < 11 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sorted(matched_handles(writer)) == sorted(writer.get_matched_subscriptions())
        assert len(matched_handles(writer)) == 11
        assert matched_handles(readers[0]) == readers[0].get_matched_publications() != []
    finally:
        del participant, domain


def test_matched_handles_survives_a_match_between_its_calls() -> None:
    """Cyclone returns the number of matches now, which may exceed the buffer passed
    (a reader matched meanwhile): the binding's getter then raised IndexError inside a
    service's response and stopped the node. matched_handles asks again, larger."""
    from nh_dds_runtime.raw_io import matched_handles

    class GrowingEntity:  # the C call's contract, with 20 matches appearing at once
        _ref = 1
        calls: list[int] = []

        def _get_matched_publications(self, ref, buffer, size):  # noqa: ANN001, ANN202
            self.calls.append(size)
            count = 3 if len(self.calls) == 1 else 20
            for i in range(min(count, size)):
                buffer[i] = 100 + i
            return count

    seam = GrowingEntity()  # not a DataWriter: asked for its matched writers
    assert matched_handles(seam) == [100, 101, 102]
    handles = matched_handles(seam)
    assert handles == list(range(100, 120)), handles
    assert seam.calls == [8, 8, 28]  # asked again with room for all 20
