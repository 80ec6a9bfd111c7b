"""Typed access to the tables of a TOML/JSON configuration, and the one number validator.

Every reader of a configuration file (the pipeline definition, the stiffness
configuration) goes through :class:`ConfigTable`, and every number a user types, in a
file or on a record, through :func:`finite_float`: the same values are refused with the
same words everywhere, and a message names the file, the table and the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .errors import Fork2bikeError

__all__ = ["ConfigTable", "checked_float", "finite_float", "short_repr"]


def short_repr(value: Any) -> str:
    """``repr(value)``, cut to about 40 characters (a 5000-digit number stays one line)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 1000:
        return "an integer too large for a float"
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"


def finite_float(value: Any, subject: str, error: type[Exception] = Fork2bikeError) -> float:
    """``value`` as a finite float, or ``error`` with a message starting with ``subject``.

    Parameters
    ----------
    value : object
        What the user gave: a bool, a string, a list, an integer too large for a float,
        inf and nan are refused.
    subject : str
        How the message names the value, e.g. ``"bike.toml: [fork] L:"`` or ``"bicycle
        parameter 'w'"``.
    error : exception class
        Raised with ``"{subject} must be a number, not ..."`` or ``"{subject} must be
        finite, not ..."``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise error(f"{subject} must be a number, not {short_repr(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer too large for a float
        raise error(f"{subject} must be finite, not an integer too large for a float") from None
    if not math.isfinite(v):
        raise error(f"{subject} must be finite, not {value!r}")
    return v


def checked_float(value: Any, subject: str, error: type[Exception] = Fork2bikeError, *,
                  positive: bool = True, allow_zero: bool = False) -> float:
    """:func:`finite_float`, then positive (or non-negative with ``allow_zero``)."""
    v = finite_float(value, subject, error)
    if positive and (v < 0 or (v == 0 and not allow_zero)):
        raise error(f"{subject} must be {'non-negative' if allow_zero else 'positive'}, "
                    f"not {value!r}")
    return v


class ConfigTable:
    """One table of a configuration file: typed access, messages naming file and key.

    Parameters
    ----------
    data : mapping
        The table as read (TOML or JSON).
    where : str
        Its name in messages: ``"top level"``, ``"fork"``, ``"fork.lateral_mode"``.
    source : str
        The file, as messages name it.
    base : Path
        Folder that relative paths are resolved against (the file's folder).
    error : exception class
        Raised for a bad value (the package's ``ParameterError``).
    table_error : exception class, optional
        Raised when ``data`` is not a table (default ``error``).

    Notes
    -----
    Every key read is remembered; :meth:`finish` refuses the others, so that a typo
    (``k_betta``) is an error instead of a silently ignored line.
    """

    def __init__(self, data: Any, where: str, source: str, base: Path, *,
                 error: type[Exception] = Fork2bikeError,
                 table_error: type[Exception] | None = None):
        if not isinstance(data, Mapping):
            raise (table_error or error)(f"{source}: [{where}] must be a table")
        self.data, self.where, self.source, self.base = data, where, source, base
        self.error = error
        self.table_error = table_error or error
        self.used: set[str] = set()

    def field(self, key: str) -> str:
        """``"{source}: [{where}] {key}"``: how messages name a key."""
        return f"{self.source}: [{self.where}] {key}"

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        """The raw value (marked as read), or ``default``."""
        self.used.add(key)
        return self.data.get(key, default)

    def number(self, key: str, default: float | None = None, *, required: bool = False,
               positive: bool = True, allow_zero: bool = False) -> float | None:
        """A finite number (:func:`checked_float`); ``default`` if absent and not required."""
        if key not in self.data:
            if required:
                raise self.error(f"{self.field(key)}: missing")
            return default
        return checked_float(self.get(key), f"{self.field(key)}:", self.error,
                             positive=positive, allow_zero=allow_zero)

    def string(self, key: str, default: str | None = None,
               allowed: tuple[str, ...] | None = None) -> str | None:
        """A string, one of ``allowed`` if given; ``default`` if absent."""
        if key not in self.data:
            return default
        v = self.get(key)
        if not isinstance(v, str):
            raise self.error(f"{self.field(key)}: must be a string, not {short_repr(v)}")
        if allowed is not None and v not in allowed:
            raise self.error(f"{self.field(key)}: must be one of {', '.join(allowed)}, "
                             f"not {v!r}")
        return v

    def relative_path(self, key: str) -> Path | None:
        """A path string resolved against :attr:`base` (not checked to exist)."""
        v = self.string(key)
        if v is None:
            return None
        p = Path(v)
        return p if p.is_absolute() else self.base / p

    def sub(self, key: str, *, required: bool = False) -> ConfigTable | None:
        """The sub-table ``key`` (same class, same sources), None if absent."""
        if key not in self.data:
            if required:
                raise self.error(f"{self.source}: missing table [{key}]")
            return None
        return self._child(self.get(key), key if self.where == "top level"
                           else f"{self.where}.{key}")

    def _child(self, data: Any, where: str) -> ConfigTable:
        return ConfigTable(data, where, self.source, self.base, error=self.error,
                           table_error=self.table_error)

    def finish(self) -> None:
        """Refuse the keys not read."""
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise self.error(f"{self.source}: [{self.where}] unknown key(s) "
                             f"{', '.join(unknown)}")
