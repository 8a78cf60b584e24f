"""Scripted lessons that walk through the lecture, one TOML file each (docs/lessons.md).

- ``format.py`` (with ``fields.py``, ``task_format.py``): a lesson file → frozen data, every
  key checked; ``params.py``: scene parameters by path; ``quantities.py`` and ``tasks.py``:
  the numbers a task asks about, computed from the tracer, and the checks; ``runner.py``: a
  lesson played on a ``viewer.state.ViewerState`` (GL-free, imgui-free: a step changes
  state, never draws). The panel that draws it is ``viewer/lesson_panel.py``.
"""

from __future__ import annotations

from pathlib import Path

from lessons.params import LessonError

LESSONS_DIR = Path(__file__).resolve().parent


def lesson_paths() -> list[Path]:
    """The lessons that come with raytree, in teaching order (their file names start with it);
    relative to the working directory when they are under it (messages read shorter)."""
    return [_short(p) for p in sorted(LESSONS_DIR.glob("*.toml"))]


def _short(path: Path) -> Path:
    try:
        return path.relative_to(Path.cwd())
    except ValueError:
        return path


def find_lesson(name: str) -> Path | None:
    """A lesson by file name ("07-shadows"), by its name without the number ("shadows"), by its
    number ("7", "07"), or a path to a lesson file; None if nothing matches."""
    path = Path(name)
    if path.suffix == ".toml" and path.is_file():
        return path
    for candidate in lesson_paths():
        number, _, rest = candidate.stem.partition("-")
        if name in (candidate.stem, rest) or (name.isdigit() and number.isdigit() and int(name) == int(number)):
            return candidate
    return None


def is_lesson_file(path: Path) -> bool:
    """Whether a .toml file is a lesson (it has [[step]] tables) rather than a scene."""
    import tomllib  # noqa: PLC0415

    try:
        return "step" in tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


__all__ = ["LESSONS_DIR", "LessonError", "find_lesson", "is_lesson_file", "lesson_paths"]
