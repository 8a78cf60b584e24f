"""Input that must never pile up or run away, with no GL: key bursts coalesced per frame,
navigation kept near the scene, the tree's recording cap and refusals of bad values."""

import math

import numpy as np
import pytest

import tracer
from viewer.gl.keys import KeyQueue
from viewer.orbit import FAR_LIMIT, NEAR_LIMIT, PAN_LIMIT, OrbitCamera
from viewer.state import ViewerState


def sent(queue, typing=False):
    out = []
    queue.flush(lambda key, down: out.append((key, down)), typing)
    return out


# ---- keys ------------------------------------------------------------------------------

def test_a_burst_of_presses_is_one_press():
    q = KeyQueue()
    for _ in range(135):
        q.add("up", True)
        q.add("up", False)
    assert sent(q) == [("up", True)]
    assert sent(q) == [("up", False)]          # the tap's release, a frame later
    assert sent(q) == [] and sent(q) == []    # and nothing after the keys stopped


def test_presses_across_frames_step_at_most_every_other_frame():
    q = KeyQueue()
    presses = 0
    for frame in range(20):
        for _ in range(7):
            q.add("up", True)
            q.add("up", False)
        presses += sum(1 for _, down in sent(q) if down)
    assert presses == 10
    assert sum(1 for _, down in sent(q) + sent(q) + sent(q) if down) == 0


def test_a_held_key_stays_down_and_other_keys_go_through():
    q = KeyQueue()
    q.add("a", True)
    q.add("b", True)
    q.add("b", False)
    assert sorted(sent(q)) == [("a", True), ("b", True)]
    assert sent(q) == [("b", False)]
    assert sent(q) == []
    q.add("a", False)
    assert sent(q) == [("a", False)]


def test_while_typing_every_event_goes_through_in_order():
    q = KeyQueue()
    for _ in range(10):
        q.add("backspace", True)
        q.add("backspace", False)
    assert sent(q, typing=True) == [("backspace", True), ("backspace", False)] * 10


# ---- navigation ---------------------------------------------------------------------------

def test_the_orbit_is_kept_near_the_scene():
    orbit = OrbitCamera((0, 0, 0), 10.0, 30.0, 20.0)
    for _ in range(250):
        orbit.zoom(-1)
    assert orbit.keep_near(np.zeros(3), 2.0) and orbit.distance == pytest.approx(FAR_LIMIT * 2.0)
    for _ in range(5000):
        orbit.zoom(1)
    assert orbit.keep_near(np.zeros(3), 2.0) and orbit.distance == pytest.approx(NEAR_LIMIT * 2.0)
    orbit.target = np.array([100.0, 0.0, 0.0])
    assert orbit.keep_near(np.zeros(3), 2.0)
    np.testing.assert_allclose(orbit.target, [PAN_LIMIT * 2.0, 0, 0])
    assert orbit.near(np.zeros(3), 2.0)
    orbit.distance = math.nan
    assert not orbit.keep_near(np.zeros(3), 2.0) and not orbit.near(np.zeros(3), 2.0)


@pytest.fixture
def state(whitted):
    s = ViewerState(whitted.with_settings(width=64, height=48))
    assert s.wait_idle(120)
    yield s
    s.close()


def test_zooming_250_notches_out_keeps_the_scene_and_r_restores_it(state):
    start = (state.orbit.distance, state.orbit.yaw)
    for _ in range(250):
        state.zoom_view(-1)
    assert state.orbit.distance <= FAR_LIMIT * state.radius * (1 + 1e-9)
    for _ in range(100):
        state.pan_view(500, 300, 400)
    assert np.linalg.norm(state.orbit.target - state.center) <= PAN_LIMIT * state.radius * (1 + 1e-9)
    state.reset_view()
    assert (state.orbit.distance, state.orbit.yaw) == pytest.approx(start)


def test_r_after_a_refused_vrp_and_an_undo_shows_the_scene(state):
    start = state.orbit.distance
    assert not state.set_camera(vrp=(math.inf, 1.0, 3.0))      # refused: nothing to reset from
    state.reset_view()
    assert state.orbit.finite() and state.orbit.distance == pytest.approx(start)
    assert state.set_camera(vrp=(1e6, 1.0, 3.0))                 # a far VRP is legal ...
    state.reset_view()                                          # ... and R frames it
    state.undo()                                                # the scene is small again: so is the view
    assert state.orbit.near(state.center, state.radius) and state.orbit.distance == pytest.approx(start)


# ---- the tree's recording cap --------------------------------------------------------------

def test_the_recording_cap_applies_to_the_viewer_s_trees(whitted):
    """64 samples of a glass pixel at depth 100 are ~56,000 rays: the viewer's tree stops
    recording at the tracer's cap (its colour stays exact) and says so."""
    from tracer.tracing import MAX_RECORDED_RAYS
    deep = whitted.with_settings(width=64, height=48, max_depth=100, samples_per_pixel=64)
    s = ViewerState(deep)
    try:
        s.progressive.cancel()                                  # the image is not what is tested
        s.select_pixel((24, 25))
        assert s.wait_idle(120)
        assert s.tree.truncated and len(s.rays) <= MAX_RECORDED_RAYS
        np.testing.assert_allclose(s.tree.color, tracer.trace_pixel(deep, 24, 25).color)
        assert len(s.ray_lines()) > len(s.rays)                 # its segments, built on the worker
    finally:
        s.close()


def test_a_prune_weight_that_is_not_a_number_is_refused(state):
    assert not state.set_min_weight(math.nan) and "min weight" in state.message
    assert not state.set_min_weight(-math.inf) and state.min_weight == 0.0
    assert state.set_min_weight(0.1) and state.min_weight == 0.1
