"""The checked fields that lesson files share: the table that refuses with a LessonError,
pixels [i, j] and ray paths "primary/reflected" (docs/lessons.md)."""

from __future__ import annotations

from lessons.params import LessonError
from lessons.quantities import RAY_KINDS
from tracer.table import Table, did_you_mean, show


class LessonTable(Table):
    """A table of the lesson file: its refusals are LessonErrors naming file, step and key."""

    def fail(self, message: str, key: str | None = None):
        raise LessonError(f"{self.file}: {self.name}: {f'{key} {message}' if key else message}")


def pixel(t: LessonTable):
    if not t.has("pixel"):
        return None
    value = t.data["pixel"]
    if value is False:
        return False
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(x, int) and not isinstance(x, bool)
                                                               and x >= 0 for x in value)):
        t.fail(f"must be [i, j] (column i, row j from the top) or false (none), got {show(value)}", "pixel")
    return tuple(value)


def ray_path(t: LessonTable, key: str, value=None) -> tuple[str, ...] | None:
    if value is None:
        if not t.has(key):
            return None
        value = t.data[key]
    if not isinstance(value, str):
        t.fail(f"must be a ray path like \"primary/reflected\", got {show(value)}", key)
    parts = tuple(value.split("/"))
    if parts[0] != "primary" or any(p not in RAY_KINDS for p in parts):
        bad = next((p for p in parts if p not in RAY_KINDS), parts[0])
        t.fail(f"must be a path of ray kinds from the primary ray, like \"primary/reflected/transmitted\"; "
               f"'{bad}'{did_you_mean(bad, RAY_KINDS)} is not one of {', '.join(RAY_KINDS)}"
               + ("" if parts[0] == "primary" else " (the path starts with primary)"), key)
    return parts
