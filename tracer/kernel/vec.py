"""3-vectors as tuples, so compiled code keeps them in registers (no array allocation)."""

import math

import numpy as np
from numba import njit


def _compiled_without_refcounts():
    """Kernel options. The kernel allocates nothing (callers pass every buffer),
    so numba's runtime (NRT) can be left out: with it, each call of a helper
    that takes an array bumps that array's reference count atomically on the way
    in and out, which made a 7 ns helper cost 175 ns. ``_nrt`` is a private numba
    flag; if a numba release refuses it, the kernel still works, only slower.

    No fastmath, not even FMA contraction: the watertight triangle test needs a
    shared edge's function computed the same way for both of its triangles."""
    options = dict(cache=True, nogil=True, error_model="numpy")
    try:
        njit(_nrt=False, nogil=True)(lambda: 0)()
        return {**options, "_nrt": False}
    except Exception:  # noqa: BLE001 -- any refusal means: compile the plain way
        return options


OPTIONS = _compiled_without_refcounts()
#: The kernel's float type. tracer.float32 builds the same kernel with np.float32
#: (it rewrites this line), so everything derived from REAL follows it.
REAL = np.float64
INF = REAL(math.inf)
#: Half the distance from 1 to the next float: a rounded operation is off by at most u·|x|.
UNIT_ROUNDOFF = float(np.finfo(REAL).eps) / 2
jit = njit(**OPTIONS)
#: For the helpers that take the scene tuple P: numba passes each of its arrays
#: as separate scalars, so a call that is not inlined moves ~90 arguments.
inline = njit(inline="always", **OPTIONS)


@jit
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@jit
def mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@jit
def madd(a, b, s):
    """a + s·b"""
    return (a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])


@jit
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit
def norm(a):
    return math.sqrt(dot(a, a))


@jit
def unit(a):
    return mul(a, 1.0 / norm(a))


@jit
def max_abs(a):
    return max(abs(a[0]), abs(a[1]), abs(a[2]))


@jit
def row3(array, start):
    return (array[start], array[start + 1], array[start + 2])


@jit
def affine(m, p):
    """m (3×4) · [p, 1]"""
    return (m[0, 0] * p[0] + m[0, 1] * p[1] + m[0, 2] * p[2] + m[0, 3],
            m[1, 0] * p[0] + m[1, 1] * p[1] + m[1, 2] * p[2] + m[1, 3],
            m[2, 0] * p[0] + m[2, 1] * p[1] + m[2, 2] * p[2] + m[2, 3])


@jit
def linear(m, d):
    """The 3×3 part of m times d (a direction: no translation)."""
    return (m[0, 0] * d[0] + m[0, 1] * d[1] + m[0, 2] * d[2],
            m[1, 0] * d[0] + m[1, 1] * d[1] + m[1, 2] * d[2],
            m[2, 0] * d[0] + m[2, 1] * d[1] + m[2, 2] * d[2])


@jit
def put3(array, start, v):
    array[start], array[start + 1], array[start + 2] = v[0], v[1], v[2]

