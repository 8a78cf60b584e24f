"""The numba kernel and the plain-numpy wavefront peer (benchmarks/numpy_peer.py) give the
same image and ray counts: two independent codings of docs/model.md agree."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import tracer

from conftest import MIXED

_PEER = Path(__file__).resolve().parents[1] / "benchmarks" / "numpy_peer.py"
_spec = importlib.util.spec_from_file_location("numpy_peer", _PEER)
numpy_peer = importlib.util.module_from_spec(_spec)
sys.modules["numpy_peer"] = numpy_peer  # its dataclass needs its module registered
_spec.loader.exec_module(numpy_peer)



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
