"""Figures drawn in forked worker processes (bikemodel.core.figures.FigureWorkers)."""

from __future__ import annotations

import os
import time

import matplotlib
import pytest

matplotlib.use("Agg")

from bikemodel.core.errors import InputFileError, OutputPathError
from bikemodel.core.figures import FigureError, FigureWorkers

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")


def _line_figure(n: int):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot(range(n), [k * k for k in range(n)])
    ax.set_title(f"n = {n}")
    return fig


def test_parallel_and_sequential_write_the_same_files(tmp_path):
    for mode in (True, False):
        folder = tmp_path / str(mode)
        folder.mkdir()
        with FigureWorkers(parallel=mode, max_workers=2) as workers:
            for n in (3, 5, 8):
                workers.submit(lambda n=n: _line_figure(n), folder / f"f{n}.png", dpi=50)
        assert sorted(p.name for p in folder.iterdir()) == ["f3.png", "f5.png", "f8.png"]
    for n in (3, 5, 8):
        assert (tmp_path / "True" / f"f{n}.png").read_bytes() == (
            tmp_path / "False" / f"f{n}.png").read_bytes()


def test_a_failing_figure_is_reported_with_its_traceback(tmp_path):
    def broken():
        raise ZeroDivisionError("planted in the figure maker")

    workers = FigureWorkers(parallel=True)
    workers.submit(lambda: _line_figure(3), tmp_path / "good.png", dpi=50)
    workers.submit(broken, tmp_path / "bad.png", dpi=50)
    with pytest.raises(FigureError, match=r"(?s)bad\.png: Traceback.*ZeroDivisionError: planted in the figure maker"):
        workers.wait()
    assert (tmp_path / "good.png").is_file()
    assert not (tmp_path / "bad.png").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["good.png"]  # no temporary file left


def test_user_and_system_errors_come_back_as_themselves(tmp_path):
    def user_error():
        raise InputFileError("x.toml: planted")

    def system_error():
        raise FileNotFoundError(2, "planted", "y.csv")

    (tmp_path / "not-a-folder").write_text("a file where a folder is expected")
    for make, target, kind, text in (
            (user_error, tmp_path / "u.png", InputFileError, "^x.toml: planted$"),
            (system_error, tmp_path / "s.png", FileNotFoundError, "planted: 'y.csv'"),
            # the atomic writer's own refusal, raised before forking
            (lambda: _line_figure(3), tmp_path / "not-a-folder" / "f.png", OutputPathError,
             r"not-a-folder/f\.png: cannot be written")):
        workers = FigureWorkers(parallel=True)
        with pytest.raises(kind, match=text):  # at once (the writer's own check) or on wait
            workers.submit(make, target, dpi=50)
            workers.wait()
        assert not [p for p in tmp_path.rglob("*") if p.is_file() and ".tmp" in p.name]


def test_cancel_kills_the_workers_before_they_write(tmp_path):
    def slow():
        time.sleep(5)
        return _line_figure(3)

    workers = FigureWorkers(parallel=True)
    start = time.perf_counter()
    workers.submit(slow, tmp_path / "late.png", dpi=50)
    workers.cancel()
    assert time.perf_counter() - start < 2
    time.sleep(0.2)
    assert not any(tmp_path.iterdir())
    workers.wait()  # nothing left to wait for, no failure recorded


def test_an_exception_in_the_block_cancels(tmp_path):
    def slow():
        time.sleep(5)
        return _line_figure(3)

    start = time.perf_counter()
    with pytest.raises(KeyError), FigureWorkers(parallel=True) as workers:
        workers.submit(slow, tmp_path / "late.png", dpi=50)
        raise KeyError("the caller failed")
    assert time.perf_counter() - start < 2
    assert not any(tmp_path.iterdir())


def test_default_is_sequential_in_a_threaded_process():
    import subprocess
    import sys
    import threading

    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert FigureWorkers().parallel is False
    finally:
        stop.set()
        t.join()
    code = "from bikemodel.core.figures import FigureWorkers; print(FigureWorkers().parallel)"
    single = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert single.stdout.strip() == "True"


@pytest.mark.parametrize("parallel", [True, False])
def test_both_modes_report_a_bug_alike(tmp_path, parallel):
    def broken():
        raise ZeroDivisionError("planted")

    expected = r"(?s)^1 figure\(s\) failed; the first, b\.png: Traceback.*ZeroDivisionError: planted$"
    with pytest.raises(FigureError, match=expected), FigureWorkers(parallel=parallel) as workers:
        workers.submit(broken, tmp_path / "b.png", dpi=50)
    assert not any(tmp_path.iterdir())


def test_workers_publish_through_the_commands_pending_writes(tmp_path):
    # within command_io an output appears only when the command succeeds; the figures of
    # the workers are published by the parent, so they take part in that
    from bikemodel.core.fileio import command_io

    with command_io(), FigureWorkers(parallel=True) as workers:
        workers.submit(lambda: _line_figure(4), tmp_path / "a.png", dpi=50)
        workers.wait()
        assert not (tmp_path / "a.png").exists()  # pending until the command ends
    assert (tmp_path / "a.png").is_file()
    with pytest.raises(KeyError), command_io(), FigureWorkers(parallel=True) as workers:
        workers.submit(lambda: _line_figure(5), tmp_path / "b.png", dpi=50)
        workers.wait()
        raise KeyError("the command failed after drawing")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


def test_a_fork_that_fails_draws_the_figure_here(tmp_path, monkeypatch):
    def no_fork():
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", no_fork)
    with FigureWorkers(parallel=True) as workers:
        workers.submit(lambda: _line_figure(3), tmp_path / "here.png", dpi=50)
    assert [p.name for p in tmp_path.iterdir()] == ["here.png"]


# --- the warm figure process (``warm=``): makers sent pickled to a zygote's children ---
WARM = ("matplotlib.pyplot",)


def _broken_maker():
    raise ZeroDivisionError("planted in a warm child")


def _user_error_maker():
    raise InputFileError("z.toml: planted")


def _killed_maker():
    import signal

    os.kill(os.getpid(), signal.SIGKILL)


def _slow_maker():
    time.sleep(5)
    return _line_figure(3)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_warm_mode_writes_the_same_files_and_ends_its_process(tmp_path):
    from functools import partial

    (tmp_path / "warm").mkdir()
    (tmp_path / "seq").mkdir()
    workers = FigureWorkers(parallel=True, max_workers=2, warm=WARM)
    zygote = workers._zygote.pid
    for n in (3, 5, 8):
        workers.submit(partial(_line_figure, n), tmp_path / "warm" / f"f{n}.png", dpi=50)
    # a lambda cannot be pickled: a worker forked from here draws it, as without warm
    workers.submit(lambda: _line_figure(9), tmp_path / "warm" / "f9.png", dpi=50)
    workers.wait()
    workers.close()
    assert not _alive(zygote)
    with FigureWorkers(parallel=False) as seq:
        for n in (3, 5, 8, 9):
            seq.submit(partial(_line_figure, n), tmp_path / "seq" / f"f{n}.png", dpi=50)
    assert sorted(p.name for p in (tmp_path / "warm").iterdir()) == [
        "f3.png", "f5.png", "f8.png", "f9.png"]     # no job or temporary file left
    for n in (3, 5, 8, 9):
        assert (tmp_path / "warm" / f"f{n}.png").read_bytes() == (
            tmp_path / "seq" / f"f{n}.png").read_bytes()


def test_warm_mode_reports_bugs_errors_and_a_killed_child(tmp_path):
    from functools import partial

    with pytest.raises(FigureError, match=r"(?s)^1 figure\(s\) failed; the first, b\.png: "
                       r"Traceback.*ZeroDivisionError: planted in a warm child$"), \
            FigureWorkers(parallel=True, warm=WARM) as workers:
        workers.submit(partial(_line_figure, 3), tmp_path / "good.png", dpi=50)
        workers.submit(_broken_maker, tmp_path / "b.png", dpi=50)
    assert [p.name for p in tmp_path.iterdir()] == ["good.png"]
    with pytest.raises(InputFileError, match="^z.toml: planted$"), \
            FigureWorkers(parallel=True, warm=WARM) as workers:
        workers.submit(_user_error_maker, tmp_path / "u.png", dpi=50)
    with pytest.raises(FigureError, match=r"k\.png: the worker exited with status -9"), \
            FigureWorkers(parallel=True, warm=WARM) as workers:
        workers.submit(_killed_maker, tmp_path / "k.png", dpi=50)
    assert [p.name for p in tmp_path.iterdir()] == ["good.png"]


def test_warm_mode_cancel_kills_the_process_and_its_children(tmp_path):
    workers = FigureWorkers(parallel=True, warm=WARM)
    zygote = workers._zygote.pid
    start = time.perf_counter()
    workers.submit(_slow_maker, tmp_path / "late.png", dpi=50)
    time.sleep(0.5)             # the child is drawing (sleeping) by now
    workers.cancel()
    assert time.perf_counter() - start < 3
    assert not _alive(zygote)
    time.sleep(0.2)
    assert not any(tmp_path.iterdir())   # no figure, job file or temporary file
    workers.wait()


def test_warm_mode_survives_its_process_being_killed(tmp_path):
    import signal
    from functools import partial

    workers = FigureWorkers(parallel=True, warm=WARM)
    os.kill(workers._zygote.pid, signal.SIGKILL)
    time.sleep(0.1)
    # the job cannot be handed over (or is lost): it fails with a message, never hangs
    workers.submit(partial(_line_figure, 3), tmp_path / "a.png", dpi=50)
    try:
        workers.wait()
    except FigureError as exc:
        assert "a.png: the figure process ended before drawing it" in str(exc)
    else:   # the zygote was gone before the hand-over: drawn by a worker of our own
        assert (tmp_path / "a.png").is_file()
    workers.cancel()
    assert [p.name for p in tmp_path.iterdir()] in ([], ["a.png"])


def _titled_figure(names):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_title(", ".join(f"{k}={v}" for k, v in names.items()))
    return fig


def test_read_only_mappings_go_to_the_warm_process(tmp_path):
    # frozen records (the uncertainty result) hold MappingProxyType, which pickle cannot
    # name: they are sent as their items and rebuilt
    import pickle
    from functools import partial
    from types import MappingProxyType

    from bikemodel.core.figures import _dumps

    back = pickle.loads(_dumps({"m": MappingProxyType({"a": 1, "b": (2, 3)})}))["m"]
    assert isinstance(back, MappingProxyType) and dict(back) == {"a": 1, "b": (2, 3)}
    with FigureWorkers(parallel=True, warm=WARM) as workers:
        workers.submit(partial(_titled_figure, MappingProxyType({"k": 2})),
                       tmp_path / "m.png", dpi=50)
        assert len(workers._jobs) == 1 and not workers._running   # sent, not forked here
    assert (tmp_path / "m.png").is_file()
