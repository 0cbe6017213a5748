"""Stopping a run cleanly: ``kill PID`` (SIGTERM) stops as Ctrl-C (SIGINT) does, and no signal breaks a save.

Inside :func:`stop_signals` (the command line's ``main``) the first SIGINT or SIGTERM raises
:class:`Stopped`, a ``KeyboardInterrupt``, so every Ctrl-C path (``train`` saves the model, a ``benchmark``
worker saves a checkpoint and puts its run back on the queue) also runs for ``kill PID``; later signals are
ignored with a message while the process saves (``kill -9`` still stops it at once). Inside :func:`held` (a
save) a signal waits until the save is complete. An ignored SIGINT stays ignored: a job that a shell
started in the background (``nohup ... &``) keeps its immunity to the terminal's Ctrl-C.

Off the main thread both are no-ops (Python delivers signals to the main thread only).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from types import FrameType

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Stopped(KeyboardInterrupt):
    """A stop request by ``signum`` (SIGINT or SIGTERM); the exit status is ``128 + signum``."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


class _State:
    active = False  # stop_signals() is installed
    stopping = False  # a stop was raised: later signals are ignored
    held = 0  # depth of held() blocks
    pending: int | None = None  # a signal that arrived inside held()


def _on_signal(signum: int, frame: FrameType | None) -> None:
    if _State.stopping:
        print(f"sb3-magac: {signal.Signals(signum).name} ignored: stopping, saving first (kill -9 stops at once)",
              file=sys.stderr, flush=True)
        return
    if _State.held:
        _State.pending = signum
        return
    _State.stopping = True
    raise Stopped(signum)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """SIGINT (unless ignored) and SIGTERM raise :class:`Stopped` once inside; the old handlers after."""
    if not _main_thread() or _State.active:
        yield
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    for s, handler in previous.items():
        if handler is not signal.SIG_IGN:
            signal.signal(s, _on_signal)
    _State.active, _State.stopping, _State.pending = True, False, None
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        _State.active = False


def _leave_held(err: BaseException | None) -> None:
    """Leave one ``held()`` block; leaving the outermost, raise the signal that waited (from ``err``)."""
    _State.held -= 1
    if _State.held or _State.pending is None:
        return
    signum, _State.pending, _State.stopping = _State.pending, None, True
    raise Stopped(signum) from err


@contextlib.contextmanager
def held() -> Iterator[None]:
    """A stop signal that arrives inside waits until the block is done, then raises :class:`Stopped`
    (chained to the block's own exception, if it raised one)."""
    if not (_State.active and _main_thread()):
        yield
        return
    _State.held += 1
    try:
        yield
    except BaseException as err:
        _leave_held(err)
        raise
    _leave_held(None)


def exit_status(err: KeyboardInterrupt) -> int:
    """``128 + signum``: 130 for Ctrl-C (or a plain ``KeyboardInterrupt``), 143 for SIGTERM."""
    return 128 + getattr(err, "signum", int(signal.SIGINT))
