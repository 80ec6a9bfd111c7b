"""Saving matplotlib figures atomically, one at a time or in forked worker processes.

:func:`save_figure` writes one figure. :class:`FigureWorkers` draws and saves figures in
child processes forked from the caller, so that a command's figures are drawn on the
other cores while it goes on computing: drawing dominates the run time of the report
commands (``modalid pipeline`` draws five figures, ~1 s each), and matplotlib holds the
GIL, so threads would not help.
"""

from __future__ import annotations

import contextlib
import copyreg
import gc
import importlib
import io
import os
import pickle
import select
import signal
import struct
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Self

from .fileio import atomic_path

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FigureError", "FigureWorkers", "inch_margins", "save_figure"]


def inch_margins(fig: Figure, *, left: float, right: float, top: float, bottom: float
                 ) -> dict[str, float]:
    """Figure-fraction ``left, right, top, bottom`` of margins given in inches.

    For :meth:`~matplotlib.figure.Figure.subplots_adjust` or ``add_gridspec``: fixed
    margins sized for the labels a figure draws, instead of a layout engine, which draws
    the whole figure once more (constrained: twice) to measure it before the real draw.
    """
    w, h = fig.get_size_inches()
    return {"left": left / w, "right": 1.0 - right / w, "top": 1.0 - top / h,
            "bottom": bottom / h}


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


def _fork_frozen() -> int:
    """:func:`os.fork` with the heap moved to the collector's permanent generation across
    the fork: the child's collections then never walk (and so never copy, page by page)
    the whole inherited heap, which doubled the cost of a figure. The child keeps it
    frozen; the parent unfreezes. Raises OSError when no process can be had."""
    gc.freeze()
    try:
        pid = os.fork()
    except OSError:
        gc.unfreeze()
        raise
    if pid != 0:
        gc.unfreeze()
    return pid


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
    warm : sequence of str, optional
        Modules to import ahead (e.g. ``"matplotlib.pyplot"`` and the modules of the
        figure makers): a *zygote* process is forked now, imports them while the caller
        goes on, and forks one child per figure from its warm state. A figure maker is
        then sent to it pickled (a module-level function or a
        :func:`functools.partial` of one, with picklable arguments); one that cannot be
        pickled (a lambda) is drawn by a worker forked from the caller, as without
        ``warm``. Call :meth:`close` (or use the object as a context manager) to end
        the zygote.

    Notes
    -----
    A worker ends with :func:`os._exit`, so it neither flushes the parent's buffered
    output nor runs its exit handlers; on Linux it is killed if the parent dies.

    Importing matplotlib costs about 0.5 s on the project's 2-core machine: a worker
    forked from a caller that has not imported it pays that for every figure, and a
    caller that imports it first pays it on its own critical path. The zygote pays it
    once, on an idle core, while the caller computes.
    """

    def __init__(self, *, parallel: bool | None = None, max_workers: int | None = None,
                 nice: int = 10, warm: Sequence[str] | None = None):
        if parallel is None:
            parallel = hasattr(os, "fork") and threading.active_count() == 1
        self.parallel = bool(parallel)
        self.max_workers = max_workers or _cpus()
        self.nice = int(nice)
        self._running: dict[int, tuple[int, Path, Any]] = {}
        self._failed: list[BaseException | str] = []
        self._zygote: _Zygote | None = None
        self._jobs: dict[int, tuple[Path, Any, Path]] = {}
        self._next_job = 0
        if self.parallel and warm is not None:
            with contextlib.suppress(OSError):   # no process to be had: plain workers
                self._zygote = _Zygote(tuple(warm), self.max_workers, self.nice)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            try:
                self.wait()
            finally:
                self.close()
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
        # The parent owns the file: it opens the atomic write (temporary name, folders)
        # and publishes or removes it when the worker ends, so that a command that
        # publishes its outputs only on success (command_io) sees every figure.
        fmt = target.suffix.lstrip(".").lower() or "png"
        if self._zygote is not None and self._send(make, target, fmt, dpi, savefig_kw):
            return
        while len(self._running) >= self.max_workers:
            self._reap(block=True)
        publish = atomic_path(target)
        tmp = publish.__enter__()
        read_end, write_end = os.pipe()
        parent = os.getpid()
        try:
            pid = _fork_frozen()
        except OSError:  # no process to be had (limits, memory): draw it here instead
            os.close(read_end)
            os.close(write_end)
            _discard(publish)
            save_figure(make(), target, dpi=dpi, **savefig_kw)
            return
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

    def _send(self, make: Callable[[], Figure], target: Path, fmt: str, dpi: float,
              savefig_kw: dict) -> bool:
        """Hand the figure to the zygote; False if ``make`` cannot be pickled or the
        zygote is gone (the caller then forks a worker of its own)."""
        publish = atomic_path(target)
        tmp = publish.__enter__()
        job_file = tmp.with_name(tmp.name + ".job")
        try:
            payload = _dumps((make, str(tmp), fmt, dpi, savefig_kw))
        except (pickle.PicklingError, TypeError, AttributeError):
            _discard(publish)
            return False
        try:
            job_file.write_bytes(payload)
        except BaseException:
            _discard(publish)
            raise
        job = self._next_job
        self._next_job += 1
        if not self._zygote.send(job, job_file):
            job_file.unlink(missing_ok=True)
            _discard(publish)
            return False
        self._jobs[job] = (target, publish, job_file)
        return True

    def _collect(self) -> None:
        """Wait for the zygote's next result (all of them if it has ended)."""
        got = self._zygote.result()
        if got is None:  # the zygote ended (killed?) with figures still to come
            for job in list(self._jobs):
                target, publish, job_file = self._jobs.pop(job)
                job_file.unlink(missing_ok=True)
                _discard(publish)
                self._failed.append(f"{target.name}: the figure process ended before "
                                    "drawing it")
            return
        job, code, report = got
        target, publish, _ = self._jobs.pop(job)
        self._finish(target, publish, code, report or b"T")

    def _finish(self, target: Path, publish, code: int, report: bytes) -> None:
        """Publish the figure a worker drew, or record why it failed."""
        if code == 0:
            try:
                publish.__exit__(None, None, None)
            except BaseException as exc:  # noqa: BLE001 - e.g. the rename failed
                self._failed.append(exc)
        else:
            self._failed.append(_failure(target, report, code))
            _discard(publish)

    def close(self) -> None:
        """End the zygote (after its figures); a no-op without ``warm``."""
        if self._zygote is not None:
            while self._jobs:
                self._collect()
            self._zygote.close()
            self._zygote = None

    def _reap(self, *, block: bool) -> None:
        for pid in list(self._running):
            done, status = os.waitpid(pid, 0 if block else os.WNOHANG)
            if done == 0:
                continue
            read_end, target, publish = self._running.pop(pid)
            with os.fdopen(read_end, "rb") as fh:
                report = fh.read()
            self._finish(target, publish, os.waitstatus_to_exitcode(status), report)
            if block:
                return

    def wait(self) -> None:
        """Wait for every figure; raise :class:`FigureError` if one failed."""
        while self._jobs:
            self._collect()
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
        if self._zygote is not None:
            self._zygote.kill()
            self._zygote = None
            for target, publish, job_file in self._jobs.values():
                job_file.unlink(missing_ok=True)
                job_file.with_name(job_file.name + ".err").unlink(missing_ok=True)
                _discard(publish)
            self._jobs.clear()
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


# ---------------------------------------------------------------------------------------
# A warm process that forks one child per figure
# ---------------------------------------------------------------------------------------
_JOB = struct.Struct("<II")        # job id, length of the job file's path
_RESULT = struct.Struct("<IiI")    # job id, exit code, length of the report
_POLL = 0.005                      # s between looks at running children


def _mapping_proxy(items: dict) -> MappingProxyType:
    """Rebuild a read-only mapping view (see :func:`_dumps`)."""
    return MappingProxyType(items)


def _dumps(obj: Any) -> bytes:
    """Pickle ``obj``; read-only mapping views (frozen records use them) are sent as their
    items and rebuilt by :func:`_mapping_proxy` (pickle cannot name their type)."""
    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = copyreg.dispatch_table.copy()
    pickler.dispatch_table[MappingProxyType] = lambda m: (_mapping_proxy, (dict(m),))
    pickler.dump(obj)
    return buf.getvalue()


def _read_exact(fd: int, n: int) -> bytes | None:
    """``n`` bytes from ``fd``, or None at end of file before them."""
    chunks, got = [], 0
    while got < n:
        b = os.read(fd, n - got)
        if not b:
            return None
        chunks.append(b)
        got += len(b)
    return b"".join(chunks)


class _Stop(Exception):
    """Raised in a zygote by SIGTERM: kill the children, reap them, end."""


def _stop(signum, frame) -> None:
    raise _Stop


def _draw_job(path: str, zygote: int) -> None:
    """A zygote's child: draw the figure of the job file ``path`` and exit."""
    code = 1
    try:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        _die_with_parent(zygote)
        with open(path, "rb") as fh:
            make, tmp, fmt, dpi, savefig_kw = pickle.load(fh)
        os.unlink(path)
        make().savefig(tmp, dpi=dpi, format=fmt, **savefig_kw)
        code = 0
    except BaseException as exc:  # noqa: BLE001 - reported to the parent, which raises
        with contextlib.suppress(Exception), open(path + ".err", "wb") as fh:
            fh.write(_report(exc))
    finally:
        os._exit(code)


def _zygote_main(job_r: int, res_w: int, warm: Sequence[str], limit: int) -> None:
    """Import ``warm``, then fork a child for each job read from ``job_r`` (at most
    ``limit`` at a time) and write each child's outcome to ``res_w``; return at the end
    of ``job_r`` once every child has ended, or at SIGTERM once every child is killed."""
    children: dict[int, tuple[int, str]] = {}
    signal.signal(signal.SIGTERM, _stop)
    try:
        _serve(job_r, res_w, warm, limit, children)
    except _Stop:
        for pid in children:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        for pid in children:
            with contextlib.suppress(ChildProcessError):
                os.waitpid(pid, 0)


def _warm_up() -> None:
    """Draw one small throw-away figure (when no job is waiting yet), so that every child
    inherits the caches it fills: the fonts found and loaded, the mathtext parser, a log
    axis's tick machinery (~0.1 s a figure)."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(2, 1.5))
    ax = fig.add_subplot()
    ax.semilogy([1.0, 2.0], [1.0, 10.0], label=r"$\varphi$ $v_w$")
    ax.set_title("ζ λ β ∠ ± – ·", fontsize=9)
    ax.text(0.5, 0.5, "mode f [Hz]", family="monospace", fontsize=8)
    ax.legend(fontsize=8)
    fig.savefig(io.BytesIO(), format="png", dpi=30)
    plt.close(fig)


def _serve(job_r: int, res_w: int, warm: Sequence[str], limit: int,
           children: dict[int, tuple[int, str]]) -> None:
    import matplotlib

    matplotlib.use("Agg")  # a child process only: the caller's backend is untouched
    for name in warm:
        with contextlib.suppress(Exception):  # a failure shows again, in the job
            importlib.import_module(name)
    if not select.select([job_r], [], [], 0)[0]:   # idle: worth a throw-away figure
        with contextlib.suppress(Exception):
            _warm_up()
    gc.freeze()   # the warm heap: the children's collections never walk (copy) it
    me = os.getpid()
    queue: deque[tuple[int, str]] = deque()
    open_jobs = True
    while open_jobs or queue or children:
        while queue and len(children) < limit:
            job, path = queue.popleft()
            try:
                pid = os.fork()
            except OSError:  # no process to be had: the job fails, the parent says so
                os.write(res_w, _RESULT.pack(job, 1, 0))
                continue
            if pid == 0:
                _draw_job(path, me)
            children[pid] = (job, path)
        if open_jobs:   # wait for a job, or look at the children every _POLL
            ready = select.select([job_r], [], [], _POLL if children else None)[0]
        else:
            ready = []
            time.sleep(_POLL)
        if ready:
            head = _read_exact(job_r, _JOB.size)
            if head is None:
                open_jobs = False
            else:
                job, n = _JOB.unpack(head)
                queue.append((job, (_read_exact(job_r, n) or b"").decode()))
        while children:
            pid, status = os.waitpid(-1, os.WNOHANG)
            if pid == 0:
                break
            job, path = children.pop(pid)
            report = b""
            with contextlib.suppress(OSError), open(path + ".err", "rb") as fh:
                report = fh.read()
            for leftover in (path, path + ".err"):
                with contextlib.suppress(OSError):
                    os.unlink(leftover)
            os.write(res_w, _RESULT.pack(job, os.waitstatus_to_exitcode(status),
                                         len(report)) + report)


class _Zygote:
    """The parent's handle on a warm figure process (see :class:`FigureWorkers`)."""

    def __init__(self, warm: Sequence[str], limit: int, nice: int):
        job_r, job_w = os.pipe()
        res_r, res_w = os.pipe()
        parent = os.getpid()
        try:
            pid = _fork_frozen()
        except OSError:
            for fd in (job_r, job_w, res_r, res_w):
                os.close(fd)
            raise
        if pid == 0:
            code = 1
            try:
                os.close(job_w)
                os.close(res_r)
                os.setpgid(0, 0)       # one group: cancel() kills it and its children
                _die_with_parent(parent)
                with contextlib.suppress(OSError, AttributeError):
                    os.nice(nice)
                _zygote_main(job_r, res_w, warm, limit)
                code = 0
            finally:
                os._exit(code)
        with contextlib.suppress(OSError):   # as the child does: whichever runs first
            os.setpgid(pid, pid)
        os.close(job_r)
        os.close(res_w)
        self.pid, self.job_w, self.res_r = pid, job_w, res_r

    def send(self, job: int, path: Path) -> bool:
        """Hand the job file ``path`` over; False if the zygote is gone."""
        raw = os.fsencode(path)
        try:
            os.write(self.job_w, _JOB.pack(job, len(raw)) + raw)
        except OSError:
            return False
        return True

    def result(self) -> tuple[int, int, bytes] | None:
        """The next ``(job, exit code, report)``, or None if the zygote has ended."""
        head = _read_exact(self.res_r, _RESULT.size)
        if head is None:
            return None
        job, code, n = _RESULT.unpack(head)
        return job, code, (_read_exact(self.res_r, n) or b"") if n else b""

    def close(self) -> None:
        """End the zygote once its children are done."""
        with contextlib.suppress(OSError):
            os.close(self.job_w)
        with contextlib.suppress(ChildProcessError):
            os.waitpid(self.pid, 0)
        with contextlib.suppress(OSError):
            os.close(self.res_r)

    def kill(self) -> None:
        """Kill the zygote and every child it forked; return when they are gone.

        SIGTERM first: the zygote kills and reaps its children itself (an orphan's
        zombie would wait for init, which in a container may never reap it); SIGKILL
        to the whole group if it has not ended within a second.
        """
        with contextlib.suppress(OSError):
            os.kill(self.pid, signal.SIGTERM)
        deadline = time.monotonic() + 1.0
        while True:
            try:
                done, _ = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:
                break
            if done:
                break
            if time.monotonic() > deadline:
                for kill in (os.killpg, os.kill):
                    with contextlib.suppress(OSError):
                        kill(self.pid, signal.SIGKILL)
                with contextlib.suppress(ChildProcessError):
                    os.waitpid(self.pid, 0)
                break
            time.sleep(0.002)
        for fd in (self.job_w, self.res_r):
            with contextlib.suppress(OSError):
                os.close(fd)
