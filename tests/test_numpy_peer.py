"""The numba kernel and the plain-numpy wavefront peer (benchmarks/numpy_peer.py) give the
same image and ray counts: two independent codings of docs/model.md agree."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import tracer

_PEER = Path(__file__).resolve().parents[1] / "benchmarks" / "numpy_peer.py"
_spec = importlib.util.spec_from_file_location("numpy_peer", _PEER)
numpy_peer = importlib.util.module_from_spec(_spec)
sys.modules["numpy_peer"] = numpy_peer  # its dataclass needs its module registered
_spec.loader.exec_module(numpy_peer)

#: A mesh (a tetrahedron), a sphere scaled non-uniformly and rotated, a checkered plane,
#: a glass box (kt > 0, ior 1.5: refraction, TIR, shadows through glass) and two lights.
MIXED = {
    "camera": {"vrp": [0.0, 0.8, 0.0], "vpn": [0.1, -0.25, 1.0], "up": [0.0, 1.0, 0.0],
               "window": [-2.0, 2.0, -1.5, 1.5], "eye": [0.0, 0.0, -5.0]},
    "image": {"width": 64, "height": 48},
    "render": {"max_depth": 6, "background": [0.2, 0.3, 0.5], "ambient": [0.8, 0.8, 0.8]},
    "light": [{"position": [-4.0, 6.0, -3.0], "intensity": [0.8, 0.8, 0.7]},
              {"position": [3.0, 2.5, -1.0], "intensity": [0.3, 0.35, 0.4]}],
    "material": {
        "floor": {"color": [0.8, 0.8, 0.8], "checker": {"color2": [0.1, 0.2, 0.6], "size": 0.5},
                  "kd": 0.5, "kr": 0.2},
        "glass": {"color": [0.9, 1.0, 0.9], "ka": 0.0, "kd": 0.05, "ks": 0.05, "shininess": 100,
                  "kr": 0.1, "kt": 0.8, "ior": 1.5},
        "mirror": {"color": [0.9, 0.6, 0.3], "kd": 0.2, "ks": 0.2, "kr": 0.5, "shininess": 20},
        "matte": {"color": [0.3, 0.9, 0.4], "ka": 0.2, "kd": 0.8, "ks": 0.0},
    },
    "object": [
        {"shape": "plane", "point": [0.0, 0.0, 0.0], "normal": [0.0, 1.0, 0.0], "material": "floor"},
        {"shape": "box", "min": [-0.6, 0.0, 2.0], "max": [0.4, 1.2, 2.8], "material": "glass"},
        {"shape": "sphere", "center": [0.0, 0.0, 0.0], "radius": 1.0, "material": "mirror",
         "transform": {"scale": [0.9, 0.5, 0.6], "rotate": {"axis": [1.0, 1.0, 0.0], "degrees": 35.0},
                       "translate": [1.5, 0.7, 4.0]}},
        {"shape": "mesh", "material": "matte",
         "vertices": [[-2.2, 0.0, 3.5], [-1.0, 0.0, 3.2], [-1.6, 0.0, 4.4], [-1.6, 1.4, 3.7]],
         "faces": [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]]},
        {"shape": "triangle", "vertices": [[-0.5, 0.3, 6.0], [1.0, 0.3, 6.5], [0.2, 2.0, 6.2]],
         "material": "mirror"},
    ],
}


def _assert_agree(scene):
    kernel = tracer.render(scene)
    image, rays = numpy_peer.render(scene)
    diff = np.abs(image - kernel.image).max(axis=2)
    # Pixels exactly on a shadow or checker edge may differ by rounding; all others to 1e-6.
    assert (diff < 1e-6).mean() >= 0.999, f"max {diff.max():.3g} at {np.argwhere(diff >= 1e-6)[:5]}"
    assert rays["primary"] == kernel.rays.primary
    # A ray on an edge can change the tree below it, so counts get the same small slack.
    for kind in ("reflected", "transmitted", "shadow"):
        assert abs(rays[kind] - getattr(kernel.rays, kind)) <= 0.001 * kernel.rays.total, kind
    return kernel, rays


def test_default_scene_matches_kernel():
    _assert_agree(tracer.load_scene().with_settings(width=96, height=72))


@pytest.mark.parametrize("settings", [{}, {"samples_per_pixel": 4, "width": 32, "height": 24}])
def test_mixed_scene_matches_kernel(settings):
    scene = tracer.parse_scene(MIXED).with_settings(**settings)
    kernel, rays = _assert_agree(scene)
    assert rays["transmitted"] > 0 and rays["reflected"] > 0 and rays["shadow"] > 0
    assert len(np.unique(kernel.image.reshape(-1, 3), axis=0)) > 100  # the scene is not empty
