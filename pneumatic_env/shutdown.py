"""Neutral valve on the way out: every open rig is closed at exit and on terminating signals.

A light module (standard library only), imported by ``import pneumatic_env`` so that the
signal handlers are installed from the main thread before any rig exists: Python runs signal
handlers in the main thread only, and only the main thread may install them, so a rig built
later in a worker thread (``gym.make("PneumaticForceHardware-v0")`` in a thread) is covered.

* :data:`SHUTDOWN_SIGNALS`: SIGTERM, SIGHUP (a closed terminal) and SIGQUIT are always
  handled (an earlier handler is chained); SIGUSR1, SIGUSR2, SIGALRM, SIGXCPU and SIGXFSZ,
  whose default action also ends the process, are handled only while nobody else handles
  them (a profiler's or a timer's own handler is left alone).  SIGINT is Python's
  ``KeyboardInterrupt``, which the hardware loop catches itself (neutral, latch); SIGKILL
  cannot be caught (the card's or the emulator's own watchdog timer acts).
* :func:`register_for_shutdown` / :func:`unregister_for_shutdown`: what is closed (any object
  with ``emergency_close()``, held weakly).

After closing the rigs the handler chains to the previous handler, or re-raises the signal
with its default action so the process dies of it, as the sender expects.
"""

from __future__ import annotations

import atexit
import os
import signal
import threading
import weakref
from typing import Any, Protocol

__all__ = ["SHUTDOWN_SIGNALS", "install_signal_handlers", "register_for_shutdown", "unregister_for_shutdown"]


class _Closable(Protocol):
    def emergency_close(self) -> None: ...


_OPEN: weakref.WeakSet[Any] = weakref.WeakSet()
_atexit_installed = False
_ALWAYS = ("SIGTERM", "SIGHUP", "SIGQUIT")
_IF_DEFAULT = ("SIGUSR1", "SIGUSR2", "SIGALRM", "SIGXCPU", "SIGXFSZ")
#: the signals that drive every open rig to neutral before the process dies of them
SHUTDOWN_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in _ALWAYS + _IF_DEFAULT if hasattr(signal, name))
_REQUIRED = tuple(getattr(signal, name) for name in _ALWAYS if hasattr(signal, name))
_prev_handlers: dict[int, Any] = {}


def _close_all() -> None:
    for obj in list(_OPEN):
        try:
            obj.emergency_close()
        except Exception:  # noqa: BLE001 - best effort for every rig
            pass


def _on_signal(signum: int, frame: Any) -> None:
    _close_all()
    prev = _prev_handlers.get(signum, signal.SIG_DFL)
    if callable(prev):
        prev(signum, frame)
        return
    if prev == signal.SIG_IGN:
        return
    # default action: die of the signal, as the sender expects
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def install_signal_handlers() -> bool:
    """Install the handlers of :data:`SHUTDOWN_SIGNALS` (once, chaining); True if SIGTERM/HUP/QUIT are.

    Only possible from the main thread; elsewhere it installs nothing and reports whether an
    earlier call from the main thread did.
    """
    if threading.current_thread() is not threading.main_thread():
        return all(sig in _prev_handlers for sig in _REQUIRED)
    for sig in SHUTDOWN_SIGNALS:
        if sig in _prev_handlers:
            continue
        try:
            prev = signal.getsignal(sig)
            if sig not in _REQUIRED and prev is not signal.SIG_DFL:
                continue  # someone else's timer/profiler/user signal: not ours to take
            signal.signal(sig, _on_signal)
        except (ValueError, OSError):  # not allowed here (e.g. an embedded interpreter)
            continue
        _prev_handlers[sig] = prev
    return all(sig in _prev_handlers for sig in _REQUIRED)


def register_for_shutdown(obj: _Closable) -> None:
    """Call ``obj.emergency_close()`` at exit and on the shutdown signals.

    If the handlers could not be installed (``pneumatic_env`` was first imported outside the
    main thread), a ``RuntimeWarning`` says so: then only ``atexit`` and the hardware watchdog
    (NI cards that have one; the emulated rig's own) cover a kill.
    """
    global _atexit_installed
    _OPEN.add(obj)
    if not _atexit_installed:
        atexit.register(_close_all)
        _atexit_installed = True
    if not install_signal_handlers():
        import warnings

        warnings.warn("pneumatic_env: the SIGTERM/SIGHUP/SIGQUIT handlers are not installed (pneumatic_env "
                      "was first imported outside the main thread); a kill leaves the valve at its last "
                      "command unless a hardware watchdog acts. Import pneumatic_env from the main thread "
                      "first", RuntimeWarning, stacklevel=2)


def unregister_for_shutdown(obj: _Closable) -> None:
    """Forget ``obj`` (after a normal close)."""
    _OPEN.discard(obj)
