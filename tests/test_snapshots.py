"""Golden snapshots of the viewer and of every lesson step, through the offscreen EGL path
of `raytree snapshot` (docs/snapshots.md).

Each case is tested twice: ``test_numbers`` (tier 1, every machine: what the frame shows,
as numbers, against ``tests/snapshots/NAME.npz``) and ``test_picture`` (tier 2 on Mesa
llvmpipe: the pixels against ``tests/snapshots/NAME.png``; tier 3 on any other driver: a
smoke render). ``pytest --update-snapshots`` writes the goldens anew, only on purpose.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

pytest.importorskip("moderngl")
import tracer  # noqa: E402
from lessons import lesson_paths  # noqa: E402
from lessons.format import load_lesson  # noqa: E402
from viewer.snapshot import Options, snap_lesson, snap_scene  # noqa: E402

import snapshot_check as check  # noqa: E402

SCENES = Path(tracer.DEFAULT_SCENE).parent
SMALL, LARGE = (800, 450), (1600, 900)
WHITTED_PIXEL = (100, 150)      # its primary ray hits the glass ball: R, T, five levels deep


@dataclasses.dataclass(frozen=True)
class Case:
    scene: str                       # a file under assets/scenes
    options: Options
    settings: tuple = ()             # scene.with_settings(**dict(settings))

    def load(self) -> tracer.Scene:
        scene = tracer.load_scene(SCENES / self.scene)
        return scene.with_settings(**dict(self.settings)) if self.settings else scene


VIEWER = {
    "whitted": Case("whitted.toml", Options(SMALL)),
    "whitted-pixel": Case("whitted.toml", Options(LARGE, pixel=WHITTED_PIXEL)),
    "whitted-inspector": Case("whitted.toml", Options(SMALL, pixel=WHITTED_PIXEL, expand=0, pane="inspector")),
    "mirrors-deep-tree": Case("mirrors.toml", Options(SMALL, pixel=(54, 42), pane="tree"),
                              (("width", 160), ("height", 120), ("samples_per_pixel", 1))),
    "whitted-projector": Case("whitted.toml", Options(SMALL, theme="light", pixel=WHITTED_PIXEL)),
    "whitted-pixel-grid": Case("whitted.toml", Options(SMALL, pixel=(5, 6)), (("width", 16), ("height", 12))),
    "knot-mesh": Case("knot.toml", Options(SMALL, pixel=(90, 55)), (("width", 160), ("height", 120))),
    "whitted-eye": Case("whitted.toml", Options(SMALL, pixel=WHITTED_PIXEL, view="eye")),
    "whitted-image-pane": Case("whitted.toml", Options(SMALL, pixel=WHITTED_PIXEL, pane="image")),
    "whitted-slide": Case("whitted.toml", Options(LARGE, scale=1.5, pixel=WHITTED_PIXEL, view=(200.0, 30.0),
                                                  expand=("primary", "transmitted"))),
}
LESSONS = {lesson.name: (lesson.path, len(lesson.steps)) for lesson in map(load_lesson, lesson_paths())}
LESSON_OPTIONS = Options(SMALL)
STEPS = {f"{name}-step{k:02d}": (name, k) for name, (_, count) in LESSONS.items() for k in range(1, count + 1)}
NAMES = [*VIEWER, *STEPS]


# ---- the machine, the flag, the frames ------------------------------------------------------

@pytest.fixture(scope="session")
def backend() -> check.Backend:
    return check.backend()


class Shots:
    """Each case's Shot, taken on first use: a lesson's steps all at once, in order, in one
    context, as `raytree snapshot LESSON` takes them. Drawn where there is EGL, else only
    recorded (the same set-up, no GL)."""

    def __init__(self, draw: bool):
        self.draw, self.shots = draw, {}

    def __getitem__(self, name: str):
        if name not in self.shots:
            if name in VIEWER:
                case = VIEWER[name]
                self.shots[name] = snap_scene(case.load(), case.options, draw=self.draw)
            else:
                lesson = STEPS[name][0]
                for k, shot in snap_lesson(load_lesson(LESSONS[lesson][0]), LESSON_OPTIONS, draw=self.draw):
                    self.shots[f"{lesson}-step{k:02d}"] = shot
        return self.shots[name]


@pytest.fixture(scope="session")
def shots(backend) -> Shots:
    return Shots(draw=backend.renderer is not None)


def options_of(name: str) -> Options:
    return VIEWER[name].options if name in VIEWER else LESSON_OPTIONS


# ---- tier 1: the numbers, on every machine ------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_numbers(name, shots, update_snapshots):
    data = shots[name].data
    path = check.GOLDEN / f"{name}.npz"
    if update_snapshots:
        check.save_data(path, data)
        return
    if not path.exists():
        pytest.fail(f"{name}: no golden {path.name}; write it on purpose with `pytest --update-snapshots`")
    reasons = check.compare_data(data, check.load_data(path))
    assert not reasons, f"{name}: the numbers differ from {path.name}:\n  " + "\n  ".join(reasons)


# ---- tiers 2 and 3: the picture -----------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_picture(name, shots, backend, update_snapshots):
    if backend.tier is None:
        pytest.skip(f"{backend.why}: only the numbers are compared here")
    shot, options = shots[name], options_of(name)
    if backend.tier == "smoke":
        return _smoke(name, shot, options)
    path = check.GOLDEN / f"{name}.png"
    if update_snapshots:
        check.save_png(path, shot.rgb)
        return
    if not path.exists():
        pytest.fail(f"{name}: no golden {path.name}; write it on purpose with `pytest --update-snapshots`")
    golden = check.read_png(path)
    diff = check.compare_pixels(shot.rgb, golden, shot.data["layout"], options.scale)
    if diff:
        written = check.write_failure(name, shot.rgb, golden)
        pytest.fail(f"{name}: the frame differs from {path.name}: {diff.reason()}\n  "
                    + "\n  ".join(str(p) for p in written))


def _smoke(name, shot, options):
    """Tier 3: any driver draws a frame of the right size, not blank, and the ray tree's
    pixels differ from the same frame without it."""
    without = rect = None
    if name in VIEWER and options.pixel is not None and options.pane in (None, "scene"):
        case = VIEWER[name]
        without = snap_scene(case.load(), dataclasses.replace(options, pixel=None, expand=None)).rgb
        rect = [v * options.scale for v in shot.data["layout"][0]]
    reasons = check.smoke(shot.rgb, options.size, without, rect)
    assert not reasons, f"{name} on {shot.renderer}: " + "; ".join(reasons)


def test_every_golden_belongs_to_a_case(update_snapshots):
    """A golden of a case that is gone is an error (`--update-snapshots` removes it)."""
    stale = sorted(p for p in check.GOLDEN.glob("*.*") if p.suffix in (".npz", ".png") and p.stem not in NAMES)
    if update_snapshots:
        for path in stale:
            path.unlink()
        return
    assert not stale, f"goldens of no case (remove them, or run `pytest --update-snapshots`): {[p.name for p in stale]}"


def test_without_gl_the_same_numbers_are_recorded(shots, backend):
    """Where there is no EGL, tier 1 records with no GL context at all: the same numbers as
    the frames drawn here (a scene with view, scale and an expanded ray; a whole lesson)."""
    if backend.renderer is None:
        pytest.skip(f"{backend.why}: nothing drawn here to compare with")
    case = VIEWER["whitted-slide"]
    assert check.compare_data(snap_scene(case.load(), case.options, draw=False).data, shots["whitted-slide"].data) == []
    name = "13-transformed-objects"
    for k, shot in snap_lesson(load_lesson(LESSONS[name][0]), LESSON_OPTIONS, draw=False):
        assert shot.rgb is None
        assert check.compare_data(shot.data, shots[f"{name}-step{k:02d}"].data) == [], f"step {k}"
