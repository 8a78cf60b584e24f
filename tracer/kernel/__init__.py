"""The compiled kernel (numba): shapes, shading, the ray tree, the image.

Imported lazily (``import tracer`` stays light). Compiled code is cached on
disk in a folder keyed by a hash of these sources and of the shape modules
(:mod:`tracer.shapes`), so an edited kernel is never served stale from
numba's cache, whichever file of it changed.
"""

import hashlib
import os
from pathlib import Path

import numba

from tracer import inlining


def _cache_dir() -> str:
    here = Path(__file__).parent
    digest = hashlib.sha1()
    sources = sorted(here.glob("*.py")) + sorted((here.parent / "shapes").glob("*.py"))
    for source in sources + [here.parent / "layout.py"]:
        digest.update(source.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "raytree"
    return str(base / f"numba-{numba.__version__}-{digest.hexdigest()[:12]}")


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = _cache_dir()
inlining.install()   # a quarter off the first compile (tracer.inlining)
