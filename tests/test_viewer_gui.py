"""The viewer worked as a user works it, headless: the whole frame in an EGL framebuffer,
scripted mouse, keys and typed text through ImGui's io (tests/gui_driver.py). One test
per defect found by driving it so, then a seeded random-input run."""

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("moderngl")
from imgui_bundle import imgui  # noqa: E402

import tracer  # noqa: E402
from tracer.writer import scene_to_dict  # noqa: E402
from viewer.glyphs import shown  # noqa: E402
from viewer.orbit import FAR_LIMIT, project  # noqa: E402

from conftest import gl_target  # noqa: E402
from gui_driver import Driver  # noqa: E402

SIZE = (1600, 900)
#: Seconds a frame may take in these tests: generous, as the tracer's threads, llvmpipe's
#: and other work share two cores (a frame alone takes 0.02-0.2 s here).
FRAME_BOUND = 10.0


@pytest.fixture(scope="module", autouse=True)
def egl():
    with gl_target((64, 64)):
        pass                                     # skips unless EGL on llvmpipe works here


@pytest.fixture
def small(whitted):
    return whitted.with_settings(width=64, height=48)


@pytest.fixture
def driver(small, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                  # Ctrl+S and the PNGs land here
    with Driver.open(small, SIZE) as d:
        yield d


# ---- 1. opening sessions never closes the window -------------------------------------------

def open_by_dialog(d, path):
    d.key("o", ctrl=True)
    d.frame(2)
    d.key("a", ctrl=True)
    d.type(str(path))
    d.key("enter")
    d.settle()


def test_ctrl_o_on_a_session_without_a_scene(driver, tmp_path):
    path = tmp_path / "bare.json"
    path.write_text('{"raytree_session": 1}')
    before = driver.state.scene
    open_by_dialog(driver, path)
    assert driver.state.scene is before and driver.state.message == ""
    assert "no scene in it" in driver.state.status


def test_ctrl_o_on_a_session_whose_pixel_is_outside_its_image(driver, tmp_path, whitted):
    path = tmp_path / "far.json"
    path.write_text(json.dumps({"raytree_session": 1, "scene": scene_to_dict(whitted), "pixel": [1000, 1000]}))
    open_by_dialog(driver, path)
    assert "pixel [1000, 1000] is outside the 320x240 image" in driver.state.message
    assert driver.state.scene.image.width == 64
    driver.frame(2)                                       # and the frames go on


# ---- 2. typed values a scene file would refuse -----------------------------------------------

@pytest.mark.parametrize("label, part, text, says", [
    ("VRP r", 0, "1e308", "vrp must be a finite number, got inf"),
    ("VRP r", 2, "nan", "vrp must be a finite number, got nan"),
    ("window wl wr wb wt", 0, "5", "window must have wl < wr and wb < wt, got [5.0, 2.4, -1.8, 1.8]"),
    ("window wl wr wb wt", 0, "2.4", "window must have wl < wr and wb < wt, got [2.4, 2.4, -1.8, 1.8]"),
])
def test_a_typed_value_a_file_would_refuse_is_refused(driver, label, part, text, says):
    before = driver.state.scene
    driver.type_into(label, text, part=part)
    assert driver.state.scene is before and says in driver.state.message
    assert np.isfinite(driver.state.progressive.image).all()


def test_nan_for_a_light_and_a_shininess_is_refused(driver):
    driver.click_item("Lights")
    driver.type_into("L0 position", "nan", part=0, slider=True)
    assert "light 0: position must be a finite number, got nan" in driver.state.message
    driver.click_item("Camera: the VCS (slides 2-12)")          # folded, so the materials are in sight
    driver.click_item("Lights")
    driver.click_item("Materials")
    driver.click_item("glass")
    driver.type_into("glass/shininess", "nan", slider=True)         # a clamp lets NaN through: the check does not
    assert driver.state.scene.materials["glass"].shininess == 128.0
    assert "material 'glass': shininess must be a finite number, got nan" in driver.state.message
    driver.type_into("glass/shininess", "inf", slider=True)         # clamped to the slider's top
    assert driver.state.scene.materials["glass"].shininess == 256.0 and driver.state.message == ""


@pytest.mark.parametrize("label, text, key, expected", [
    ("max_depth", "100", "max_depth", 12),         # the slider says 0-12
    ("glass/ior", "0", "ior", 0.01),               # ior > 0: the slider's bottom
    ("glass/ior", "-1", "ior", 0.01),
])
def test_ctrl_click_typing_stays_in_the_slider_s_range(driver, label, text, key, expected):
    if label.startswith("glass"):
        driver.click_item("Materials")
        driver.click_item("glass")
    driver.type_into(label, text, slider=True)
    scene = driver.state.scene
    got = scene.render.max_depth if key == "max_depth" else scene.materials["glass"].ior
    assert got == pytest.approx(expected)


def test_theta_is_shown_as_entered(driver):
    phi = driver.state.angles[0]
    driver.type_into("phi, theta", "240", part=1, slider=True)
    assert driver.state.angles == (pytest.approx(phi, abs=1e-5), 240.0)
    n = driver.state.scene.camera.n
    assert np.degrees(np.arctan2(n[1], n[0])) == pytest.approx(-120.0)   # the same n as -120
    driver.frame(3)
    assert driver.state.angles[1] == 240.0


# ---- 3. no frozen frame ------------------------------------------------------------------

def test_a_deep_glass_tree_never_freezes_a_frame(whitted, tmp_path, monkeypatch):
    """max_depth 100 and 16 samples on a glass pixel: a menu click and Ctrl+S took 30 s,
    selecting the pixel 3.3 s. Now every frame returns within a bound while the tree is
    traced, drawn, hovered and saved."""
    monkeypatch.chdir(tmp_path)
    deep = whitted.with_settings(width=64, height=48, max_depth=100, samples_per_pixel=16)
    with Driver.open(deep, SIZE) as d:
        d.frame_seconds.clear()
        d.click(*d.image_point(24, 19))               # the glass ball: thousands of rays
        d.settle(60)
        assert len(d.state.rays) > 1000
        inspector = d.item("prune rays below weight")["rect"]
        for k in range(8):                            # hover down the ray list: highlights
            d.move(inspector[0] + 60, inspector[3] + 30 + 16 * k)
        d.menu("View", "Light theme")     # every line recoloured
        d.key("s", ctrl=True)
        d.settle()
        assert (tmp_path / "raytree-session.json").exists()
        worst = max(d.frame_seconds)
        print(f"deep glass tree: {len(d.state.rays)} rays, {len(d.frame_seconds)} frames, the slowest {worst:.2f} s")
        assert worst < FRAME_BOUND, f"a frame took {worst:.2f} s"


def test_a_burst_of_135_up_presses_stops_when_the_keys_stop(driver):
    """Each press is queued for the frame (viewer.gl.keys): a burst is one press, not a
    backlog that kept the pixel stepping for 50 s."""
    driver.click(*driver.image_point(30, 40))
    driver.settle()
    for burst in range(9):                            # 135 presses, 15 between two frames
        for _ in range(15):
            driver.keys.add(imgui.Key.up_arrow, True)
            driver.keys.add(imgui.Key.up_arrow, False)
        driver.frame()
    after_burst = driver.state.pixel
    driver.frame(20)
    assert driver.state.pixel == after_burst or driver.state.pixel[1] >= after_burst[1] - 1
    assert 40 - driver.state.pixel[1] <= 6                       # a few steps, not 135


def test_a_held_arrow_key_steps_with_imgui_s_repeat_and_stops_on_release(driver):
    driver.click(*driver.image_point(30, 40))
    driver.settle()
    driver.keys.add(imgui.Key.up_arrow, True)
    driver.frame(30)                                  # half a second at ImGui's 1/60 s frames
    held = driver.state.pixel
    assert 2 <= 40 - held[1] <= 8                     # the first step, then its repeat
    driver.keys.add(imgui.Key.up_arrow, False)
    driver.frame(30)
    assert driver.state.pixel == held


def test_opening_a_scene_reads_it_off_the_frame(driver, monkeypatch):
    import threading
    import time as clock
    gate = threading.Event()
    real = tracer.load_scene

    def slow(path=None):
        assert gate.wait(30)
        return real(path)
    monkeypatch.setattr("viewer.files.load_scene", slow)
    driver.menu("Scene", "Open mirrors.toml")
    t0 = clock.perf_counter()
    driver.frame(5)                                   # the file is still being "read"
    assert clock.perf_counter() - t0 < 5 and "opening" in driver.state.status
    gate.set()
    driver.settle()
    assert driver.state.scene.source.name == "mirrors.toml"


# ---- 4. the smaller defects ------------------------------------------------------------------

def test_the_up_parallel_refusal_has_no_missing_glyph(driver):
    driver.type_into("up", "0", part=0)
    n = driver.state.scene.camera.n
    driver.type_into("up", repr(round(float(n[1]), 6)), part=1)
    driver.type_into("up", repr(round(float(n[2]), 6)), part=2)
    message = driver.state.message
    assert "parallel" in message and "−" in message                # the tracer's own minus sign
    text = shown(f"Not applied: {message}")
    assert "?" not in text and "up' = up − (up·n)n" in text        # the shipped font has every glyph of it


def test_the_refusal_moves_no_field_and_the_next_click_lands_where_aimed(driver):
    before = {label: driver.item(label)["rect"] for label in ("up", "window wl wr wb wt", "max_depth")}
    driver.type_into("window wl wr wb wt", "5", part=0)
    assert driver.state.message
    driver.frame()
    after = {label: driver.item(label)["rect"] for label in before}
    assert after == before
    driver.type_into("up", "1", part=0)                            # aimed at up: up it is
    assert driver.state.scene.camera.up == (1.0, 1.0, 0.0) and driver.state.scene.camera.window[1] == 2.4


def test_undo_and_reset_all_take_the_refusal_away(driver):
    driver.type_into("window wl wr wb wt", "5", part=0)
    assert driver.state.message
    driver.key("z", ctrl=True)
    assert driver.state.message == ""
    driver.type_into("window wl wr wb wt", "5", part=0)
    driver.menu("Edit", "Reset all")
    assert driver.state.message == ""


def test_the_menu_bar_status_goes_after_a_few_seconds(driver, monkeypatch):
    import viewer.state_files
    driver.key("s", ctrl=True)
    driver.settle()
    assert driver.state.status.startswith("saved ")
    monkeypatch.setattr(viewer.state_files, "STATUS_SECONDS", 0.0)
    assert driver.state.status == ""


def test_save_frame_as_png_leaves_the_menu_out(driver, tmp_path):
    driver.menu("Scene", "Save frame as PNG")
    shots = []
    for _ in range(4):                                 # what the window loop does (viewer.cli)
        driver.frame()
        if driver.viewer.shot_due:
            shots.append(driver.rgb())
            driver.state.save_frame(shots[-1])
    driver.settle()
    assert len(shots) == 1 and not driver.viewer.menu_was_open
    saved = list(tmp_path.glob("raytree-frame-*.png"))
    assert len(saved) == 1
    from PIL import Image
    picture = np.asarray(Image.open(saved[0]).convert("RGB"))
    driver.frame(2)
    menu_area = (slice(24, 300), slice(0, 260))        # where the Scene menu hangs
    np.testing.assert_array_equal(picture[menu_area], driver.rgb()[menu_area])


def test_escape_closing_a_menu_keeps_the_selected_pixel(driver):
    driver.click(*driver.image_point(10, 10))
    driver.frame()
    driver.click_item("View")
    assert driver.viewer.menu_was_open or driver.frame() is None
    driver.key("escape")
    assert driver.state.pixel == (10, 10)
    driver.frame(2)
    driver.key("escape")                               # no menu open now: Esc clears the selection
    assert driver.state.pixel is None


def scene_in_view(state, aspect=1.6):
    view = state.orbit.view_matrix()
    proj = state.orbit.projection_matrix(aspect, 0.01 * state.radius, 50 * state.radius)
    _, _, visible = project(state.center[None], view, proj, (0, 0, 100, 100))
    return bool(visible[0])


def test_zoom_and_pan_stay_bounded_and_r_restores_the_view(driver):
    x0, y0, x1, y1 = driver.item("orbit")["rect"]
    centre = ((x0 + x1) / 2, (y0 + y1) / 2)
    driver.move(*centre)
    for _ in range(50):
        driver.wheel(-5)                                # 250 notches out
    state = driver.state
    assert state.orbit.distance <= FAR_LIMIT * state.radius * (1 + 1e-9) and scene_in_view(state)
    for _ in range(20):
        driver.drag(centre[0], centre[1], centre[0] + 300, centre[1] + 200, button=1)
    assert np.linalg.norm(state.orbit.target - state.center) <= 2.0 * state.radius * (1 + 1e-9)
    driver.key("r")
    assert scene_in_view(state) and state.orbit.yaw == pytest.approx(215.0)


def test_r_then_undo_keeps_the_scene_in_view(driver):
    """After R while the VRP was far off (inf, then), undo left the 3D pane blank."""
    driver.type_into("VRP r", "1e6", part=0)
    assert driver.state.scene.camera.vrp[0] == 1e6
    driver.key("r")
    driver.key("z", ctrl=True)
    driver.frame(2)
    assert driver.state.scene.camera.vrp[0] == 0.0 and scene_in_view(driver.state)
    x0, y0, x1, y1 = (int(v) for v in driver.item("orbit")["rect"])
    pane = driver.rgb()[y0:y1, x0:x1].astype(int)
    red = (np.abs(pane - [230, 26, 26]).max(axis=2) < 60).sum()
    assert red > 500, "the 3D pane does not show the floor"


# ---- a seeded random-input run ---------------------------------------------------------------

#: Events of the run (RAYTREE_GUI_EVENTS=20000 for a longer one) and its seed.
EVENTS = int(os.environ.get("RAYTREE_GUI_EVENTS", "3000"))
SEED = int(os.environ.get("RAYTREE_GUI_SEED", "13"))
#: Memory the run may take: once warmed up (the first quarter of its events: kernels loaded,
#: llvmpipe's shaders compiled, the font baked at new sizes), and over the whole run.
RSS_GROWTH_MB, RSS_WARM_GROWTH_MB = 500.0, 150.0
# What gets typed into fields: what broke the viewer before, and plain values. Whole numbers
# stay small: a field takes any size the loader allows (up to tracer.limits.MAX_PIXELS),
# and tracing a picture that large would take the run's whole time.
TOKENS = ["nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "0", "-0", "-1", "1", "2", "2.4", "-2.4", "0.5",
          "12", "100", "240", "-360", "360", "1e6", "320", "abc", "", "  ", "3,4", "0x10", "1e", "--1", "+7"]
KEYS = ["up_arrow", "down_arrow", "left_arrow", "right_arrow", "escape", "r", "v", "b", "f", "slash", "f1",
        "z", "y", "s", "o", "equal", "minus", "enter", "tab", "backspace", "a", "q"]
FIELDS = {"input_float3", "input_float4", "input_int2", "slider_float", "slider_float2", "slider_int",
          "drag_float3", "input_text", "color_edit3"}


def rss_mb() -> float:
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS")) / 1024


def finite_state(state) -> None:
    cam = state.scene.camera
    assert state.orbit.finite() and np.isfinite(state.orbit.view_matrix()).all()
    assert np.isfinite([*cam.vrp, *cam.vpn, *cam.up, *cam.window, *cam.eye]).all()
    wl, wr, wb, wt = cam.window
    assert wl < wr and wb < wt and cam.eye[2] < 0
    assert np.isfinite(state.radius) and state.radius > 0
    w, h = state.scene.image.width, state.scene.image.height
    assert state.pixel is None or (0 <= state.pixel[0] < w and 0 <= state.pixel[1] < h)


def random_point(d, rng):
    """A widget's centre mostly (where a user clicks), anywhere sometimes."""
    items = [k for k, v in d.recorder.items.items() if v["frame"] >= imgui.get_frame_count() - 2]
    if items and rng.random() < 0.7:
        x0, y0, x1, y1 = d.recorder.items[items[rng.integers(len(items))]]["rect"]
        return x0 + (x1 - x0) * rng.random(), y0 + (y1 - y0) * rng.random()
    return rng.random() * SIZE[0], rng.random() * SIZE[1]


def random_step(d, rng, tokens) -> str:
    """One random action of a user (a few io events and frames); returns its name."""
    io, action = d.io, str(rng.choice(["click", "drag", "wheel", "key", "type", "menu", "move"],
                                      p=[0.25, 0.1, 0.1, 0.25, 0.15, 0.1, 0.05]))
    _act(d, io, action, rng, tokens)
    return action


def _act(d, io, action, rng, tokens) -> None:
    if action == "click":
        x, y = random_point(d, rng)
        ctrl = rng.random() < 0.1
        io.add_mouse_pos_event(x, y)
        if ctrl:
            io.add_key_event(imgui.Key.mod_ctrl, True)
        button = 0 if rng.random() < 0.85 else 1
        io.add_mouse_button_event(button, True)
        d.frame()
        io.add_mouse_button_event(button, False)
        if ctrl:
            io.add_key_event(imgui.Key.mod_ctrl, False)
        d.events += 3 + 2 * ctrl
        d.frame()
    elif action == "drag":
        x0, y0, x1, y1 = d.item("orbit")["rect"] if rng.random() < 0.6 else (0, 0, *SIZE)
        x, y = x0 + (x1 - x0) * rng.random(), y0 + (y1 - y0) * rng.random()
        button = int(rng.integers(2))
        io.add_mouse_pos_event(x, y)
        io.add_mouse_button_event(button, True)
        d.frame()
        for _ in range(int(rng.integers(2, 6))):
            x, y = x + rng.normal(0, 80), y + rng.normal(0, 80)
            io.add_mouse_pos_event(x, y)
            d.frame()
            d.events += 1
        io.add_mouse_button_event(button, False)
        d.events += 3
        d.frame()
    elif action == "wheel":
        io.add_mouse_pos_event(*random_point(d, rng))
        io.add_mouse_wheel_event(0.0, float(rng.integers(-10, 11)))
        d.events += 2
        d.frame()
    elif action == "key":
        name = "b" if d.state.blackout and rng.random() < 0.5 else KEYS[rng.integers(len(KEYS))]
        key = getattr(imgui.Key, name)                # (out of a blackout soon: it draws nothing)
        mods = [m for m, p in ((imgui.Key.mod_ctrl, 0.4), (imgui.Key.mod_shift, 0.1)) if rng.random() < p]
        for m in mods:
            io.add_key_event(m, True)
        for _ in range(int(rng.integers(1, 30)) if rng.random() < 0.2 else 1):   # sometimes a burst
            d.keys.add(key, True)
            d.keys.add(key, False)
            d.events += 2
        d.frame(2)
        for m in mods:
            io.add_key_event(m, False)
        d.events += 2 * len(mods)
        d.frame()
    elif action == "type":
        fields = [k for k, v in d.recorder.items.items()
                  if v["kind"] in FIELDS and v["frame"] >= imgui.get_frame_count() - 2]
        if not fields:
            d.frame()
            return
        item = d.recorder.items[fields[rng.integers(len(fields))]]
        label = fields[fields.index(next(k for k in fields if d.recorder.items[k] is item))]
        slider = item["kind"].startswith(("slider", "drag"))
        part = int(rng.integers(item["parts"])) if item["parts"] > 1 else None
        d.click(*d.where(label, part), ctrl=slider) if rng.random() < 0.2 else _quick_click(d, label, part, slider)
        for m, k in ((imgui.Key.mod_ctrl, True), (imgui.Key.a, True), (imgui.Key.a, False), (imgui.Key.mod_ctrl, False)):
            io.add_key_event(m, k)
            d.frame()
        text = tokens[rng.integers(len(tokens))]
        for c in text:
            io.add_input_character(ord(c))
        d.frame()
        end = rng.choice(["enter", "escape", "none"], p=[0.8, 0.1, 0.1])
        if end != "none":
            d.keys.add(getattr(imgui.Key, end), True)
            d.frame()
            d.keys.add(getattr(imgui.Key, end), False)
            d.frame()
        d.events += 6 + len(text)
    elif action == "menu":
        menu = ["Scene", "View", "Edit"][rng.integers(3)]
        _quick_click(d, menu, None, False)
        d.frame()
        items = [k for k, v in d.recorder.items.items()
                 if v["kind"] == "menu_item" and v["frame"] >= imgui.get_frame_count() - 1]
        if items:
            _quick_click(d, items[rng.integers(len(items))], None, False)
    else:
        io.add_mouse_pos_event(*random_point(d, rng))
        d.events += 1
        d.frame()


def _quick_click(d, label, part, ctrl) -> None:
    x, y = d.where(label, part)
    d.io.add_mouse_pos_event(x, y)
    if ctrl:
        d.io.add_key_event(imgui.Key.mod_ctrl, True)
    d.io.add_mouse_button_event(0, True)
    d.frame()
    d.io.add_mouse_button_event(0, False)
    if ctrl:
        d.io.add_key_event(imgui.Key.mod_ctrl, False)
    d.frame()
    d.events += 3 + 2 * ctrl


def test_a_seeded_random_input_run(small, tmp_path, monkeypatch, whitted):
    """Clicks, drags, wheel, keys (bursts too), menus and typed text into fields, a few
    thousand events: no exception, a finite state, every frame within the bound, and the
    memory bounded. The figures go to the test log (pytest -s, or -rA)."""
    monkeypatch.chdir(tmp_path)
    bare, far, good = (tmp_path / name for name in ("bare.json", "far.json", "good.json"))
    bare.write_text('{"raytree_session": 1}')
    far.write_text(json.dumps({"raytree_session": 1, "scene": scene_to_dict(whitted), "pixel": [1000, 1000]}))
    good.write_text(json.dumps({"raytree_session": 1, "scene": scene_to_dict(small), "pixel": [3, 4]}))
    tokens = TOKENS + [str(p) for p in (bare, far, good, tracer.DEFAULT_SCENE, tmp_path, tmp_path / "none.toml")]
    rng = np.random.default_rng(SEED)
    # A run that opens a mesh file loads VTK once (about 100 MB of libraries): loaded first,
    # so that what is measured is growth, not a library coming in.
    tracer.load_scene(Path(tracer.DEFAULT_SCENE).parent / "ant.toml")
    with Driver.open(small, SIZE) as d:
        d.frame(5)
        rss0, warm, steps, refusals, actions = rss_mb(), None, 0, set(), {}
        d.frame_seconds.clear()
        d.events = 0
        started = time.perf_counter()
        while d.events < EVENTS:
            action = random_step(d, rng, tokens)
            actions[action] = actions.get(action, 0) + 1
            steps += 1
            refusals.add(d.state.message)
            finite_state(d.state)
            if steps % 50 == 0:
                assert np.isfinite(d.state.progressive.image).all()
            if warm is None and d.events >= EVENTS // 4:
                warm = rss_mb()
        d.settle(120)
        finite_state(d.state)
        seconds = time.perf_counter() - started
        rss1 = rss_mb()
    frames = np.array(d.frame_seconds)
    figures = (f"random GUI run (seed {SEED}): {d.events} events, {steps} steps, {len(frames)} frames in {seconds:.0f} s; "
               f"frame median {1e3 * np.median(frames):.0f} ms, p95 {1e3 * np.percentile(frames, 95):.0f} ms, "
               f"max {1e3 * frames.max():.0f} ms; RSS {rss0:.0f} MB at the start, {warm:.0f} MB warmed up, "
               f"{rss1:.0f} MB at the end; {len(refusals - {''})} different refusals; "
               + ", ".join(f"{n} {a}" for a, n in sorted(actions.items())))
    print(figures)
    assert frames.max() < FRAME_BOUND, figures
    assert rss1 - rss0 < RSS_GROWTH_MB and rss1 - warm < RSS_WARM_GROWTH_MB, figures


def test_a_frame_that_raises_never_closes_the_window(driver, monkeypatch, capsys):
    """A defect not found yet: the frame's error is printed once and said in the Controls;
    ImGui's error recovery closes what the frame left open, and the next frames draw."""
    from viewer import cli
    calls = []

    def broken(state, rect):
        calls.append(1)
        imgui.begin("half a panel")
        raise RuntimeError("a panel fell over")
    monkeypatch.setattr("viewer.tree_panels.diagram", broken)
    for _ in range(3):
        assert cli.draw_frame(driver.target, driver.viewer) is None
    assert len(calls) == 3 and "internal error (RuntimeError: a panel fell over)" in driver.state.message
    err = capsys.readouterr().err
    assert err.count("Traceback") == 1 and "RuntimeError: a panel fell over" in err       # printed once
    monkeypatch.undo()
    driver.frame(2)
    driver.click(*driver.image_point(5, 5))
    driver.settle()
    assert driver.state.tree is not None and driver.state.tree.pixel == (5, 5)
