"""Opening untrusted HDF5 files: regular files only, no external or dangling links.

Every reader of an HDF5 layout (hammer tests, FRF files, study results) opens its file
with :func:`open_hdf5` and parses it inside :func:`malformed_as`:

- the path must be a regular file (a pipe or a device would block or never end);
- every link in the file is visited once (HDF5 visits each link a single time, so a
  cycle of hard links cannot loop): an **external link** is refused, since it makes
  the reader open another file the user did not name (any file of the machine); a
  **soft link** must resolve (a loop or a dangling target is refused by name);
- anything h5py raises while a layout is parsed (an attribute of the wrong type, string
  data where numbers belong, ...) becomes one error naming the file, not a traceback.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import h5py

from bikemodel.core.fileio import check_input_file

__all__ = ["malformed_as", "open_hdf5"]


def open_hdf5(path: str | os.PathLike, *, error: type[Exception], what: str = "HDF5 file"
              ) -> h5py.File:
    """Open ``path`` read-only after the checks of the module notes; else ``error``."""
    p = check_input_file(path, what=what, error=error, max_bytes=None)
    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise error(f"{p}: not a readable HDF5 file ({exc})") from None
    try:
        _check_links(f, p, error)
    except BaseException:
        f.close()
        raise
    return f


def _check_links(f: h5py.File, p: Path, error: type[Exception]) -> None:
    from h5py import h5l

    problems: list[str] = []

    def visit(raw: bytes, info) -> int | None:
        # the low-level walk gives each link's type without building a Python object per
        # link (10 ms instead of 110 ms for the bundled fork test's 467 links)
        if info.type == h5l.TYPE_HARD:
            return None
        name = raw.decode("utf-8", errors="replace")
        link = f.get(name, getlink=True)
        if isinstance(link, h5py.ExternalLink):
            problems.append(f"{p}: /{name} is an external link to {link.filename}:"
                            f"{link.path}; external links are refused")
        elif isinstance(link, h5py.SoftLink):
            try:
                f[name]
            except (KeyError, RuntimeError, OSError):
                problems.append(f"{p}: /{name} is a soft link to {link.path} that does not "
                                "resolve (dangling, or a loop)")
        return 1 if problems else None     # anything but None ends the walk

    try:
        f.id.links.visit(visit, info=True)
    except (RuntimeError, OSError, KeyError) as exc:
        raise error(f"{p}: the links of the file cannot be followed ({exc})") from None
    if problems:
        raise error(problems[0])


@contextlib.contextmanager
def malformed_as(path: str | os.PathLike, error: type[Exception]) -> Iterator[None]:
    """Turn what h5py and numpy raise on malformed content into one ``error`` for ``path``.

    The layout readers check what they know; this catches what a hostile file can still
    do to them (a string where a number belongs, a scalar where an array does).
    """
    try:
        yield
    except error:
        raise
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, RuntimeError,
            OSError) as exc:
        text = " ".join(str(exc).split())[:200]
        raise error(f"{path}: malformed content ({type(exc).__name__}: {text})") from None
