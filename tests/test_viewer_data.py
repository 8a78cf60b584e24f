"""The inspector's numbers, the tree diagram and sessions, as data (no GL)."""

import numpy as np
import pytest

import tracer
from viewer.diagram import character_width, layout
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
    assert 0 <= min(xs) and max(xs) <= d.width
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


def bushiest(scene, step=12):
    """The tree with the most rays among a grid of pixels of ``scene``."""
    w, h = scene.image.width, scene.image.height
    trees = (tracer.trace_pixel(scene, i, j) for i in range(0, w, max(1, w // step)) for j in range(0, h, max(1, h // step)))
    return max(trees, key=lambda t: sum(1 for _ in t.walk()))


def deepest_trees():
    """The bushiest trees of the example scenes at max_depth 8, and the Whitted pixel whose
    labels used to collide (88, 115)."""
    whitted = tracer.load_scene()
    yield "whitted (88, 115)", tracer.trace_pixel(whitted, 88, 115)
    for name in ("whitted", "ray-tree", "mirrors"):
        scene = tracer.load_scene(tracer.DEFAULT_SCENE.parent / f"{name}.toml")
        yield name, bushiest(scene.with_settings(max_depth=8, width=64, height=48))
    yield "whitted depth 12", bushiest(whitted.with_settings(max_depth=12, width=64, height=48))


@pytest.mark.parametrize("name, tree", list(deepest_trees()), ids=lambda x: x if isinstance(x, str) else "")
def test_no_two_labels_of_the_tree_diagram_overlap(name, tree):
    """Reingold–Tilford with label widths: on each level the label boxes are at least
    the gap apart, and every parent sits over the middle of its children."""
    rays = numbered(tree)
    d = layout(tree.samples[0], rays, gap=10.0)
    assert len(d.nodes) + len(d.leaves) >= 5, name            # a tree worth laying out
    by_level = {}
    for left, right, level, text in d.label_boxes(character_width):
        by_level.setdefault(level, []).append((left, right, text))
    for level, boxes in by_level.items():
        boxes.sort()
        for (l0, r0, t0), (l1, r1, t1) in zip(boxes, boxes[1:]):
            assert l1 - r0 >= 10.0 - 1e-9, f"{name}: level {level}: '{t0}' and '{t1}' overlap"
    for node in d.nodes.values():
        below = [d.nodes[c].x for c in node.children] + [f.x for f in d.leaves if f.parent == node.tag]
        if below:
            assert node.x == pytest.approx((min(below) + max(below)) / 2)


def test_the_old_slot_layout_would_overlap_so_the_test_can_fail():
    """Negative control: labels as wide as 'glass ball' on unit slots collide."""
    tree = tracer.trace_pixel(tracer.load_scene(), 88, 115)
    d = layout(tree.samples[0], numbered(tree), measure=lambda text: 1.0, gap=0.0)
    boxes = sorted((l, r, lv) for l, r, lv, _ in d.label_boxes(character_width) if lv == 5)
    assert any(b[0] < a[1] for a, b in zip(boxes, boxes[1:]))
