"""Saving matplotlib figures atomically, one at a time or in forked worker processes.

:func:`save_figure` writes one figure. :class:`FigureWorkers` draws and saves figures in
child processes forked from the caller, so that a command's figures are drawn on the
other cores while it goes on computing: drawing dominates the run time of the report
commands (``modalid pipeline`` draws five figures, ~1 s each), and matplotlib holds the
GIL, so threads would not help.
"""

from __future__ import annotations

import contextlib
import gc
import os
import pickle
import signal
import threading
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Self

from .fileio import atomic_path

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FigureError", "FigureWorkers", "save_figure"]


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: float = 150, **savefig_kw) -> Path:
    """Write ``fig`` atomically in the format its suffix names, then close it.

    The figure is closed whether or not the write succeeds, so a failed run does
    not leak figures. ``savefig_kw`` go to :meth:`matplotlib.figure.Figure.savefig`.
    """
    import matplotlib.pyplot as plt  # only here: importing this module stays cheap

    target = Path(path)
    try:
        with atomic_path(target) as tmp:
            fig.savefig(tmp, dpi=dpi, format=target.suffix.lstrip(".").lower() or "png",
                        **savefig_kw)
    finally:
        plt.close(fig)
    return target


class FigureError(RuntimeError):
    """A figure drawn in a worker process failed; the message ends with its traceback.

    Not a :class:`~bikemodel.core.errors.Fork2bikeError`: a figure that cannot be drawn
    from a valid result is a bug, and the command-line boundary keeps its traceback.
    """


def _die_with_parent(parent: int) -> None:
    """Ask Linux to kill this (child) process when its parent dies (``PR_SET_PDEATHSIG``).

    A worker of a killed command must not go on writing into the command's build folder.
    Elsewhere a no-op.
    """
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def _cpus() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _passes_through(exc: BaseException) -> bool:
    """A user's or the system's error, re-raised as itself; anything else is a bug."""
    from .errors import Fork2bikeError

    return isinstance(exc, (OSError, Fork2bikeError))


def _report(exc: BaseException) -> bytes:
    """What a failed worker tells its parent: the exception itself if it passes through
    (:func:`_passes_through`), else the traceback text."""
    if _passes_through(exc):
        with contextlib.suppress(Exception):
            return b"P" + pickle.dumps(exc)
    return b"T" + traceback.format_exc()[-8000:].encode()


def _failure(target: Path, report: bytes, code: int) -> BaseException | str:
    if report[:1] == b"P":
        with contextlib.suppress(Exception):
            return pickle.loads(report[1:])
    text = report[1:].decode(errors="replace").strip()
    return f"{target.name}: " + (text or f"the worker exited with status {code}")


class FigureWorkers:
    """Draw and save figures in forked child processes, at most ``max_workers`` at a time.

    ``submit(make, path)`` calls ``make()`` (which returns a :class:`matplotlib.figure.Figure`)
    and :func:`save_figure` on it, in a child process that inherits the caller's memory;
    :meth:`wait` blocks until every figure is written and raises :class:`FigureError`
    naming the first that failed. Used as a context manager, leaving the block by an
    exception kills the workers still running, so nothing is written afterwards.

    Parameters
    ----------
    parallel : bool, optional
        Fork workers. Default: where :func:`os.fork` exists and the caller runs a single
        thread (forking a threaded process, e.g. a Jupyter kernel, can deadlock the child);
        otherwise each figure is drawn at once in the calling process, so the results
        are the same either way.
    max_workers : int, optional
        Default: the number of CPUs this process may run on.
    nice : int
        Niceness added to each worker (:func:`os.nice`), so that the caller's own work
        keeps its core and the figures take the idle ones.

    Notes
    -----
    A worker ends with :func:`os._exit`, so it neither flushes the parent's buffered
    output nor runs its exit handlers; on Linux it is killed if the parent dies.
    """

    def __init__(self, *, parallel: bool | None = None, max_workers: int | None = None,
                 nice: int = 10):
        if parallel is None:
            parallel = hasattr(os, "fork") and threading.active_count() == 1
        self.parallel = bool(parallel)
        self.max_workers = max_workers or _cpus()
        self.nice = int(nice)
        self._running: dict[int, tuple[int, Path, Any]] = {}
        self._failed: list[BaseException | str] = []

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.wait()
        else:
            self.cancel()

    def submit(self, make: Callable[[], Figure], path: str | os.PathLike, *,
               dpi: float = 150, **savefig_kw) -> None:
        """Draw ``make()`` into ``path`` (atomically, as :func:`save_figure`)."""
        target = Path(path)
        if not self.parallel:
            try:
                save_figure(make(), target, dpi=dpi, **savefig_kw)
            except BaseException as exc:  # reported as a worker's failure would be
                if _passes_through(exc):
                    raise
                raise FigureError(f"1 figure(s) failed; the first, {target.name}: "
                                  f"{traceback.format_exc().strip()}") from exc
            return
        while len(self._running) >= self.max_workers:
            self._reap(block=True)
        # The parent owns the file: it opens the atomic write (temporary name, folders)
        # and publishes or removes it when the worker ends, so that a command that
        # publishes its outputs only on success (command_io) sees every figure.
        publish = atomic_path(target)
        tmp = publish.__enter__()
        fmt = target.suffix.lstrip(".").lower() or "png"
        read_end, write_end = os.pipe()
        parent = os.getpid()
        # Objects alive now go to the collector's permanent generation while forking: a
        # worker's collections then never walk (and so never copy, page by page) the
        # whole inherited heap, which doubled the cost of a figure.
        gc.freeze()
        try:
            pid = os.fork()
        except OSError:  # no process to be had (limits, memory): draw it here instead
            gc.unfreeze()
            os.close(read_end)
            os.close(write_end)
            _discard(publish)
            save_figure(make(), target, dpi=dpi, **savefig_kw)
            return
        if pid != 0:
            gc.unfreeze()
        if pid == 0:  # the worker
            code = 1
            try:
                os.close(read_end)
                _die_with_parent(parent)
                # below the parent, whose own work (the next step of the run) is usually
                # what the command waits for; the figures fill the idle cores
                with contextlib.suppress(OSError, AttributeError):
                    os.nice(self.nice)
                make().savefig(tmp, dpi=dpi, format=fmt, **savefig_kw)
                code = 0
            except BaseException as exc:  # noqa: BLE001 - reported to the parent, which raises
                with contextlib.suppress(Exception):
                    os.write(write_end, _report(exc))
            finally:
                os._exit(code)
        os.close(write_end)
        self._running[pid] = (read_end, target, publish)

    def _reap(self, *, block: bool) -> None:
        for pid in list(self._running):
            done, status = os.waitpid(pid, 0 if block else os.WNOHANG)
            if done == 0:
                continue
            read_end, target, publish = self._running.pop(pid)
            with os.fdopen(read_end, "rb") as fh:
                report = fh.read()
            code = os.waitstatus_to_exitcode(status)
            if code == 0:
                try:
                    publish.__exit__(None, None, None)
                except BaseException as exc:  # noqa: BLE001 - e.g. the rename failed
                    self._failed.append(exc)
            else:
                self._failed.append(_failure(target, report, code))
                _discard(publish)
            if block:
                return

    def wait(self) -> None:
        """Wait for every figure; raise :class:`FigureError` if one failed."""
        while self._running:
            self._reap(block=True)
        if self._failed:
            failed, self._failed = self._failed, []
            first = failed[0]
            if isinstance(first, BaseException):
                raise first
            raise FigureError(f"{len(failed)} figure(s) failed; the first, {first}")

    def cancel(self) -> None:
        """Kill the workers still running and wait for them; nothing more is written."""
        for pid in list(self._running):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        for pid, (read_end, _, publish) in list(self._running.items()):
            with contextlib.suppress(ChildProcessError):
                os.waitpid(pid, 0)
            os.close(read_end)
            _discard(publish)
        self._running.clear()
        self._failed.clear()


def _discard(publish) -> None:
    """Leave an atomic write without publishing it (its temporary file is removed)."""
    with contextlib.suppress(BaseException):
        publish.__exit__(FigureError, FigureError("not drawn"), None)
