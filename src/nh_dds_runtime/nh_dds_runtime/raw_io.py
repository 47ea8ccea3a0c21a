"""Serialized samples in and out of Cyclone readers and writers.

Publishers, subscriptions, services and clients move CDR bytes (with the 4-byte
encapsulation header) themselves: the runtime's generated codec is faster than the
Python binding's serializer, and service samples carry rmw's request header in front
of the message, which no IDL type describes.

Private cyclonedds API, isolated here: ``cyclonedds._clayer.ddspy_write`` and
``ddspy_take`` (the binding's own raw write/take under ``DataWriter.write`` and
``DataReader.take``), the wait set's ``_waitset_wait`` with its list of triggered
attachments, which ``WaitSet.wait`` does not pass on (:func:`wait_triggered`), and the
entities' ``_get_matched_subscriptions`` / ``_get_matched_publications`` under
:func:`matched_handles` (the binding's own list overruns its buffer when a match
arrives between its two calls, see there).
"""

from __future__ import annotations

import ctypes
from typing import Any

from cyclonedds._clayer import ddspy_take, ddspy_write
from cyclonedds.core import DDSException, InstanceState, SampleState, ViewState, WaitSet
from cyclonedds.internal import dds_c_t
from cyclonedds.pub import DataWriter

from .signals import deferred as _deferred_handlers
from .signals import inside_binding as _inside
from .signals import run_deferred

__all__ = ["ANY_STATE", "TriggerList", "matched_handles", "pad", "take_all",
           "wait_triggered", "write"]

ANY_STATE = SampleState.Any | ViewState.Any | InstanceState.Any
TAKE_BATCH = 256
# Cyclone wants serialized payloads padded to a multiple of 4 (as rmw_cyclonedds' are).
_PAD = (b"", b"\0\0\0", b"\0\0", b"\0")


def pad(data: bytes) -> bytes:
    """``data`` padded to a multiple of 4 bytes (itself if it is one already)."""
    return data + _PAD[len(data) & 3]


def write(writer_ref: int, data: bytes, what: str) -> None:
    """Write one serialized sample (padded to 4 bytes); ``what`` names it in errors."""
    ret = ddspy_write(writer_ref, pad(data))
    if ret < 0:
        raise DDSException(ret, f"Occurred while writing {what}")


def take_all(reader_ref: int, what: str, quiet: bool = False) -> list[tuple[bytes, Any]]:
    """Every valid sample now in the reader: (serialized bytes, sample info). A failed
    take raises unless ``quiet`` (the reader is being destroyed). Signal handlers wait
    until ``ddspy_take`` has returned (it calls Python back and would crash on an
    exception raised there: nh_dds_runtime.signals)."""
    out: list[tuple[bytes, Any]] = []
    while True:
        _inside.depth += 1
        try:
            batch = ddspy_take(reader_ref, ANY_STATE, TAKE_BATCH)
        finally:
            _inside.depth -= 1
            if _deferred_handlers:
                run_deferred()
        if isinstance(batch, int):
            if batch < 0 and not quiet:
                raise DDSException(batch, f"Occurred while taking from {what}")
            return out
        for item in batch:  # (a loop: usually one sample, a generator costs more)
            if item[1].valid_data:
                out.append(item)
        if len(batch) < TAKE_BATCH:
            return out


_HANDLES = ctypes.POINTER(dds_c_t.instance_handle)


def matched_handles(entity: Any) -> list[int]:
    """Instance handles of the endpoints matched with a writer (its readers) or a reader
    (its writers), as ``get_matched_subscriptions`` / ``get_matched_publications``.

    Why not those: they ask Cyclone for the count, then for that many handles, and read
    as many as the second call returns -- which is the count *now*, larger than their
    buffer if a reader matched in between (a ``ros2`` command starting while a service
    answers another). That raised IndexError inside a service's response and stopped the
    node. Here the buffer grows until it holds every handle Cyclone reports.
    """
    get = (entity._get_matched_subscriptions if isinstance(entity, DataWriter)
           else entity._get_matched_publications)
    size = 8
    while True:
        handles = (dds_c_t.instance_handle * size)()
        count = get(entity._ref, ctypes.cast(handles, _HANDLES), size)
        if count < 0:
            raise DDSException(count, f"Occurred when getting the matches of {entity!r}")
        if count <= size:
            return handles[:count]
        size = count + 8


class TriggerList:
    """Room for the attachments ``dds_waitset_wait`` reports triggered, and which entity
    each one is: the executor then takes only from readers that have data (an empty
    take costs as much as a full one, and a node has a dozen readers).

    ``WaitSet.attach`` passes the address of a ``c_int`` it keeps as the attachment
    argument, so that address names the entity.  Build one after every change of what
    is attached.
    """

    def __init__(self, waitset: WaitSet) -> None:
        attached = list(waitset.attached)
        self.entities: dict[int, Any] = {ctypes.addressof(arg): e for e, arg in attached}
        self.slots = (ctypes.c_void_p * (len(attached) + 1))()


def wait_triggered(waitset: WaitSet, timeout_ns: int, into: TriggerList) -> list[Any] | None:
    """Wait like ``WaitSet.wait``; the entities that triggered (none on a timeout), or
    None if more triggered than ``into`` has room for (then look at every entity)."""
    slots = into.slots
    n = waitset._waitset_wait(waitset._ref, slots, len(slots), timeout_ns)
    if n < 0:
        raise DDSException(n, f"Occurred while waiting in {waitset!r}")
    if n > len(slots):
        return None
    return list(map(into.entities.get, slots[:n]))
