"""SIGINT/SIGTERM -> clean shutdown of every context, as rclpy's signal handler does.

A Python signal handler only runs when the main thread returns to the interpreter,
but the main thread usually sits inside ``dds_waitset_wait`` with the GIL released.
So, like rclpy's deferred handler thread, a small watcher thread reads the
interpreter's wakeup fd, shuts the contexts down (which triggers the executors' guard
conditions) and the waiting thread returns at once. The Python-level handler then
chains to the previous handler: SIGINT still raises KeyboardInterrupt, SIGTERM (whose
previous handler is the default) just ends ``spin`` with ExternalShutdownException.

Python runs a signal's handler in the main thread between two bytecodes -- also in
Python code that a C extension calls back. cyclonedds' ``ddspy_take`` builds each
sample's ``SampleInfo`` (a dataclass: Python code) and does not check the result: a
KeyboardInterrupt raised there becomes a NULL it dereferences, and the node dies with
SIGSEGV (seen twice in CI: a node stopped by SIGINT while it was taking samples). So
the runtime's handlers, and any made :func:`deferrable`, wait while the main thread is
inside the binding (``inside_binding.depth`` > 0) and run once it is back
(:func:`run_deferred`).

The executor also runs each callback whole, as rclcpp does: the first SIGINT/SIGTERM
that arrives during a callback waits for it to return (``inside_callback.depth`` > 0),
so a callback's publish and its bookkeeping (counts the nodes' summaries report, which
the graph's recording check compares with the bag) are never split by the stop. The
contexts are shut down at once all the same (the watcher thread). A second signal
while the first waits interrupts the callback: a callback that never returns can still
be stopped with a second Ctrl-C.
"""

from __future__ import annotations

import os
import signal
import threading
import weakref
from typing import Any

__all__ = ["deferrable", "inside_binding", "inside_callback", "install", "register",
           "run_deferred"]

_lock = threading.Lock()
_installed = False
_contexts: weakref.WeakSet = weakref.WeakSet()
_previous: dict[int, Any] = {}
_HANDLED = (signal.SIGINT, signal.SIGTERM)


def register(context: Any) -> None:
    """Shut ``context`` down on SIGINT/SIGTERM (installs the handlers on first use)."""
    _contexts.add(context)
    install()


def _shutdown_all() -> None:
    for ctx in list(_contexts):
        ctx._signal_shutdown()


class _BindingDepth(threading.local):
    depth = 0


#: ``inside_binding.depth`` > 0 while this thread is in a cyclonedds call that calls
#: Python back (raw_io's take): a handler that raised there would crash the binding.
inside_binding = _BindingDepth()
#: ``inside_callback.depth`` > 0 while the executor runs a callback in this thread: the
#: first signal waits for it to return (module docstring).
inside_callback = _BindingDepth()
#: handlers (and their arguments) that arrived while the main thread was inside
deferred: list[tuple[Any, int, Any]] = []


def deferrable(handler: Any) -> Any:
    """``handler`` as a signal handler that waits until the main thread has left the
    binding (module docstring) before it runs (and raises, if it does)."""

    def deferring(signum: int, frame: Any) -> None:
        if inside_binding.depth or (inside_callback.depth and not deferred):
            deferred.append((handler, signum, frame))
            return
        deferred.clear()  # a second signal during a callback: run now, once
        handler(signum, frame)

    return deferring


def run_deferred() -> None:
    """Run the handlers that waited (in arrival order), in the main thread once it is out
    of the binding and of any callback; the binding wrappers and the executor call this
    after each call when any wait."""
    if threading.current_thread() is not threading.main_thread():
        return  # signal handlers belong to the main thread
    while deferred and not inside_binding.depth and not inside_callback.depth:
        handler, signum, frame = deferred.pop(0)
        handler(signum, frame)


def _chain(signum: int, frame: Any) -> None:
    _shutdown_all()
    previous = _previous.get(signum)
    if callable(previous):
        previous(signum, frame)


_handler = deferrable(_chain)


def _watch(fd: int) -> None:
    while True:
        try:
            data = os.read(fd, 64)
        except OSError:
            return
        if not data:
            return
        if any(b in _HANDLED for b in data):
            _shutdown_all()


def install() -> bool:
    """Install the handlers (main thread only); returns True if the wake-up path is active."""
    global _installed
    with _lock:
        if _installed:
            return True
        if threading.current_thread() is not threading.main_thread():
            return False
        read_fd, write_fd = os.pipe()
        os.set_blocking(write_fd, False)
        old_fd = signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
        if old_fd != -1:  # someone else (asyncio?) owns the wakeup fd: leave it alone
            signal.set_wakeup_fd(old_fd)
            os.close(read_fd)
            os.close(write_fd)
            watcher = False
        else:
            threading.Thread(
                target=_watch, args=(read_fd,), name="nh_dds_signals", daemon=True
            ).start()
            watcher = True
        for sig in _HANDLED:
            _previous[sig] = signal.getsignal(sig)
            signal.signal(sig, _handler)
        _installed = True
        return watcher
