"""Objects left out of a batch's tests (tracer.kernel.batch.may_be_hit, shadow_casters):
never one that a ray of the batch meets, whatever the shapes, transforms and batches,
grazing rays included; each object's bounding sphere holds it; and a crowded scene, whose
batches leave most objects out, traces the image the readable tracer does."""

import math

import numpy as np
import pytest

import tracer
from tracer import pack as pack_module
from tracer import reference, shapes
from tracer.layout import L_POSITION, R_SKIP
from tracer.pack import pack

from conftest import make_scene
from test_batch import batch_as_python

TOLERANCE = 1e-12
#: The crowd's balls: objects 0..BALLS−1, untransformed spheres; the floor box is object BALLS.
BALLS = 40


def crowd(balls: int = BALLS, seed: int = 3) -> dict:
    """Small balls in a cloud over a floor, with a mirror, glass, every other shape and a
    transformed ball among them, and two lights: a batch's rays pass near few of them."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform([-3.0, 0.3, 2.0], [3.0, 3.0, 8.0], size=(balls, 3))
    objects = [{"shape": "sphere", "center": c.round(3).tolist(), "radius": float(rng.uniform(0.08, 0.3)),
                "material": ("matte", "mirror", "glass")[k % 3]} for k, c in enumerate(centres)]
    objects += [
        {"shape": "box", "min": [-4.0, -0.2, 0.0], "max": [4.0, 0.0, 10.0], "material": "matte"},
        {"shape": "sphere", "center": [0.0, 0.0, 0.0], "radius": 1.0, "material": "mirror",
         "transform": {"scale": [0.9, 0.3, 0.5], "rotate": {"axis": [1.0, 1.0, 0.0], "degrees": 35.0},
                       "translate": [1.4, 1.2, 4.0]}},
        {"shape": "cylinder", "base": [-1.5, 0.0, 5.0], "top": [-1.2, 1.2, 5.4], "radius": 0.25, "material": "glass"},
        {"shape": "triangle", "vertices": [[0.5, 0.2, 6.5], [1.5, 0.2, 6.8], [1.0, 1.4, 6.6]], "material": "matte"},
        {"shape": "plane", "point": [0.0, -1.0, 0.0], "normal": [0.0, 1.0, 0.0], "material": "matte"},
    ]
    return {
        "camera": {"vrp": [0.0, 1.2, 2.0], "vpn": [0.0, -0.15, 1.0], "up": [0.0, 1.0, 0.0],
                   "window": [-1.6, 1.6, -1.2, 1.2], "eye": [0.0, 0.0, -3.0]},
        "image": {"width": 40, "height": 30},
        "render": {"max_depth": 4, "background": [0.3, 0.5, 0.9]},
        "light": [{"position": [-4.0, 6.0, 1.0], "intensity": [0.8, 0.8, 0.8]},
                  {"position": [3.0, 4.0, 9.0], "intensity": [0.5, 0.5, 0.5]}],
        "material": {"matte": {"color": [0.8, 0.7, 0.6], "kd": 0.7, "ks": 0.2, "shininess": 12},
                     "mirror": {"color": [0.7, 0.7, 0.7], "kd": 0.2, "kr": 0.6},
                     "glass": {"color": [1.0, 1.0, 1.0], "kd": 0.05, "kr": 0.1, "kt": 0.8, "ior": 1.5}},
        "object": objects,
    }


@pytest.fixture(scope="module")
def packed():
    return pack(make_scene(crowd()))


@pytest.fixture(scope="module")
def python_batch():
    return batch_as_python()


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _batch_of(origins, directions, width=None):
    """A batch table (rays as columns) holding these rays, each free to meet any object."""
    from tracer.kernel import batch  # noqa: PLC0415

    table = np.zeros((batch.RAY_FIELDS + 10, width or batch.BATCH))
    table[0:3, :len(origins)], table[3:6, :len(origins)] = np.asarray(origins).T, np.asarray(directions).T
    table[R_SKIP] = -1.0
    return table


def _grazing_shadows(packed, rng, obj, light, count):
    """Rays o + d whose points o + d see light ``light`` past ball ``obj`` (untransformed):
    the first point's segment to the light passes the centre at r(1 − 1e-9), a little
    before it ends, and the others lie farther out, side by side on a line."""
    c, r = packed.obj_f[obj, :3], packed.obj_f[obj, 3]
    source = packed.lights[light, L_POSITION:L_POSITION + 3]
    w = c - source
    along = np.linalg.norm(w)
    side = _unit(np.cross(w, rng.normal(size=3)))
    sin_a = r * (1.0 - 1e-9) / along
    e = w / along * math.sqrt(1.0 - sin_a ** 2) + side * sin_a     # from the light, grazing the ball
    closest = source + e * along * math.sqrt(1.0 - sin_a ** 2)
    away = _unit(closest - c)
    points = closest + e * 1e-3 * along + away * rng.uniform(0.0, 1.0, (count, 1)) * rng.uniform(0.0, 1.0)
    points[0] = closest + e * 1e-3 * along
    directions = _unit(rng.normal(size=(count, 3)))
    return points - directions, directions


def _lists_for(packed, seed):
    """A seeded generator, the numbers of objects and lights, and a table for their lists."""
    objects, lights = packed.obj_i.shape[0], packed.lights.shape[0]
    return np.random.default_rng(seed), objects, lights, np.zeros((lights + 1, objects + 1))


def _kept(casters, row) -> set[int]:
    return {int(x) for x in casters[row, 1:1 + int(casters[row, 0])]}


def _grazing(packed, rng, obj, count, narrow):
    """Rays that pass object ``obj``'s ball (an untransformed sphere) a hair inside its
    surface: from all around it, or (``narrow``) parallel, side by side on a segment
    whose end grazes the ball, so the batch passes it no nearer than it must to meet it."""
    c, r = packed.obj_f[obj, :3], packed.obj_f[obj, 3]
    if not narrow:
        d = _unit(rng.normal(size=(count, 3)))
        side = _unit(np.cross(d, rng.normal(size=(count, 3))))
        foot = c + side * r * (1.0 - 1e-9)                # the rays' closest point to the centre
        return foot - d * rng.uniform(0.5, 6.0, (count, 1)), d
    d = _unit(rng.normal(size=3))
    side = _unit(np.cross(d, rng.normal(size=3)))
    grazing = c + side * r * (1.0 - 1e-9) - d * rng.uniform(0.5, 6.0)
    origins = grazing + side * rng.uniform(0.0, 2.0, (count, 1)) * rng.uniform(0.0, 1.0)   # the others farther out
    origins[0] = grazing
    return origins, np.repeat(d[None], count, axis=0)


def test_every_object_s_bounding_sphere_holds_it(packed):
    scene = make_scene(crowd())
    for obj, thing in enumerate(scene.objects):
        c, r = packed.bound[obj, :3], packed.bound[obj, 3]
        points, _, _ = shapes.of(thing.shape).preview(thing.shape, c, 3.0)
        if thing.kind == "plane":
            assert r == math.inf
            continue
        forward = thing.transform.array if thing.transform is not None else np.eye(4)
        world = points @ forward[:3, :3].T + forward[:3, 3]
        assert np.linalg.norm(world - c, axis=1).max() <= r, obj
        if thing.kind == "sphere" and thing.transform is None:
            radius = thing.shape.radius                      # its own sphere, not its box's
            assert radius < r <= radius + 2e-6 * (np.abs(thing.shape.center).max() + radius)


def test_a_batch_keeps_every_object_one_of_its_rays_meets(packed, python_batch):
    """Random batches (origins spread 0 to 3, directions within 0 to 2 radians of one
    another), grazing ones among them: every object a ray meets, at any t, is kept."""
    first_hit = reference.kernel_shapes().first_hit
    rng, objects, light_rows, casters = _lists_for(packed, 11)
    kept_pairs = all_pairs = met = 0
    for trial in range(160):
        n = int(rng.integers(1, 129))
        spread, angle = rng.choice([0.0, 0.01, 0.3, 3.0]), rng.choice([0.0, 0.01, 0.2, 1.0, 2.0])
        centre = rng.uniform([-4.0, -0.5, -2.0], [4.0, 4.0, 9.0])
        axis = _unit(rng.normal(size=3))
        origins = centre + spread * rng.uniform(-1.0, 1.0, (n, 3))
        directions = _unit(axis + angle * rng.normal(size=(n, 3)))
        if trial % 4 == 0:                                  # a batch that grazes one ball
            origins, directions = _grazing(packed, rng, int(rng.integers(0, BALLS)), n, narrow=trial % 8 == 0)
        python_batch["may_be_hit"](packed, _batch_of(origins, directions), n, casters, light_rows)
        kept = _kept(casters, light_rows)
        for o, d in zip(origins, directions):
            for obj in range(objects):
                if first_hit(packed, obj, tuple(o), tuple(d), math.inf)[0] < math.inf:
                    met += 1
                    assert obj in kept, (trial, obj, o, d)
        if spread <= 0.3 and angle <= 0.2 and trial % 4:
            kept_pairs, all_pairs = kept_pairs + len(kept), all_pairs + objects
    assert met > 1000
    assert kept_pairs < 0.5 * all_pairs          # most objects left out of narrow batches


def test_the_shadow_rays_of_a_batch_keep_every_object_they_meet(packed, python_batch):
    """The hits of random batches from an eye (as the nearest hit finds them), and batches
    of points whose shadow rays to a light pass a ball as near as they can and still cross
    it: every object a segment from a hit to a light crosses is kept for that light."""
    shapes_as_python = reference.kernel_shapes()
    rng, objects, lights, casters = _lists_for(packed, 5)
    crossed = kept_pairs = all_pairs = 0
    for trial in range(100):
        n = int(rng.integers(1, 129))
        if trial % 5 == 0:
            origins, directions = _grazing_shadows(packed, rng, int(rng.integers(0, BALLS)), trial % lights, n)
            table = _batch_of(origins, directions)
            hits = np.zeros((3, table.shape[1]))
            hits[0, :n], hits[1, :n] = 1.0, float(BALLS)   # hits at o + d, on the floor box
        else:
            spread = rng.choice([0.0, 0.05, 1.0])
            eye = rng.uniform([-3.0, 0.5, -1.0], [3.0, 3.0, 1.0])
            aim = rng.uniform([-3.0, 0.0, 3.0], [3.0, 2.5, 8.0])
            origins = np.repeat(eye[None], n, axis=0)
            directions = _unit(aim + spread * rng.normal(size=(n, 3)) - eye)
            table = _batch_of(origins, directions)
            hits = np.zeros((3, table.shape[1]))
            for k, (o, d) in enumerate(zip(origins, directions)):
                found = reference.nearest_hit(packed, tuple(o), tuple(d), -1)
                hits[:, k] = found if found is not None else (math.inf, -1.0, -1.0)
        python_batch["shadow_casters"](packed, table, n, hits, casters)
        if not (hits[1, :n] >= 0).any():
            continue
        for light in range(lights):
            kept = _kept(casters, light)
            source = packed.lights[light, L_POSITION:L_POSITION + 3]
            for k in np.flatnonzero(hits[1, :n] >= 0):
                p = origins[k] + hits[0, k] * directions[k]
                distance = float(np.linalg.norm(source - p))
                towards = tuple((source - p) / distance)
                for obj in range(objects):
                    if obj != hits[1, k] and shapes_as_python.crossings(packed, obj, tuple(p), towards, distance)[0]:
                        crossed += 1
                        assert obj in kept, (trial, light, obj)
            kept_pairs, all_pairs = kept_pairs + len(kept), all_pairs + objects
    assert crossed > 100
    assert kept_pairs < 0.6 * all_pairs


def test_a_crowded_scene_traces_as_the_readable_tracer_does():
    scene = make_scene(crowd())
    difference = float(np.abs(reference.render(scene) - tracer.render(scene).image).max())
    assert difference <= TOLERANCE


def test_negative_control_bounds_too_small_leave_out_objects_the_rays_meet(monkeypatch):
    """Shrunk by a fifth, the bounds leave out balls that rays meet: the comparison above
    sees it."""
    scene = make_scene(crowd())
    honest = pack_module._bounding_sphere
    monkeypatch.setattr(pack_module, "_bounding_sphere", lambda thing, forward: (
        *honest(thing, forward)[:3], 0.8 * honest(thing, forward)[3]))
    difference = float(np.abs(reference.render(scene) - tracer.render(scene).image).max())
    assert difference > 1e-3
