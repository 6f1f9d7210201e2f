"""SIGINT and SIGTERM as one interrupt, so that a run stops the same way for both.

Python turns SIGINT (Ctrl-C) into KeyboardInterrupt; SIGTERM (``kill``, a scheduler's
cancel, a container stop) ends the process at once by default, mid-write. Inside
:func:`interruptible` both raise :class:`Interrupted` (a KeyboardInterrupt) in the main
thread: the backends stop at the step they are on and keep what they recorded, the
log writer finishes the file with status ``interrupted``, and the command exits with the
shell's code for the signal, ``128 + signum`` (130 for SIGINT, 143 for SIGTERM), which
:func:`exit_code` gives.

A signal that comes inside :func:`deferred` (the log writer's records: an MCAP file whose
bookkeeping was cut between a write and its offset would finish with a wrong index) is
held, and raised when the outermost deferred block ends.

A signal that comes while numba or llvmlite runs (a kernel compiled, or loaded from the
cache, when a run first needs it; one of their finalisers) is held too: an exception
raised there, between an LLVM object's disposal and its Python wrapper's bookkeeping,
corrupts the heap (measured: SIGTERM 0-60 ms after a run's log opened, 3 of 100 runs died,
one of a double free, one of a segfault, one with a traceback from llvmlite's ``close``).
It is delivered again to the main thread every 5 ms (``_thread.interrupt_main``, from a
timer thread) until the main thread is out of their code, and raised there.

A signal that comes while a finaliser runs (a ``__del__``, a weakref callback) raises
inside it, and Python only prints such an exception: the interrupt would be lost and the
run go on. Inside :func:`interruptible` one swallowed that way is delivered again the same
way, and raised after the finaliser has returned.

Either delivery is dropped once the interruptible block it came in has ended (the handlers
before it are back).
"""

from __future__ import annotations

import _thread
import functools
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["Interrupted", "deferred", "exit_code", "interruptible", "signal_name"]

_HANDLED = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (``signum``)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class _State:
    received: int | None = None
    depth = 0  # nesting of deferred blocks
    pending: int | None = None  # a signal held until the deferred blocks end
    block: object | None = None  # the interruptible block the main thread is in


def exit_code(default: int = 130) -> int:
    """``128 + signum`` of the last signal :func:`interruptible` received, else ``default``
    (a KeyboardInterrupt raised by other means)."""
    return 128 + _State.received if _State.received is not None else default


def signal_name() -> str:
    """The name of the last signal received (``SIGINT``, ``SIGTERM``), or ``interrupt``."""
    return signal.Signals(_State.received).name if _State.received is not None else "interrupt"


_COMPILER = frozenset({"numba", "llvmlite"})
_AGAIN_S = 0.005  # how soon a signal held in the compiler's code is delivered again


def _handler(signum: int, frame: Any) -> None:
    _State.received = signum
    if _State.depth:
        _State.pending = signum
        return
    if _in_compiler(frame):
        threading.Timer(_AGAIN_S, _deliver, (_State.block, signum)).start()
        return
    raise Interrupted(signum)


def _in_compiler(frame: Any) -> bool:
    """Whether ``frame`` or a frame that called it runs numba's or llvmlite's code."""
    while frame is not None:
        if str(frame.f_globals.get("__name__", "")).partition(".")[0] in _COMPILER:
            return True
        frame = frame.f_back
    return False


@contextmanager
def deferred() -> Iterator[None]:
    """A block that a signal does not cut: one that comes inside is raised as
    :class:`Interrupted` when the outermost such block ends (in the main thread; elsewhere
    signals never interrupt anyway)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _State.depth += 1
    try:
        yield
    finally:
        _State.depth -= 1
        if not _State.depth and _State.pending is not None:
            signum, _State.pending = _State.pending, None
            raise Interrupted(signum)


@contextmanager
def interruptible() -> Iterator[None]:
    """While inside, SIGINT and SIGTERM raise :class:`Interrupted` in the main thread (a
    no-op elsewhere: Python delivers signals to the main thread only); the previous
    handlers are restored on the way out."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _State.received = _State.pending = None
    previous = {s: signal.getsignal(s) for s in _HANDLED}
    hook = sys.unraisablehook
    for s in _HANDLED:
        signal.signal(s, _handler)
    outer, block = _State.block, object()
    _State.block = block
    sys.unraisablehook = functools.partial(_unraisable, hook, block)
    try:
        yield
    finally:
        _State.block = outer
        sys.unraisablehook = hook
        for s, h in previous.items():
            signal.signal(s, h)


def _unraisable(hook, block, unraisable) -> None:
    """``sys.unraisablehook`` inside the interruptible ``block``: an :class:`Interrupted`
    that a finaliser swallowed is delivered again (module docstring); anything else goes to
    ``hook``, the hook before."""
    if isinstance(unraisable.exc_value, Interrupted):
        # From another thread, once this hook and the finaliser have returned (delivered
        # here, the signal would raise inside them again); swallowed again, again.
        threading.Timer(_AGAIN_S, _deliver, (block, unraisable.exc_value.signum)).start()
        return
    hook(unraisable)


def _deliver(block, signum: int) -> None:
    """The signal again, to the main thread, if it is still in the block it came in (after
    the block, the handlers before it are back: a late SIGINT would stop their program)."""
    if _State.block is block:
        _thread.interrupt_main(signum)
