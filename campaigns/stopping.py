"""A stopped campaign stops whole: signals to the main process end its workers, and workers
whose main process is gone end themselves.

What a scheduler sends (``timeout``, systemd, Slurm: SIGTERM; a terminal: SIGINT) reaches
the campaign's main process; a pool's workers do not see it, and a main process that dies
of SIGKILL leaves them flying on, as orphans. So:

* :func:`stop_on_signals` turns SIGTERM and SIGINT in the main process into
  :class:`CampaignStopped` (a ``KeyboardInterrupt``), so the runner leaves its loop by one
  path: the runs already stored stay on disk (each written whole, by rename), no summary is
  written, and a rerun into the folder resumes;
* :func:`end_children` then ends every process below the main one (the workers and what
  they started, such as a processor-in-the-loop harness): SIGTERM, then SIGKILL for those
  still there after ``grace_s`` (psutil);
* :func:`start_worker`, a pool's initializer, makes the worker ignore SIGINT (the main
  process decides) and starts a watchdog thread that ends the worker, and its own children,
  within ``period_s`` of its parent's death (its parent process id changes when the parent
  dies).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time

import psutil

__all__ = ["CampaignStopped", "stop_on_signals", "end_children", "start_worker",
           "exit_code_of", "ORPHAN_EXIT"]

#: Exit status of a worker that found its main process gone.
ORPHAN_EXIT = 143
#: The signals a campaign stops on, by name.
_STOP_SIGNALS = {"SIGTERM": signal.SIGTERM, "SIGINT": signal.SIGINT}


class CampaignStopped(KeyboardInterrupt):
    """The campaign was stopped by a signal (``signal_name``)."""

    def __init__(self, signal_name: str):
        super().__init__(signal_name)
        self.signal_name = signal_name


def exit_code_of(stop: BaseException) -> int:
    """The shell's status of a process ended by the stop's signal: 128 + its number (130
    for SIGINT, 143 for SIGTERM); a plain ``KeyboardInterrupt`` is SIGINT's."""
    name = getattr(stop, "signal_name", "SIGINT")
    return 128 + int(_STOP_SIGNALS.get(name, signal.SIGINT))


@contextlib.contextmanager
def stop_on_signals():
    """SIGTERM and SIGINT raise :class:`CampaignStopped` while inside; the former handlers
    come back after. Outside the main thread (where Python takes no handlers) it does
    nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def _raise(signum, _frame):
        raise CampaignStopped(signal.Signals(signum).name)

    previous = {sig: signal.signal(sig, _raise) for sig in _STOP_SIGNALS.values()}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def end_children(grace_s: float = 3.0) -> int:
    """End every process below this one: SIGTERM, then SIGKILL after ``grace_s`` for those
    left. Returns how many there were."""
    children = psutil.Process().children(recursive=True)
    for child in children:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.terminate()
    _, alive = psutil.wait_procs(children, timeout=grace_s)
    for child in alive:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.kill()
    psutil.wait_procs(alive, timeout=grace_s)
    return len(children)


def _watch_parent(parent_pid: int, period_s: float) -> None:
    while os.getppid() == parent_pid:
        time.sleep(period_s)
    end_children(grace_s=1.0)
    os._exit(ORPHAN_EXIT)


def start_worker(parent_pid: int, initializer=None, initargs: tuple = (),
                 period_s: float = 0.5) -> None:
    """A pool worker's initializer (module docstring), then ``initializer(*initargs)``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent_pid, period_s), daemon=True,
                     name="parent-watchdog").start()
    if initializer is not None:
        initializer(*initargs)
