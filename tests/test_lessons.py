"""The lessons (lessons/*.toml, docs/lessons.md): every file loads, every step applies and
leaves the state it says, every task is right by its answer and wrong by a near miss, bad
files are refused with file, step, key and choices, and `raytree lesson list` lists them.
(Offscreen snapshots and a real window: tests/test_lessons_viewer.py.)"""

from pathlib import Path

import numpy as np
import pytest

import tracer
from lessons import find_lesson, lesson_paths, params
from lessons.format import ELEMENTS, load_lesson
from lessons.params import LessonError
from lessons.quantities import Model, evaluate, find_ray, fmt
from lessons.runner import FRAME_ELEMENTS, RAY_ELEMENTS, LessonRun
from lessons.slides import SLIDES
from lessons.tasks import check_choice, check_goal, check_number
from tracer.camera import angles_to_vpn
from viewer import cli
from viewer.lesson_cli import settle
from viewer.state import ViewerState

PATHS = lesson_paths()
LESSONS = {path.stem: load_lesson(path) for path in PATHS}
TASKS = [(name, step.number) for name, lesson in LESSONS.items() for step in lesson.steps if step.task]


def test_the_fourteen_lessons_each_have_3_to_8_steps_and_a_task():
    assert len(LESSONS) >= 14
    for name, lesson in LESSONS.items():
        assert 3 <= len(lesson.steps) <= 8, name
        assert lesson.task_count >= 1, name
        assert all(step.text.strip() and step.slides for step in lesson.steps), name


def test_the_lessons_cover_every_slide_in_teaching_order():
    slides = {s for lesson in LESSONS.values() for step in lesson.steps for s in step.slides}
    assert slides == set(SLIDES)
    first = [min(min(step.slides) for step in lesson.steps) for lesson in LESSONS.values()]
    assert first[:5] == sorted(first[:5])             # coordinates, window, VCS, pixels, casting


def test_a_lesson_is_found_by_name_number_or_short_name():
    assert find_lesson("07-shadows") == find_lesson("shadows") == find_lesson("7") == find_lesson("07")
    assert find_lesson("shadws") is None


# ---- the state each step leaves -----------------------------------------------------------

def flatten(table: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, path + "."))
        else:
            out[path] = value
    return out


def expected_parameters(lesson, number: int) -> dict:
    """Every parameter steps 1..number set, with its last value (animations at their end)."""
    expected = {}
    for step in lesson.steps[:number]:
        changes = dict(flatten(step.set or {}))
        if step.animate:
            changes[step.animate.param] = step.animate.end
        for path, value in changes.items():
            for one, other in (("camera.angles", "camera.vpn"), ("camera.vpn", "camera.angles")):
                if path == one:
                    expected.pop(other, None)
            expected[path] = value
    return expected


def same(got, want) -> bool:
    if isinstance(want, str) or isinstance(got, str):
        return got == want
    return np.allclose(np.asarray(got, float), np.asarray(want, float), atol=1e-9)


@pytest.mark.parametrize("name", sorted(LESSONS))
def test_each_step_applies_and_leaves_the_state_the_lesson_says(name):
    lesson = LESSONS[name]
    state = ViewerState(lesson.scene_at(0))
    run = LessonRun(lesson, state)
    try:
        for step in lesson.steps:
            k = step.number
            run.go(k, animate=False)
            settle(state, run)                        # the image, the tree, the highlighted ray
            assert not run.problem, f"{name} step {k}: {run.problem}"
            for path, value in expected_parameters(lesson, k).items():
                if path == "camera.angles":
                    assert same(state.scene.camera.n, angles_to_vpn(*value)), (name, k, path)
                    continue
                try:
                    got = params.read(state.scene, path)
                except KeyError:
                    assert ".transform." in path, (name, k, path)      # checked as the built matrix below
                    continue
                assert same(got, value), (name, k, path, got, value)
            assert state.pixel == (lesson.pixel_at(k) or None)
            shown = lesson.shown_at(k)
            assert state.visible == {e for e in RAY_ELEMENTS if e in shown}
            assert run.hidden == {e for e in FRAME_ELEMENTS if e not in shown}
            assert state.line_mode == lesson.lines_at(k)
            if step.ray:
                assert state.selected_ray is not None and state.rays[state.selected_ray] is find_ray(state.tree, step.ray)
            if step.expand:
                assert run.expanded() is not None, (name, k)
            if step.object_space:
                assert {kind for _, _, kind in run.segments()} >= {"object-ray"}, (name, k)
            assert len(run.labels()) >= len(step.labels), (name, k)
            for watch in step.watch:
                assert not run.value(watch.quantity).startswith(("—", "…")), (name, k, watch.label)
            if step.view == "eye":
                assert np.allclose(state.orbit.eye_position(), state.scene.camera.eye_world)
    finally:
        state.close()


def test_an_animated_transform_builds_the_matrix_it_names():
    lesson = LESSONS["13-transformed-objects"]
    obj = next(o for o in lesson.scene_at(2).objects if o.name == "ellipsoid")
    linear = obj.transform.array[:3, :3]
    assert np.allclose(np.linalg.svd(linear, compute_uv=False), [1.6, 0.9, 0.6])


# ---- animations ------------------------------------------------------------------------------

def test_an_animation_plays_at_frame_rate_is_skippable_and_next_goes_on_after_it():
    lesson = LESSONS["02-window-and-eye"]
    animation = lesson.steps[0].animate
    state = ViewerState(lesson.scene_at(0))
    run = LessonRun(lesson, state)
    try:
        run.go(1)
        assert run.animating and same(state.scene.camera.window, animation.start)
        run.advance(animation.seconds / 2)
        assert same(state.scene.camera.window, animation.value(0.5))
        assert not same(state.scene.camera.window, animation.end)
        run.next()                                    # → during an animation: it ends first
        assert not run.animating and run.number == 1 and same(state.scene.camera.window, animation.end)
        run.next()
        assert run.number == 2 and run.animating
        run.advance(10.0)                             # past its end: it stops there
        assert not run.animating and same(state.scene.camera.eye, lesson.steps[1].animate.end)
        run.previous()
        assert run.number == 1 and run.animating      # a step always starts the same way
        state.undo()                                  # an animation is one undo step, not one per frame
        assert state.can_undo
    finally:
        state.close()


def test_whole_numbers_stay_whole_in_an_animation():
    from lessons.format import Animation
    a = Animation("render.max_depth", 0, 5, 2.0)
    assert [a.value(f) for f in (0.0, 0.3, 0.5, 1.0)] == [0, 2, 2, 5]


# ---- tasks -----------------------------------------------------------------------------------

def model_for(lesson, number: int, scene=None):
    scene = scene if scene is not None else lesson.scene_at(number)
    step = lesson.steps[number - 1]
    quantities = [c.quantity for c in step.task.goal] + ([step.task.answer] if step.task.answer else [])
    reference = tracer.render(lesson.scene_at(number)).image if any(q.of.startswith("image.") for q in quantities) else None
    return Model(scene, lesson.pixel_at(number) or None, reference=reference, render_ok=True)


@pytest.mark.parametrize("name, number", TASKS, ids=[f"{n}-{k}" for n, k in TASKS])
def test_every_task_is_right_by_its_answer_and_wrong_by_a_near_miss(name, number):
    lesson = LESSONS[name]
    task = lesson.steps[number - 1].task
    model = model_for(lesson, number)
    if task.kind == "number":
        value = float(evaluate(task.answer, model))
        count = task.answer.of.startswith("tree.") or task.answer.of == "image.rays"
        miss = 1.0 if count else 3 * task.tolerance
        assert check_number(task, repr(value), model).right is True
        assert check_number(task, fmt(value), model).right is True, "the number as the panel shows it"
        assert check_number(task, repr(value + miss), model).right is False
        assert check_number(task, repr(value - miss), model).right is False
    elif task.kind == "choice":
        value = evaluate(task.answer, model)
        right = fmt(value) if isinstance(value, bool) else str(value)
        assert right in task.choices
        assert check_choice(task, right, model).right is True
        for other in set(task.choices) - {right}:
            assert check_choice(task, other, model).right is False
    else:
        def reached(changes):
            scene = params.build(params.merge(lesson.raw_at(number), changes, "test"), lesson.scene_source, "test")
            return check_goal(task, model_for(lesson, number, scene))
        assert check_goal(task, model).right is not True, "the step itself must not reach its goal"
        assert reached(task.solution).right is True, reached(task.solution).message
        result = reached(task.near_miss)
        assert result.right is False and result.message.startswith("not yet"), result.message


def test_the_runner_checks_answers_live_shows_them_and_can_switch_tasks_off():
    lesson = LESSONS["07-shadows"]
    state = ViewerState(lesson.scene_at(0))
    run = LessonRun(lesson, state)
    try:
        run.go(2)                                     # a number: I_local's red in the shadow
        state.wait_idle(60)
        assert run.submit("0.5").message.startswith("not yet: 0.5 is too high")
        assert run.submit("abc").message == "not yet: 'abc' is not a number"
        assert run.show_answer().right is True and run.answer == "0.1275"
        run.go(1)                                     # a choice
        assert run.choose("ball").right is False and run.choose("nothing").right is True
        run.go(5)                                     # a goal, checked as the scene changes
        state.wait_idle(60)
        run.advance(0.0, now=1e9)
        assert run.result.right is False and "S for L0" in run.result.message
        state.set_light(0, position=tuple(lesson.steps[4].task.solution["light"]["0"]["position"]))
        state.wait_idle(60)
        run.advance(0.0, now=2e9)
        assert run.result.right is True, run.result.message
        run.set_tasks(False)
        assert run.check().message == ""
    finally:
        state.close()


def test_hidden_parts_of_the_frame_are_left_out_of_its_lines_and_labels():
    from viewer.overlay import frame_lines
    lesson = LESSONS["04-pixels-to-rays"]
    state = ViewerState(lesson.scene_at(0))
    run = LessonRun(lesson, state)
    try:
        run.hidden = frozenset({"axes", "window"})
        lines, labels = frame_lines(state.scene, 5.0)
        kept, kept_labels = run.filter_frame(lines, labels)
        assert not {"wcs-x", "wcs-y", "wcs-z", "window"} & set(kept.kinds) and "vcs-u" in kept.kinds
        assert not {"X", "Y", "Z", "window"} & {lb.text for lb in kept_labels}
        run.hidden = frozenset({"labels"})
        assert run.filter_frame(lines, labels)[1] == []
        assert set(ELEMENTS) == set(FRAME_ELEMENTS) | set(RAY_ELEMENTS)
    finally:
        state.close()


# ---- bad lesson files ------------------------------------------------------------------------

GOOD = '''title = "T"
scene = "whitted.toml"
[[step]]
slide = 3
text = "x"
set.image.width = 160
set.image.height = 120
pixel = [60, 60]
'''

BAD = [
    ("animte = { param = \"camera.eye\" }", "step 1: unknown key 'animte' (did you mean 'animate'?); valid keys: slide,"),
    ("animate = { param = \"camera.eye\", form = [0, 0, -3], to = [0, 0, -4] }",
     "step 1: animate: unknown key 'form' (did you mean 'from'?); valid keys: param, from, to, seconds"),
    ("animate = { param = \"camra.eye\", from = [0, 0, -3], to = [0, 0, -4] }",
     "step 1: animate: unknown table 'camra' (did you mean 'camera'?); valid tables: camera, image"),
    ("animate = { param = \"render.samples_per_pixel\", from = 1, to = 16 }", "cannot animate samples_per_pixel"),
    ("animate = { param = \"camera.eye\", from = [0, 0, -3], to = [0, 0, 3] }",
     "step 1: animate: to: [camera]: eye must have en < 0"),
    ("set.camera.vnp = [0, 0, 1]", "step 1: set: [camera]: unknown key 'vnp' (did you mean 'vpn'?); valid keys: vrp, vpn,"),
    ("set.camera.window = [1, -1, -1, 1]", "step 1: set: [camera]: window must have wl < wr and wb < wt"),
    ("set.object.glas.radius = 2", "step 1: set: object: no object 'glas': the scene has objects 0..2 (named floor, mirror ball, glass ball)"),
    ("hide = [\"axis\"]", "step 1: hide names 'axis' (did you mean 'axes'?), which is not one of axes, frame, window"),
    ("ray = \"primary/refracted\"", "'refracted' (did you mean 'reflected'?) is not one of primary, reflected, transmitted"),
    ("lines = \"rows\"", "step 1: lines must be one of pixel, row, column, got 'rows' (did you mean 'row'?)"),
    ("view = \"eyes\"", "step 1: view must be one of eye, reset, got 'eyes' (did you mean 'eye'?)"),
    ("task = { question = \"q\", answer = { of = \"shadow.ndotl\", light = 0 } }",
     "step 1: task: answer: of must be one of param, camera.n,"),
    ("task = { question = \"q\", answer = { of = \"camera.n\", component = \"w\" } }",
     "step 1: task: answer: component must be one of x, y, z (or 0, 1, 2), got 'w'"),
    ("task = { question = \"q\", answer = { of = \"shadow.S\", light = 3 } }",
     "step 1: task: answer: light 3: the scene has lights 0..1"),
    ("task = { question = \"q\", goal = { of = \"shadow.S\", light = 0, below = 0.1 }, solution = {} }",
     "step 1: task: near_miss is missing: a goal needs solution and near_miss"),
    ("task = { question = \"q\", answer = { of = \"ray.object\" } }", "step 1: task: answer ray.object is a text: give choices"),
    ("label = [{ text = \"a\", object = \"ball\", light = 0 }]", "step 1: label 0: must name exactly one place to label"),
]


@pytest.mark.parametrize("line, message", BAD, ids=[m[:40] for _, m in BAD])
def test_a_bad_step_names_the_file_the_step_the_key_and_the_choices(tmp_path, line, message):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD + line + "\n")
    with pytest.raises(LessonError) as error:
        load_lesson(path)
    assert str(error.value).startswith(f"{path}: "), str(error.value)
    assert message in str(error.value)


@pytest.mark.parametrize("text, message", [
    (GOOD.replace("slide = 3", "slide = 40"), "step 1: slide must be a slide number 1-31 or a list of them, got 40"),
    (GOOD.replace("whitted.toml", "whited.toml"), "lesson: scene names no scene file 'whited.toml' (did you mean 'whitted.toml'?)"),
    (GOOD.replace('title = "T"\n', ""), "lesson: title is missing"),
    (GOOD.replace("pixel = [60, 60]", "pixel = [500, 3]"), "step 1: pixel (500, 3) is outside the 160x120 image"),
    (GOOD + "[[step]]\nslide = 1\ntext = \"\"\"\nunclosed", "TOML syntax error"),
])
def test_a_bad_lesson_file_is_refused_in_one_line(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(LessonError, match=None) as error:
        load_lesson(path)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_command_line_refuses_a_bad_lesson_with_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD + "hide = [\"axis\"]\n")
    for argv in (["lesson", str(path)], ["snapshot", str(path), "-o", str(tmp_path)]):
        assert cli.main(argv) == 2
        assert "step 1: hide names 'axis' (did you mean 'axes'?)" in capsys.readouterr().err
    assert cli.main(["lesson", "shadws"]) == 2
    assert "no lesson 'shadws' (did you mean 'shadows'?)" in capsys.readouterr().err
    assert cli.main(["lesson", "07", "--step", "9"]) == 2
    assert "lesson 07-shadows has steps 1..5" in capsys.readouterr().err


def test_raytree_lesson_list_prints_name_steps_title(capsys):
    assert cli.main(["lesson", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(LESSONS)
    for line, (name, lesson) in zip(lines, LESSONS.items()):
        got_name, steps, title = line.split(maxsplit=2)
        assert (got_name, int(steps), title) == (name, len(lesson.steps), lesson.title)
    assert lines[0].startswith("01-coordinates ") and lines[-1].startswith("15-meshes ")


def test_raytree_lesson_needs_a_display(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["lesson", "01"]) == 2
    assert "no display" in capsys.readouterr().err


def test_the_example_of_docs_lessons_md_plays_and_its_tasks_check(tmp_path):
    text = (Path(__file__).resolve().parents[1] / "docs" / "lessons.md").read_text()
    example = text.split("## An example", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "15-my-lesson.toml"
    path.write_text(example)
    lesson = load_lesson(path)
    assert len(lesson.steps) == 3 and lesson.task_count == 3
    LESSONS[lesson.name] = lesson
    try:
        for step in lesson.steps:
            test_every_task_is_right_by_its_answer_and_wrong_by_a_near_miss(lesson.name, step.number)
    finally:
        del LESSONS[lesson.name]


def test_the_docs_list_every_slide_as_the_lessons_name_it():
    from lessons.slides import SLIDES

    text = (Path(__file__).resolve().parent.parent / "docs" / "lessons.md").read_text()
    for number, title in SLIDES.items():
        assert f"| {number} | {title} |" in text, number
