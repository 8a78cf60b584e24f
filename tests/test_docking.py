"""The panes a teacher rearranges: the arrangement as data (viewer.arrangement), where each
pane lands (viewer.docking.rects, with no ImGui), and, offscreen, Dear ImGui's docking
doing what that says, dragging a divider or a tab, hiding a pane, and a session keeping it."""

from __future__ import annotations

import contextlib
import json

import numpy as np
import pytest

import tracer
from tracer.table import SceneError
from viewer.arrangement import Arrangement, Split, Tabs, completed, default, from_data, leaves, same, tab_leaves
from viewer.docking import SPLITTER, rects

FULL = ("scene", "image", "controls", "inspector", "tree")


# ---- the arrangement as data -----------------------------------------------------------------

@pytest.mark.parametrize("size, scale", [((1600, 900), 1.0), ((1280, 720), 1.5), ((800, 450), 2.0)])
def test_the_default_tiles_the_area_and_widens_the_right_column_with_the_text(size, scale):
    area = (0.0, 21.0, float(size[0]), size[1] - 21.0)
    at = rects(default(*size, scale), area)
    assert set(at) == set(FULL)
    covered = sum(w * h for _, _, w, h in at.values())
    x, y, w, h = area
    # the panes cover the area but for the splitters: one down the whole height (before the
    # controls), one across the left part, and one down each of its two rows
    left = w - at["controls"][2] - SPLITTER
    assert covered == w * h - SPLITTER * h - SPLITTER * left - SPLITTER * (h - SPLITTER)
    for a in at.values():
        for b in at.values():
            if a is not b:
                assert a[0] + a[2] <= b[0] or b[0] + b[2] <= a[0] or a[1] + a[3] <= b[1] or b[1] + b[3] <= a[1]
    wider = rects(default(*size, scale * 1.2), area)["controls"][2]
    assert wider >= at["controls"][2] and wider <= 0.45 * size[0] + 1


def test_a_hidden_pane_gives_its_room_to_the_other_part_of_its_split():
    arrangement, area = default(1600, 900), (0.0, 21.0, 1600.0, 879.0)
    shown = tuple(p for p in FULL if p != "tree")
    at, without = rects(arrangement, area), rects(completed(arrangement, shown, (), 1600, 900), area)
    assert "tree" not in without
    x, y, w, h = at["inspector"]
    assert without["inspector"] == (x, y, at["tree"][0] + at["tree"][2] - x, h)
    assert without["scene"] == at["scene"]


def test_a_pane_the_arrangement_leaves_out_goes_back_beside_its_default_neighbour():
    only_two = Arrangement(Split("x", 0.7, Tabs(("scene", "image")), Tabs(("controls",))))
    full = completed(only_two, FULL, (), 1600, 900)
    # the inspector and the tree side by side under the 3D pane and the image, as by default
    assert full.root == Split("x", 0.7, Split("y", default(1600, 900).root.first.at, Tabs(("scene", "image")),
                                              Split("x", 0.5, Tabs(("inspector",)), Tabs(("tree",)))),
                              Tabs(("controls",)))
    mine = Arrangement(Split("x", 0.6, Tabs(("scene", "tree", "image")), Tabs(("controls", "inspector"))))
    lesson = completed(mine, FULL + ("lesson",), (), 1600, 900).root.second      # a lesson starts
    assert lesson.axis == "y" and lesson.first == Tabs(("lesson",)) and lesson.second == Tabs(("controls", "inspector"))
    for pane in FULL:                       # from any one pane, the rest come back to the default
        assert same(completed(Arrangement(Tabs((pane,))), FULL, (), 1600, 900), default(1600, 900))
    lesson_gone = completed(default(1600, 900, lesson=True), FULL, (), 1600, 900)
    assert "lesson" not in set(leaves(lesson_gone.root))
    assert same(lesson_gone, default(1600, 900))


def test_an_arrangement_goes_through_a_session_and_comes_back_the_same(tmp_path):
    from viewer.session import load_session, save_session

    mine = Arrangement(Split("x", 0.6, Split("y", 0.5, Tabs(("scene", "tree"), "tree"), Tabs(("image",))),
                             Tabs(("controls", "inspector"))), floating=(("lesson", (900.0, 80.0, 500.0, 400.0)),))
    scene = tracer.load_scene(tracer.DEFAULT_SCENE)
    path = save_session(tmp_path / "s.json", scene, arrangement=mine, hidden=("tree",))
    back = load_session(path)
    assert same(back.arrangement, mine) and back.hidden == ("tree",)
    layout = json.loads(path.read_text())["layout"]
    assert layout["panes"]["parts"][0]["parts"][0] == {"tabs": ["scene", "tree"], "front": "tree"}
    default_one = load_session(save_session(tmp_path / "d.json", scene))
    assert default_one.arrangement is None and default_one.hidden == ()


@pytest.mark.parametrize("panes, floating, message", [
    ({"tabs": ["scene", "sky"]}, None, "layout.panes: tabs must name panes among scene, image, controls, inspector, tree, lesson, got 'sky'"),
    ({"split": "x", "at": 1.5, "parts": [{"tabs": ["scene"]}, {"tabs": ["image"]}]}, None, "layout.panes: at must be < 1"),
    ({"split": "z", "at": 0.5, "parts": [{"tabs": ["scene"]}, {"tabs": ["image"]}]}, None, "layout.panes: split must be one of x, y, got 'z'"),
    ({"split": "x", "at": 0.5, "parts": [{"tabs": ["scene"]}]}, None, "layout.panes: parts must be a list of two parts"),
    ({"split": "x", "at": 0.5, "parts": [{"tabs": ["scene"]}, {"tabs": ["scene"]}]}, None,
     "layout.panes.parts[1]: tabs has 'scene', which is already placed"),
    ({"tabs": ["scene"]}, {"scene": [0, 0, 10, 10]}, "layout.floating: scene is also docked in layout.panes"),
    ({"tabs": ["scene"]}, {"image": [0, 0, -1, 10]}, "layout.floating: image must have a width and a height above 0"),
    ({"tabs": ["scene"], "width": 3}, None, "layout.panes: unknown key 'width'"),
])
def test_a_bad_arrangement_is_refused_naming_the_key(panes, floating, message):
    with pytest.raises(SceneError) as caught:
        from_data("s.json", panes, floating)
    assert str(caught.value).startswith(f"s.json: {message}")


# ---- Dear ImGui's docking does what the arrangement says ---------------------------------------

@contextlib.contextmanager
def docked_viewer(size=(1600, 900), lesson=None, state=None):
    from conftest import gl_target
    from viewer.app import Viewer
    from viewer.state import ViewerState

    own = state is None
    state = state or ViewerState(tracer.load_scene(tracer.DEFAULT_SCENE).with_settings(width=64, height=48))
    try:
        with gl_target(size) as target:
            viewer = Viewer(state, lesson)
            try:
                yield target, viewer
            finally:
                viewer.close()
    finally:
        if own:
            state.close()


def frames(target, viewer, n=4):
    for _ in range(n):
        target.draw_frame(viewer.frame)


def window_rect(pane):
    from imgui_bundle import imgui

    window = imgui.internal.find_window_by_name(f"###{pane}")
    return (window.pos.x, window.pos.y, window.size.x, window.size.y)


@pytest.mark.parametrize("size, scale", [((1600, 900), 1.0), ((1280, 720), 1.5)])
def test_the_panes_land_where_rects_says_with_no_imgui(size, scale):
    from viewer.app import layout_for

    with docked_viewer(size) as (target, viewer):
        viewer.state.font_scale = scale
        frames(target, viewer)
        expected = layout_for(*size, scale)
        assert viewer.layout.scene == expected.scene          # the 3D view itself, under its tab
        for pane, field in (("image", "image"), ("controls", "controls"), ("inspector", "inspector"), ("tree", "diagram")):
            assert window_rect(pane) == getattr(expected, field), pane


def drag(target, viewer, start, end, steps=6):
    io = target.io
    io.add_mouse_pos_event(*start)
    frames(target, viewer, 2)
    io.add_mouse_button_event(0, True)
    frames(target, viewer, 2)
    for k in range(1, steps + 1):
        io.add_mouse_pos_event(start[0] + (end[0] - start[0]) * k / steps, start[1] + (end[1] - start[1]) * k / steps)
        frames(target, viewer, 2)
    io.add_mouse_button_event(0, False)
    frames(target, viewer, 4)


def test_dragging_a_divider_is_kept_in_the_state_and_in_the_session(tmp_path):
    with docked_viewer() as (target, viewer):
        frames(target, viewer)
        state = viewer.state
        assert state.panes.arrangement is None                 # the default, until the teacher drags
        x, y, w, h = window_rect("controls")
        drag(target, viewer, (x - SPLITTER / 2, y + h / 2), (x - 200, y + h / 2))
        assert window_rect("controls")[2] == pytest.approx(w + 200, abs=2)
        assert state.panes.arrangement is not None
        state.save_session(tmp_path / "s.json")
    saved = json.loads((tmp_path / "s.json").read_text())["layout"]["panes"]
    assert saved["split"] == "x" and saved["at"] == pytest.approx((x - 200 - SPLITTER) / (1600 - SPLITTER), abs=0.003)
    with docked_viewer() as (target, viewer):                  # another viewer opens the session
        assert viewer.state.open_session(tmp_path / "s.json")
        frames(target, viewer)
        assert window_rect("controls")[2] == pytest.approx(w + 200, abs=2)


def test_a_tab_dragged_out_floats_and_dropped_on_another_pane_joins_its_tabs():
    from imgui_bundle import imgui

    with docked_viewer() as (target, viewer):
        frames(target, viewer)
        io, tab = target.io, imgui.internal.find_window_by_name("###tree")
        x, y = tab.pos.x + 30, tab.pos.y + 10                 # on its tab, at the top of its window
        io.add_mouse_pos_event(x, y)
        frames(target, viewer, 2)
        io.add_mouse_button_event(0, True)
        for k in range(1, 5):                                  # pulled out: it floats
            io.add_mouse_pos_event(x - 40 * k, y + 20 * k)
            frames(target, viewer, 2)
        floating = dict(viewer.state.panes.arrangement.floating)
        assert "tree" in floating and "tree" not in viewer.state.panes.arrangement.docked()
        ix, iy, iw, ih = window_rect("inspector")              # which now has the whole bottom row
        assert iw > 1100
        for k in range(1, 7):                                  # over the middle of the inspector: its tabs
            io.add_mouse_pos_event(x - 160 + (ix + iw / 2 - x + 160) * k / 6, y + 80 + (iy + ih / 2 - y - 80) * k / 6)
            frames(target, viewer, 2)
        io.add_mouse_button_event(0, False)
        frames(target, viewer, 6)
        arrangement = viewer.state.panes.arrangement
        tabs = [leaf for leaf in tab_leaves(arrangement.root) if "tree" in leaf.panes]
        assert arrangement.floating == () and tabs and tabs[0].panes == ("inspector", "tree")
        assert window_rect("tree") == window_rect("inspector")   # one place, two tabs


def test_a_hidden_pane_leaves_its_room_and_comes_back_where_it_was():
    with docked_viewer() as (target, viewer):
        frames(target, viewer)
        before = window_rect("inspector")
        viewer.state.panes.set_shown("tree", False)
        frames(target, viewer)
        x, y, w, h = window_rect("inspector")
        assert (x, y, h) == (before[0], before[1], before[3]) and w > before[2] + 400
        viewer.state.panes.set_shown("tree", True)
        frames(target, viewer)
        assert window_rect("inspector") == before


def test_reset_gives_the_default_back():
    with docked_viewer() as (target, viewer):
        frames(target, viewer)
        before = window_rect("controls")
        x, y, w, h = before
        drag(target, viewer, (x - SPLITTER / 2, y + h / 2), (x - 150, y + h / 2))
        assert window_rect("controls") != before
        viewer.state.panes.reset()
        frames(target, viewer)
        assert window_rect("controls") == before and viewer.state.panes.arrangement is None


def test_the_docs_example_loads_and_a_session_s_front_tab_is_the_one_shown(tmp_path):
    """docs/viewer.md's example layout, opened in a viewer: the tree is a tab behind the
    inspector, and with "front": "tree" it is the tree that shows."""
    import re
    from pathlib import Path

    from imgui_bundle import imgui

    text = (Path(__file__).parent.parent / "docs" / "viewer.md").read_text()
    example = json.loads("{" + re.search(r"```json\n(.*?)```", text, re.S).group(1) + "}")
    example["layout"]["panes"]["parts"][0]["parts"][1]["front"] = "tree"
    session = tmp_path / "s.json"
    session.write_text(json.dumps({"raytree_session": 1, **example}))
    with docked_viewer() as (target, viewer):
        assert viewer.state.open_session(session), viewer.state.message
        frames(target, viewer, 6)
        tree = imgui.internal.find_window_by_name("###tree")
        assert tree.dock_node is not None and tree.dock_node.visible_window.name.endswith("###tree")
        assert window_rect("tree") == window_rect("inspector")
        assert window_rect("controls")[2] == pytest.approx(0.3 * 1598, abs=2)


def test_raytree_view_refuses_a_bad_session_before_any_window(tmp_path, monkeypatch):
    from conftest import run_raytree

    monkeypatch.delenv("DISPLAY", raising=False)
    bad = tmp_path / "s.json"
    bad.write_text(json.dumps({"raytree_session": 1, "scene_file": str(tracer.DEFAULT_SCENE), "layout": {"hidden": ["sky"]}}))
    status, _, err = run_raytree(["view", bad])
    assert status == 2
    assert err.strip() == (f"raytree: {bad}: layout: hidden must name panes among scene, image, controls, inspector, "
                           "tree, lesson, got 'sky'")
    good = tmp_path / "g.json"
    good.write_text(json.dumps({"raytree_session": 1, "scene_file": str(tracer.DEFAULT_SCENE), "layout": {"hidden": ["tree"]}}))
    status, _, err = run_raytree(["view", good])
    assert status == 2 and "no display to open a window on" in err       # read, then it needs a display


def test_a_floating_3d_pane_sits_where_the_arrangement_says_and_shows_the_scene_over_the_others():
    """Floating, the 3D view is drawn into a texture its window shows, so it covers the
    panes under it (docked, it is drawn straight into the frame under the UI)."""
    from viewer.app import panes_of
    from viewer.arrangement import completed

    with docked_viewer() as (target, viewer):
        frames(target, viewer)
        arrangement = completed(default(1600, 900), tuple(p for p in panes_of(False) if p != "scene"), (), 1600, 900)
        floating = (700.0, 300.0, 500.0, 400.0)
        viewer.state.panes.load(Arrangement(arrangement.root, (("scene", floating),)))
        frames(target, viewer, 6)
        assert window_rect("scene") == floating
        x, y, w, h = viewer.layout.scene                        # the view, under its title bar
        assert (x, x + w) == (700.0, 1200.0) and y > 300 and y + h == 700.0
        rgb = target.read_rgb()
        red = (abs(rgb[int(y):int(y + h), int(x):int(x + w)].astype(int) - (230, 26, 26)).max(axis=2) < 60).sum()
        assert red > 2000, "the floor's red squares are not in the floating 3D pane"


@pytest.mark.parametrize("size", [(64, 16), (200, 130)])
def test_a_minimised_or_tiny_window_draws_what_fits_and_keeps_the_arrangement(size):
    """A minimised window has no room: ImGui's docking asserts on a dock space of size 0,
    so no pane is drawn then; a small one gets every pane of a deep arrangement."""
    deep = Arrangement(Split("x", 0.2, Tabs(("scene",)), Split("x", 0.25, Tabs(("image",)), Split(
        "x", 0.3, Tabs(("controls",)), Split("x", 0.5, Tabs(("inspector",)), Tabs(("tree",)))))))
    with docked_viewer(size) as (target, viewer):
        viewer.state.panes.load(deep)
        viewer.state.font_scale = 2.0
        frames(target, viewer)
        assert same(viewer.state.panes.arrangement, deep)


@pytest.mark.parametrize("theme", ["dark", "light"])
def test_docked_panes_show_the_pane_fill_and_a_floating_pane_keeps_its_own(theme):
    """Docked panes draw no background (the frame is cleared to what it would be, which
    saves llvmpipe a million blended pixels a frame); a pane floating over the image
    still hides it behind its fill."""
    from viewer.app import pane_fill, panes_of
    from viewer.arrangement import completed
    from viewer.panels import is_docked

    with docked_viewer() as (target, viewer):
        viewer.state.theme = theme
        viewer.state.wait_image(60)
        frames(target, viewer)
        fill = np.round(255 * np.array(pane_fill(theme)[:3]))
        assert all(is_docked(p) for p in panes_of(False))    # so none of them drew a background
        x, y, w, h = window_rect("tree")                       # an empty stretch of the docked diagram pane
        spot = target.read_rgb()[int(y + h - 12), int(x + w / 2)]
        assert np.abs(spot - fill).max() <= 1, f"docked pane shows {spot}, the fill is {fill}"

        sky = (np.abs(target.read_rgb().astype(int) - (89, 153, 242)).max(axis=2) < 4)   # the image's sky
        ys, xs = np.nonzero(sky)
        x0, y0 = float(np.median(xs)), float(ys.min())
        arrangement = completed(default(1600, 900), tuple(p for p in panes_of(False) if p != "tree"), (), 1600, 900)
        floating = (x0 - 150, y0, 300.0, 200.0)
        viewer.state.panes.load(Arrangement(arrangement.root, (("tree", floating),)))
        frames(target, viewer, 6)
        assert window_rect("tree") == floating and not is_docked("tree")
        assert sky[int(y0 + 60), int(x0)], "no sky under the spot the floating pane covers"
        spot = target.read_rgb()[int(y0 + 60), int(x0)].astype(int)   # inside it, below its text
        assert np.abs(spot - fill).max() <= 12, f"the floating pane shows {spot} over the sky, not its fill {fill}"


def test_the_how_to_strip_sits_above_the_3d_view_and_goes_in_projector_mode():
    """The 3D pane's how-to has a line of its own over the view (no 3D label lands on it);
    the projector mode shows no how-to, and the view takes the line back."""
    from viewer.app import SCENE_HINTS, hint_strip, layout_for
    from viewer.arrangement import bar_height

    assert hint_strip(1.5) == bar_height(1.5) and hint_strip(1.5, hint=False) == 0.0
    with docked_viewer() as (target, viewer):
        frames(target, viewer)
        with_hint = viewer.layout.scene
        assert with_hint == layout_for(1600, 900).scene
        x, y, w, h = window_rect("scene")
        assert with_hint[1] == y + 2 * bar_height(1.0) and with_hint[3] == h - 2 * bar_height(1.0)
        rgb = target.read_rgb()
        strip = rgb[int(y + bar_height(1.0)) + 2:int(with_hint[1]) - 2, int(x) + 8:int(x + w) - 8]
        assert (np.abs(strip.astype(int) - strip[0, -1]).max(axis=2) > 40).any()    # the hint's letters
        viewer.state.toggle_scene_only()                    # key 3: the 3D pane alone, the strip on top
        frames(target, viewer)
        assert viewer.layout.scene == layout_for(1600, 900, scene_only=True).scene
        assert viewer.layout.scene[1] == 2 * bar_height(1.0)  # right under the menu bar and the strip
        viewer.state.toggle_scene_only()
        viewer.state.set_projector(True)
        frames(target, viewer)
        scale = viewer.state.font_scale
        assert viewer.layout.scene == layout_for(1600, 900, scale, hint=False).scene
    assert all(len(a) > len(b) for a, b in zip(SCENE_HINTS, SCENE_HINTS[1:]))      # longest first
