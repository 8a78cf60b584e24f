"""Every way into the viewer passes the scene file's checks: an edit in a panel, a scene
set by a script, a session file. A refusal keeps the last valid state and says why, in
the loader's words."""

import math

import numpy as np
import pytest

import tracer
from tracer.writer import scene_to_dict
from viewer.state import ViewerState


@pytest.fixture
def state(whitted):
    s = ViewerState(whitted.with_settings(width=64, height=48))
    assert s.wait_idle(120)
    yield s
    s.close()


def file_message(scene, table, key, value):
    """What the loader says about a scene file holding ``value`` at ``table``'s ``key``."""
    data = scene_to_dict(scene)
    (data[table] if not isinstance(table, tuple) else data[table[0]][table[1]])[key] = value
    with pytest.raises(tracer.SceneError) as refused:
        tracer.parse_scene(data, "edit")
    return str(refused.value)


BAD_EDITS = [   # (what a user typed, the state method and its arguments, the scene-file table)
    ("VRP x typed as 1e308 (inf in a float field)", "set_camera", {"vrp": (math.inf, 1.0, 3.0)}, "camera"),
    ("nan for VRP z", "set_camera", {"vrp": (0.0, 1.0, math.nan)}, "camera"),
    ("wl > wr", "set_camera", {"window": (1.0, -1.0, -0.75, 0.75)}, "camera"),
    ("wl = wr", "set_camera", {"window": (1.0, 1.0, -0.75, 0.75)}, "camera"),
    ("nan in the eye", "set_camera", {"eye": (0.0, math.nan, -7.0)}, "camera"),
    ("zero vpn", "set_camera", {"vpn": (0.0, 0.0, 0.0)}, "camera"),
    ("ior 0", "set_material", {"ior": 0.0}, ("material", "glass")),
    ("ior -1", "set_material", {"ior": -1.0}, ("material", "glass")),
    ("nan shininess", "set_material", {"shininess": math.nan}, ("material", "glass")),
    ("negative ka", "set_material", {"ka": -0.5}, ("material", "glass")),
    ("width 0", "set_render", {"width": 0}, "image"),
    ("samples 5", "set_render", {"samples_per_pixel": 5}, "render"),
    ("negative min_contribution", "set_render", {"min_contribution": -1.0}, "render"),
]


@pytest.mark.parametrize("what, method, changes, table", BAD_EDITS, ids=[b[0] for b in BAD_EDITS])
def test_an_edit_a_scene_file_would_refuse_is_refused_with_the_same_message(state, what, method, changes, table):
    before = state.scene
    args = ("glass",) if method == "set_material" else ()
    assert not getattr(state, method)(*args, **changes)
    assert state.scene is before and not state.can_undo            # the last valid scene stays
    (key, value), = changes.items()
    assert state.message == file_message(before, table, key, list(value) if isinstance(value, tuple) else value)
    assert state.message.startswith("edit: ")


def test_a_nan_light_position_is_refused_and_the_image_stays_finite(state):
    assert state.wait_image(60)
    assert not state.set_light(0, position=(math.nan, 7.0, -2.0))
    assert "light 0: position must be a finite number, got nan" in state.message
    assert state.wait_image(60) and np.isfinite(state.progressive.image).all()
    assert np.isfinite(state.orbit.view_matrix()).all()


def test_up_parallel_to_n_is_refused_as_in_a_file(state):
    n = tuple(state.scene.camera.n)
    assert not state.set_camera(up=n)
    assert state.message == file_message(state.scene, "camera", "up", list(n))
    assert "parallel" in state.message


def test_a_valid_edit_after_a_refusal_is_taken_and_clears_the_message(state):
    assert not state.set_camera(vrp=(0.0, math.nan, 3.0))
    assert state.set_camera(vrp=(0.0, 1.5, 3.0))
    assert state.message == "" and state.scene.camera.vrp == (0.0, 1.5, 3.0)


def test_an_edit_keeps_what_it_did_not_touch(state):
    before = state.scene
    state.set_camera(vrp=(0.0, 1.5, 3.0))
    assert state.scene.objects is before.objects and state.scene.materials is before.materials
    assert state.scene.render is before.render and state.scene.image is before.image
    state.set_material("glass", ior=1.33)
    assert state.scene.materials["glass"].ior == 1.33
    assert state.scene.materials["mirror"] is before.materials["mirror"]


def test_a_script_s_scene_is_checked_too(state, whitted):
    import dataclasses
    bad = dataclasses.replace(whitted, camera=dataclasses.replace(whitted.camera, vrp=(math.nan, 0.0, 0.0)))
    before = state.scene
    assert not state.set_scene(bad)
    assert state.scene is before and "vrp must be a finite number, got nan" in state.message


def test_the_loader_s_size_and_work_limits_apply_to_edits(state):
    """Width 100000 took 5.2 GB in 18 s. The viewer asks the loader: whatever limit the
    loader sets on a file's image size applies to an edit, with the loader's message."""
    data = scene_to_dict(state.scene)
    data["image"]["width"] = 100_000
    with pytest.raises(tracer.SceneError) as refused:
        tracer.parse_scene(data, "edit")
    assert "width must be at most 16384" in str(refused.value)
    assert not state.set_render(width=100_000)
    assert state.message == str(refused.value) and state.scene.image.width == 64


# ---- sessions: data with a schema ----------------------------------------------------------

def write_session(tmp_path, body, name="s.json"):
    import json
    path = tmp_path / name
    path.write_text(json.dumps(body))
    return path


def test_a_session_without_a_scene_keeps_the_scene_on_show(state, tmp_path):
    """{"raytree_session": 1} closed the window with KeyError: 'scene'."""
    before = state.scene
    path = write_session(tmp_path, {"raytree_session": 1})
    assert state.open_path(path)
    assert state.scene is before and state.message == "" and "no scene in it" in state.status
    assert state.pixel is None and state.theme == "dark"


def test_a_session_s_pixel_outside_its_image_is_refused_naming_file_and_key(state, tmp_path, whitted):
    """"pixel": [1000, 1000] for a 320x240 image closed the window (ValueError from _retrace)."""
    path = write_session(tmp_path, {"raytree_session": 1, "scene": scene_to_dict(whitted), "pixel": [1000, 1000]})
    before = state.scene
    assert not state.open_path(path)
    assert state.scene is before and state.pixel is None
    assert state.message == (f"{path}: session: pixel [1000, 1000] is outside the 320x240 image "
                             "(columns 0..319, rows 0..239)")


def test_the_frame_s_open_reads_off_the_frame_and_refuses_alike(state, tmp_path, whitted):
    path = write_session(tmp_path, {"raytree_session": 1, "scene": scene_to_dict(whitted), "pixel": [1000, 1000]})
    state.ask_open(path)
    assert state.busy and "opening" in state.status
    assert state.wait_idle(30)
    assert "pixel [1000, 1000] is outside the 320x240 image" in state.message and state.scene.image.width == 64


def test_a_session_brings_back_what_is_shown_and_the_layout(state, whitted, tmp_path):
    state.select_pixel((7, 9))
    state.set_visible("shadow", False)
    state.set_min_weight(0.05)
    state.set_line_mode("row")
    state.set_theme("light")
    state.larger_text()
    state.zoom_view(3)
    path = state.save_session(tmp_path / "s.json")
    other = ViewerState(whitted)
    try:
        assert other.open_path(path)
        assert other.pixel == (7, 9) and other.visible == state.visible and other.min_weight == 0.05
        assert other.line_mode == "row" and other.theme == "light" and other.font_scale == pytest.approx(1.15)
        assert other.orbit.distance == pytest.approx(state.orbit.distance)
    finally:
        other.close()


def test_an_old_session_with_only_yaw_and_pitch_opens(state, tmp_path, whitted):
    path = write_session(tmp_path, {"raytree_session": 1, "scene": scene_to_dict(whitted), "pixel": [5, 6],
                                    "view": {"yaw": 30, "pitch": 10}})
    assert state.open_path(path)
    assert (state.orbit.yaw, state.orbit.pitch) == (30.0, 10.0) and state.pixel == (5, 6)


def test_a_session_may_name_its_scene_file_only(state, tmp_path):
    path = write_session(tmp_path, {"raytree_session": 1, "scene_file": str(tracer.DEFAULT_SCENE)})
    assert state.open_path(path)
    assert state.scene.image.width == 320 and state.scene.source == tracer.DEFAULT_SCENE


SESSION_REFUSALS = [   # (the session's keys besides the version, what the message must say)
    ({"pixel": "middle"}, "session: pixel must be [i, j], two whole numbers, or null, got 'middle'"),
    ({"pixle": [1, 2]}, "session: unknown key 'pixle' (did you mean 'pixel'?)"),
    ({"layout": {"theme": "neon"}}, "layout: theme must be one of dark, light, got 'neon'"),
    ({"layout": {"text_size": 40}}, "layout: text_size must be <= 3.0, got 40"),
    ({"view": {"target": [0, 0, 0], "distance": -1}}, "view: distance must be > 0, got -1"),
    ({"view": {"yaw": float("nan")}}, "view: yaw must be a finite number, got nan"),
    ({"view": {"pitch": 120}}, "view: pitch must be between -90 and 90 degrees, got 120"),
    ({"visible": ["primary", "sparkles"]}, "session: visible must name ray kinds among primary"),
    ({"min_weight": -1}, "session: min_weight must be >= 0, got -1"),
    ({"line_mode": "diagonal"}, "session: line_mode must be one of pixel, row, column, got 'diagonal'"),
    ({"scene": {"camera": {"vrp": [0, 0, float("nan")]}}}, "s.json: scene: [camera]: vrp must be a finite number, got nan"),
    ({"scene": []}, "session: scene must be a table {...} or null, got []"),
    ({"scene_file": "no-such.toml"}, "no-such.toml: no such scene file"),
    ({"view": [1, 2]}, "session: view must be a table {...} or null, got [1, 2]"),
]


@pytest.mark.parametrize("keys, says", SESSION_REFUSALS, ids=[s for _, s in SESSION_REFUSALS])
def test_a_wrong_session_is_refused_with_a_message_naming_the_key(state, tmp_path, keys, says):
    before, theme = state.scene, state.theme
    assert not state.open_path(write_session(tmp_path, {"raytree_session": 1, **keys}))
    assert says in state.message and str(tmp_path) in state.message, state.message
    assert state.scene is before and state.theme == theme


@pytest.mark.parametrize("text, says", [("{not json", "not a raytree session"), ("[]", "not a raytree session"),
                                        ('{"raytree_session": 2}', "is version 2; this viewer reads version 1"),
                                        ("[" * 100_000, "not a raytree session")])
def test_what_is_not_a_session_is_refused(state, tmp_path, text, says):
    path = tmp_path / "s.json"
    path.write_text(text)
    assert not state.open_path(path) and says in state.message


def test_random_sessions_never_raise_and_never_leave_a_broken_state(state, tmp_path, whitted):
    """Seeded: sessions with keys set to values of every JSON type; each is taken or
    refused with a message, and the state stays finite and consistent."""
    rng = np.random.default_rng(13)
    values = [None, True, 0, -1, 1000, 2.5, float("nan"), float("inf"), "", "light", [], [1], [1, 2], [0.5, 0.5],
              [1, 2, 3], ["primary"], {}, {"theme": "light"}, {"yaw": 1e308}, {"target": [1e308, 0, 0], "distance": 1e308}]
    keys = ["scene_file", "pixel", "view", "visible", "min_weight", "line_mode", "layout", "lesson", "step", "scene"]
    taken = 0
    for k in range(150):
        body = {"raytree_session": 1, "scene": scene_to_dict(whitted)}
        for key in rng.choice(keys, size=rng.integers(1, 4), replace=False):
            body[str(key)] = values[rng.integers(len(values))]
        try:
            import json
            path = tmp_path / f"r{k}.json"
            path.write_text(json.dumps(body))
        except ValueError:
            continue
        taken += state.open_path(path)
        assert state.orbit.finite() and np.isfinite(state.orbit.view_matrix()).all()
        w, h = state.scene.image.width, state.scene.image.height
        assert state.pixel is None or (0 <= state.pixel[0] < w and 0 <= state.pixel[1] < h)
    assert 0 < taken < 150
