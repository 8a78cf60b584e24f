"""``raytree lesson list``, ``raytree lesson NAME [--step K]`` (the viewer at that step) and the
lesson side of ``raytree snapshot`` (one PNG per step, offscreen). docs/lessons.md.

GL, the window and the GUI are imported only inside the functions that draw.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from lessons import find_lesson, is_lesson_file, lesson_paths
from lessons.format import Lesson, load_lesson
from lessons.runner import LessonRun
from tracer.cli import Parser, UsageError
from tracer.table import did_you_mean


def lesson(argv: list[str]) -> int:
    if not argv:
        raise UsageError("raytree lesson: name a lesson to play; `raytree lesson list` lists them")
    if argv[:1] == ["list"]:
        Parser(prog="raytree lesson list", description="The lessons: NAME  STEPS  TITLE.").parse_args(argv[1:])
        print("\n".join(list_lines()))
        return 0
    from viewer.cli import _size, need_display, run_window  # noqa: PLC0415

    p = Parser(prog="raytree lesson", description="Play a lesson in the viewer; `raytree lesson list` lists them "
                                                  "(NAME  STEPS  TITLE). →, Space, PageDown: next step; ←, PageUp: "
                                                  "previous. docs/lessons.md")
    p.add_argument("name", help="a lesson: its name (07-shadows), the name without its number (shadows), "
                                "its number (7), or a lesson file")
    p.add_argument("--step", type=int, default=1, help="start at step K (default 1)")
    p.add_argument("--no-tasks", action="store_true", help="a demonstration: no task is asked or checked")
    p.add_argument("--size", type=_size, default=(1600, 900), help="window size WxH (default 1600x900)")
    p.add_argument("--frames", type=int, help=argparse.SUPPRESS)
    p.add_argument("--seconds", type=float, help=argparse.SUPPRESS)
    p.add_argument("--screenshot", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    found = open_lesson(args.name, "raytree lesson")
    step = check_step(found, args.step, "raytree lesson")
    need_display("raytree lesson")
    from viewer.state import ViewerState  # noqa: PLC0415

    runs = []

    def start(state):
        runs.append(LessonRun(found, state, tasks=not args.no_tasks))
        runs[0].go(step)
        return runs[0]
    status = run_window(lambda: ViewerState(found.scene_at(0)), args, start, f"raytree: {found.title}")
    if runs:      # where the class stopped: the next lecture can start there
        print(f"raytree: {found.name}: left at step {runs[0].number} of {len(found.steps)} "
              f"(raytree lesson {found.name} --step {runs[0].number} goes on from there)", file=sys.stderr)
    return status


def names_a_lesson(name: str) -> bool:
    """Whether ``raytree snapshot NAME`` means a lesson: a lesson's name, or a lesson file."""
    path = Path(name)
    if path.is_file():
        return is_lesson_file(path)
    return find_lesson(name) is not None


def list_lines() -> list[str]:
    """``NAME  STEPS  TITLE``, one line per lesson, in teaching order."""
    lessons = [load_lesson(path) for path in lesson_paths()]
    width = max((len(x.name) for x in lessons), default=4)
    return [f"{x.name:<{width}}  {len(x.steps):>5}  {x.title}" for x in lessons]


def open_lesson(name: str, prog: str) -> Lesson:
    path = find_lesson(name)
    if path is None:
        names = [p.stem for p in lesson_paths()]
        short = [n.partition("-")[2] for n in names]
        raise UsageError(f"{prog}: no lesson '{name}'{did_you_mean(name, names + short)}; "
                         f"lessons: {', '.join(names)} (raytree lesson list)")
    return load_lesson(path)


def check_step(found: Lesson, step: int | None, prog: str) -> int:
    if step is not None and not 1 <= step <= len(found.steps):
        raise UsageError(f"{prog}: --step {step}: lesson {found.name} has steps 1..{len(found.steps)}")
    return step or 1


def settle(state, run, timeout: float = 600) -> None:
    """Wait until the step's image and tree are traced and the lesson took them (snapshots, tests)."""
    state.wait_image(timeout)
    state.wait_idle(timeout)
    run.advance(0.0, now=float("inf"))         # picks the highlighted ray, keeps the image, checks a goal
    state.wait_idle(timeout)


def snapshot_lesson(found: Lesson, out: Path, size=(1600, 900), steps=None, tasks: bool = True,
                    options=None) -> list[Path]:
    """One PNG of the whole viewer frame (or of ``options.pane``) per step (``steps``: some of
    them), through EGL; each animation is shown at its end value (``viewer.snapshot``)."""
    from PIL import Image  # noqa: PLC0415

    from viewer.snapshot import Options, snap_lesson  # noqa: PLC0415

    options = options or Options(size=size)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for number, shot in snap_lesson(found, options, steps, tasks=tasks):
        path = out / f"{found.name}-step{number:02d}{'-' + options.pane if options.pane else ''}.png"
        Image.fromarray(shot.rgb).save(path)
        paths.append(path)
        print(f"raytree: wrote {path}", file=sys.stderr)
    return paths
