"""The inspector's numbers, the tree diagram and sessions, as data (no GL)."""

import numpy as np
import pytest

import tracer
from viewer.diagram import layout
from viewer.explain import formula_lines, recompute
from viewer.overlay import numbered
from tracer.writer import scene_to_dict
from viewer.session import load_session, save_session


@pytest.mark.parametrize("pixel", [(100, 150), (200, 120), (160, 230), (10, 10)])
def test_the_formula_shows_the_numbers_that_make_the_colour(whitted, pixel):
    tree = tracer.trace_pixel(whitted, *pixel)
    for ray in numbered(tree):
        np.testing.assert_allclose(recompute(ray, whitted), ray.color, rtol=1e-12, atol=1e-15)
        text = "\n".join(formula_lines(ray, whitted))
        assert text.splitlines()[-1].startswith("I = (")
        if ray.hit:
            assert "ka·Ia·Od" in text and f"{ray.hit.ambient[0]:.3f}" in text
            for s in ray.shadow:
                assert f"L{s.light}  S = " in text


def test_the_diagram_has_a_node_per_ray_R_T_edges_and_light_leaves(whitted):
    tree = tracer.trace_pixel(whitted, 100, 150)
    rays = numbered(tree)
    d = layout(tree.samples[0], rays)
    assert len(d.nodes) == len(rays)
    assert d.nodes[0].label == "glass ball" and d.nodes[0].level == 0
    assert sorted(e[2] for e in d.edges) == sorted(
        "T" if r.kind == "transmitted" else "R" for r in rays[1:])
    assert len(d.leaves) == sum(len(r.shadow) for r in rays)
    assert any(leaf.blocked for leaf in d.leaves) and all(leaf.label.startswith("L") for leaf in d.leaves)
    for parent, child, _ in d.edges:                   # children one level down
        assert d.nodes[child].level == d.nodes[parent].level + 1
    xs = [n.x for n in d.nodes.values()] + [leaf.x for leaf in d.leaves]
    assert 0 <= min(xs) and max(xs) <= 1
    sky = [n for n in d.nodes.values() if not n.hit]
    assert sky and all(n.label == "sky" for n in sky)


def test_a_session_round_trips_scene_and_pixel(tmp_path, whitted):
    edited = whitted.with_settings(width=64, height=48, max_depth=3)
    path = save_session(tmp_path / "s.json", edited, pixel=(5, 6), view={"yaw": 30})
    back = load_session(path)
    assert back.pixel == (5, 6) and back.view == {"yaw": 30}
    assert scene_to_dict(back.scene) == scene_to_dict(edited)
    np.testing.assert_array_equal(tracer.render(back.scene).image, tracer.render(edited).image)


def test_a_broken_session_is_refused_clearly(tmp_path):
    path = tmp_path / "s.json"
    path.write_text("{not json")
    with pytest.raises(ValueError, match="not a raytree session"):
        load_session(path)
