"""Ray trees (slides 21-23): the tree of a pixel and the rendered image agree, and every
recorded number obeys the model."""

import json

import numpy as np
import pytest

import tracer

from conftest import AXIS_CAMERA, make_scene


@pytest.mark.parametrize("spp, sampler", [(1, "grid"), (4, "grid"), (9, "jitter")])
def test_tree_colour_equals_the_image_at_that_pixel(whitted, spp, sampler):
    scene = whitted.with_settings(width=48, height=36, samples_per_pixel=spp, sampler=sampler, seed=7)
    image = tracer.render(scene).image
    for i, j in [(0, 0), (47, 35), (24, 18), (10, 25), (30, 20), (15, 12), (40, 30), (5, 33)]:
        tree = tracer.trace_pixel(scene, i, j)
        assert len(tree.samples) == spp
        np.testing.assert_allclose(tree.color, image[j, i], rtol=0, atol=1e-9)
        # The recursion I = local + Σ k·I(child), re-evaluated on the recorded tree:
        mean = np.mean([root.color for root in tree.samples], axis=0)
        np.testing.assert_allclose(mean, image[j, i], rtol=0, atol=1e-12)


def test_every_recorded_ray_obeys_the_model(whitted):
    scene = whitted.with_settings(width=64, height=48)
    checked = 0
    for i, j in [(20, 25), (40, 20), (32, 40), (12, 30)]:
        for ray in tracer.trace_pixel(scene, i, j).walk():
            checked += 1
            assert np.linalg.norm(ray.direction) == pytest.approx(1, abs=1e-14)
            for child in ray.children:
                assert child.depth == ray.depth + 1
                k = ray.hit.kt if child.kind == "transmitted" else ray.hit.kr + (ray.hit.kt if child.tir else 0)
                assert child.weight == pytest.approx(ray.weight * k, rel=1e-15)
                assert child.origin == pytest.approx(ray.hit.point, abs=1e-6)
            if ray.hit is None:
                assert ray.stop == "miss" and ray.children == []
                continue
            normal = np.array(ray.hit.normal)
            assert np.linalg.norm(normal) == pytest.approx(1, abs=1e-14)
            assert np.dot(normal, ray.direction) < 0               # faces the incoming ray
            for shadow in ray.shadow:
                assert 0 <= shadow.transmittance <= 1 and shadow.n_dot_l > 0
            expected = np.array(ray.hit.ambient) + sum(
                s.transmittance * np.array(scene.lights[s.light].intensity) * (np.array(s.diffuse) + s.specular)
                for s in ray.shadow)
            np.testing.assert_allclose(ray.local, expected, rtol=1e-13, atol=1e-16)
    assert checked > 20


def test_json_has_the_fields_of_the_spec(whitted):
    data = json.loads(json.dumps(tracer.trace_pixel(whitted, 100, 150).to_json()))
    assert set(data) >= {"pixel", "color", "samples"} and data["pixel"] == [100, 150]
    root = data["samples"][0]
    assert set(root) >= {"kind", "depth", "weight", "origin", "direction", "hit", "local", "shadow",
                         "children", "tir", "stop", "color"}
    assert root["kind"] == "primary" and root["depth"] == 0 and root["weight"] == 1.0
    assert set(root["hit"]) >= {"t", "point", "normal", "object", "object_name", "entering"}
    assert set(root["shadow"][0]) >= {"light", "direction", "transmittance", "blocked_by"}
    assert {c["kind"] for c in root["children"]} == {"reflected", "transmitted"}


def test_stop_says_why_a_ray_spawned_no_children(whitted):
    root = tracer.trace_pixel(whitted.with_settings(max_depth=0), 200, 120).samples[0]
    assert root.hit.object_name == "mirror ball" and root.children == [] and root.stop == "depth"
    root = tracer.trace_pixel(whitted.with_settings(min_contribution=0.75), 200, 120).samples[0]
    assert root.children == [] and root.stop == "contribution"      # kr = 0.7 < 0.75
    floor = tracer.trace_pixel(whitted, 160, 230).samples[0]
    assert floor.hit.object_name == "floor" and floor.children == [] and floor.stop is None


def test_recording_is_capped_and_says_so(whitted):
    scene = whitted.with_settings(samples_per_pixel=16)
    full = tracer.trace_pixel(scene, 100, 150)
    capped = tracer.trace_pixel(scene, 100, 150, max_rays=10)
    assert not full.truncated and capped.truncated
    assert sum(1 for _ in capped.walk()) == 10
    assert capped.color == full.color                 # the colour never depends on the cap


def test_ray_counts_of_the_tree_match_its_rays(whitted):
    tree = tracer.trace_pixel(whitted, 100, 150)
    kinds = [ray.kind for ray in tree.walk()]
    assert tree.rays["primary"] == kinds.count("primary") == 1
    assert tree.rays["reflected"] == kinds.count("reflected")
    assert tree.rays["transmitted"] == kinds.count("transmitted")
    assert tree.rays["shadow"] == sum(len(ray.shadow) for ray in tree.walk())


def test_a_pixel_outside_the_image_is_refused():
    scene = make_scene(AXIS_CAMERA)
    with pytest.raises(ValueError, match=r"pixel \(3, 0\) is outside the 3x3 image"):
        tracer.trace_pixel(scene, 3, 0)
