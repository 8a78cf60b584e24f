"""One table of a scene file, checked key by key, and the wording of every refusal.

A refusal names the file, the table and the key, and the valid choices:
``scene.toml: object 3 (sphere): radius must be > 0, got -1``.
"""

from __future__ import annotations

import math

import numpy as np

from tracer.limits import DOCS, INT64_MAX, MAX_MAGNITUDE, e, unit


class SceneError(ValueError):
    """A scene (or a setting) that cannot be traced; the message says where and why."""


class Table:
    """One table of the file being read: checks its keys and names it in errors."""

    def __init__(self, file: str, name: str, data, valid: tuple[str, ...]):
        self.file, self.name = file, name
        if not isinstance(data, dict):
            self.fail(f"must be a table, got {show(data)}")
        self.data = data
        for key in data:
            if key not in valid:
                self.fail(f"unknown key '{key}'{did_you_mean(key, valid)}; valid keys: {', '.join(valid)}")

    def fail(self, message: str, key: str | None = None):
        subject = f"{key} {message}" if key else message
        raise SceneError(f"{self.file}: {self.name}: {subject}")

    def has(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default: float, *, minimum=None, above=None, at_least=None) -> float:
        if key not in self.data:
            return default
        raw = self.data[key]
        x = self._number(raw, key)
        if minimum is not None and x < minimum:
            self.fail(f"must be >= {minimum}, got {show(raw)}", key)
        if above is not None and not x > above:
            self.fail(f"must be > {above}, got {show(raw)}", key)
        if at_least is not None and x < at_least:
            self.fail(f"must be at least {e(at_least)} ({DOCS}), got {show(raw)}", key)
        return x

    def integer(self, key: str, default: int, *, minimum: int, maximum: int = INT64_MAX) -> int:
        if key not in self.data:
            return default
        x = self.data[key]
        if isinstance(x, bool) or not isinstance(x, int):
            self.fail(f"must be an integer, got {show(x)}", key)
        if x < minimum:
            self.fail(f"must be >= {minimum}, got {x}", key)
        if x > maximum:
            self.fail(f"must be at most {maximum} ({DOCS}), got {show(x)}", key)
        return x

    def vector(self, key: str, default, length: int = 3, value=None, *, bounded: bool = True) -> tuple[float, ...]:
        """A list of ``length`` numbers; ``bounded``: each within ±MAX_MAGNITUDE."""
        if value is None:
            if key not in self.data:
                return default
            value = self.data[key]
        if not isinstance(value, list) or len(value) != length:
            self.fail(f"must be a list of {length} numbers, got {show(value)}", key)
        numbers = tuple(self._number(x, key, bounded=False) for x in value)
        if bounded and max(abs(x) for x in numbers) > MAX_MAGNITUDE:
            self.fail(f"must have every component within ±{e(MAX_MAGNITUDE)} ({DOCS}), got {show(value)}", key)
        return numbers

    def points(self, key: str, width: int = 3) -> np.ndarray:
        """A list of [x, y, z] points (or rows of ``width`` numbers) under ``key``, as an
        (n, width) array, checked as :meth:`vector` checks each (a mesh's thousands of
        vertices at numpy's speed; the first bad row is then named as :meth:`vector` names it)."""
        value = self.data.get(key)
        if not isinstance(value, list):
            self.fail(f"must be a list of [x, y, z] points, got {show(value)}", key)
        if all(isinstance(row, list) and len(row) == width for row in value) and \
                {type(x) for row in value for x in row} <= {int, float}:
            rows = np.array(value, dtype=np.float64).reshape(-1, width)
            if np.isfinite(rows).all() and (not rows.size or np.abs(rows).max() <= MAX_MAGNITUDE):
                return rows
        return np.array([self.vector(key, None, length=width, value=row) for row in value],
                        dtype=np.float64).reshape(-1, width)

    def color(self, key: str, default) -> tuple[float, float, float]:
        c = self.vector(key, default)
        if min(c) < 0:
            self.fail(f"must have no negative component, got {list(c)}", key)
        return c

    def direction(self, key: str, default) -> tuple[float, float, float]:
        """A non-zero vector of any finite size (it is normalised, largest component first)."""
        d = self.vector(key, default, bounded=False)
        if not unit(d).any():
            self.fail(f"must not be the zero vector, got {list(d)}", key)
        return d

    def string(self, key: str, default: str | None, choices: tuple[str, ...] | None = None):
        if key not in self.data:
            return default
        s = self.data[key]
        if not isinstance(s, str):
            self.fail(f"must be a string, got {show(s)}", key)
        if choices and s not in choices:
            self.fail(f"must be one of {', '.join(choices)}, got '{s}'{did_you_mean(s, choices)}", key)
        return s

    def _number(self, x, key: str, bounded: bool = True) -> float:
        """A finite number (an integer too); ``bounded``: within ±MAX_MAGNITUDE."""
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            self.fail(f"must be a number, got {show(x)}", key)
        if isinstance(x, int) and abs(x) > 1.7e308:        # float(x) would raise OverflowError
            self.fail(f"must be a finite number, got {show(x)}", key)
        if not math.isfinite(x):
            self.fail(f"must be a finite number, got {x}", key)
        if bounded and abs(x) > MAX_MAGNITUDE:
            self.fail(f"must be within ±{e(MAX_MAGNITUDE)} ({DOCS}), got {show(x)}", key)
        return float(x)


def show(x) -> str:
    try:
        text = repr(x)
    except ValueError:                  # an integer of more than 4300 digits
        text = f"an integer of about {int(x.bit_length() * 0.30103)} digits"
    return text if len(text) <= 60 else text[:57] + "..."


def did_you_mean(word: str, valid) -> str:
    """The nearest valid names by edit distance (a swap of two letters counts as one
    edit, and an anagram wins a tie: "vnp" → "vpn", not "vrp")."""
    if not isinstance(word, str) or not valid:
        return ""
    scored = sorted((_edits(word, v), sorted(word) != sorted(v), v) for v in valid)
    best = scored[0]
    if best[0] > max(1, len(word) // 3 + 1):
        return ""
    return f" (did you mean '{best[2]}'?)"


def _edits(a: str, b: str) -> int:
    """Damerau–Levenshtein distance (optimal string alignment)."""
    d = [[i + j if i * j == 0 else 0 for j in range(len(b) + 1)] for i in range(len(a) + 1)]
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            d[i][j] = min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1]))
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                d[i][j] = min(d[i][j], d[i - 2][j - 2] + 1)
    return d[len(a)][len(b)]
