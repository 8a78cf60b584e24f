"""The slab test of a hierarchy node's children all at once (tracer.shapes.bvh, WIDTH of them).

``entries(box, o, inv, near, far, t_max)`` is, for each child k of the node whose row of
the box table is ``box``, where the segment 0 ≤ t ≤ t_max enters the child's box, or
inf where it misses it (Kay & Kajiya's slabs; Williams et al. 2005 for the branch-free
form). ``near[a]`` and ``far[a]`` are the columns where the children's near and far
planes on axis a begin: WIDTH floats side by side, one per child.

The plain function below is the formula, run as it is by the readable tracer. Compiled,
the same numbers come from LLVM's <WIDTH x double> vectors, a few instructions per step
for all the children (numba does not vectorise the scalar tests by itself): the planes
are widened from float32 exactly, and each subtraction, product, min and max is the IEEE
one of the scalar code (a select on an ordered compare, as ``larger`` and ``smaller``,
NaN included), so the entries are those of the plain function. In the float32 build
(tracer.float32) the vectors are <WIDTH x float> and the planes are read as they are.
"""

import math

from llvmlite import ir
from numba import types
from numba.extending import intrinsic, overload

from tracer.kernel.vec import REAL, UNIT_ROUNDOFF, jit
from tracer.shapes.bvh import WIDTH

#: Slack on a box's far side: the slab test's rounding must never cut off a triangle
#: the ray meets at its edge (pbrt-v4 §6.8: 1 + 2γ₃).
BOX_SLACK = REAL(1.0 + 6 * UNIT_ROUNDOFF)


@jit
def larger(a, b):
    """a if a > b, else b: the max of the slab test, which keeps b where a is NaN."""
    return a if a > b else b


@jit
def smaller(a, b):
    """a if a < b, else b: the min of the slab test, which keeps b where a is NaN."""
    return a if a < b else b


@jit
def enters(near, far, o, inv, t_max):
    """Where the segment 0 ≤ t ≤ t_max enters one box, or inf where it misses it:
    max over axes of the near planes' t (and 0) if that is at most the far planes' least
    t (and t_max), widened by BOX_SLACK. ``near[a]`` is the box's near plane on axis a,
    ``far[a]`` its far one (lo and hi where 1/d ≥ 0, hi and lo where not).

    On an axis the ray does not move along, 1/d is ±inf, so each plane's t is ±inf (the
    ray is on one side of it for good), or NaN where the ray lies in that very plane:
    0·inf. ``larger`` and ``smaller`` keep their second operand where the first is NaN,
    and nested as here (0 and t_max last) neither result is ever NaN: such a plane
    constrains nothing, as pbrt's slab test lets it (a ray along a face of a cube mesh
    at ±1 meets the face's edge: hard case 27). Where one of an axis pair is NaN the
    other's constraint may go too: a box kept that need not be, never a hit lost.
    """
    t0 = larger(larger((near[0] - o[0]) * inv[0], (near[1] - o[1]) * inv[1]), larger((near[2] - o[2]) * inv[2], 0.0))
    t1 = smaller(smaller((far[0] - o[0]) * inv[0], (far[1] - o[1]) * inv[1]),
                 smaller((far[2] - o[2]) * inv[2], t_max)) * BOX_SLACK
    return t0 if t0 <= t1 else math.inf


def entries(box, o, inv, near, far, t_max):
    """(e₀, …, e_WIDTH−1): e_k = :func:`enters` of child k's box, whose planes on axis a
    are ``box[near[a] + k]`` and ``box[far[a] + k]``."""
    return tuple(enters((box[near[0] + k], box[near[1] + k], box[near[2] + k]),
                        (box[far[0] + k], box[far[1] + k], box[far[2] + k]), o, inv, t_max) for k in range(WIDTH))


@intrinsic
def _entries_at_once(typingctx, box, o, inv, near, far, t_max):
    real = types.float32 if o.dtype == types.float32 else types.float64    # the kernel's REAL
    result = types.UniTuple(real, WIDTH)

    def codegen(context, builder, signature, args):
        box_v, o_v, inv_v, near_v, far_v, t_max_v = args
        data = context.make_array(signature.args[0])(context, builder, box_v).data
        single = real == types.float32
        vec, f32xw = ir.VectorType(ir.FloatType() if single else ir.DoubleType(), WIDTH), ir.VectorType(ir.FloatType(), WIDTH)

        def splat(x):
            v = ir.Constant(vec, ir.Undefined)
            for k in range(WIDTH):
                v = builder.insert_element(v, x, ir.Constant(ir.IntType(32), k))
            return v

        def planes(column):            # the children's float32 planes at ``column``, widened exactly
            ptr = builder.bitcast(builder.gep(data, [column]), f32xw.as_pointer())
            planes = builder.load(ptr, align=4)
            return planes if single else builder.fpext(planes, vec)

        def vmax(a, b):
            return builder.select(builder.fcmp_ordered(">", a, b), a, b)

        def vmin(a, b):
            return builder.select(builder.fcmp_ordered("<", a, b), a, b)

        def slab(columns, axis):
            column = builder.extract_value(columns, axis)
            o_a, inv_a = splat(builder.extract_value(o_v, axis)), splat(builder.extract_value(inv_v, axis))
            return builder.fmul(builder.fsub(planes(column), o_a), inv_a)

        t0 = vmax(vmax(slab(near_v, 0), slab(near_v, 1)), vmax(slab(near_v, 2), ir.Constant(vec, [0.0] * WIDTH)))
        t1 = vmin(vmin(slab(far_v, 0), slab(far_v, 1)), vmin(slab(far_v, 2), splat(t_max_v)))
        t1 = builder.fmul(t1, ir.Constant(vec, [float(BOX_SLACK)] * WIDTH))
        e = builder.select(builder.fcmp_ordered("<=", t0, t1), t0, ir.Constant(vec, [math.inf] * WIDTH))
        values = [builder.extract_element(e, ir.Constant(ir.IntType(32), k)) for k in range(WIDTH)]
        return context.make_tuple(builder, result, values)

    if not (isinstance(box, types.Array) and box.dtype == types.float32 and box.ndim == 1):
        return None
    return result(box, o, inv, near, far, t_max), codegen


@overload(entries)
def _entries(box, o, inv, near, far, t_max):
    return lambda box, o, inv, near, far, t_max: _entries_at_once(box, o, inv, near, far, t_max)

