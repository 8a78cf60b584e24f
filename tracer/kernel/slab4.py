"""The slab test of four boxes at once: a 4-wide hierarchy node's children (tracer.shapes.bvh).

``entries(box, o, inv, near, far, t_max)`` is, for each child k = 0..3 of the node whose
row of the box table is ``box``, where the segment 0 ≤ t ≤ t_max enters the child's box,
or inf where it misses it (Kay & Kajiya's slabs; Williams et al. 2005 for the branch-free
form). ``near[a]`` and ``far[a]`` are the columns where the children's near and far
planes on axis a begin: four floats side by side, one per child.

The plain function below is the formula, run as it is by the readable tracer. Compiled,
the same numbers come from LLVM's <4 x double> vectors, one instruction per step for all
four children (numba does not vectorise the four scalar tests by itself): the planes are
widened from float32 exactly, and each subtraction, product, min and max is the IEEE one
of the scalar code, so the entries are those of the plain function (no NaN occurs: 1/d is
finite, see tracer.shapes.mesh.HUGE).
"""

import math

from llvmlite import ir
from numba import types
from numba.extending import intrinsic, overload

#: Slack on a box's far side: the slab test's rounding must never cut off a triangle
#: the ray meets at its edge (pbrt-v4 §6.8: 1 + 2γ₃).
BOX_SLACK = 1.0 + 6.7e-16


def entries(box, o, inv, near, far, t_max):
    """(e₀, e₁, e₂, e₃): e_k = max over axes of the near planes' t (and 0) if that is at
    most the far planes' least t (and t_max), widened by BOX_SLACK; else inf."""
    out = []
    for k in range(4):
        t0 = max(max((box[near[0] + k] - o[0]) * inv[0], (box[near[1] + k] - o[1]) * inv[1]),
                 max((box[near[2] + k] - o[2]) * inv[2], 0.0))
        t1 = min(min((box[far[0] + k] - o[0]) * inv[0], (box[far[1] + k] - o[1]) * inv[1]),
                 min((box[far[2] + k] - o[2]) * inv[2], t_max)) * BOX_SLACK
        out.append(t0 if t0 <= t1 else math.inf)
    return tuple(out)


@intrinsic
def _entries4(typingctx, box, o, inv, near, far, t_max):
    result = types.UniTuple(types.float64, 4)

    def codegen(context, builder, signature, args):
        box_v, o_v, inv_v, near_v, far_v, t_max_v = args
        data = context.make_array(signature.args[0])(context, builder, box_v).data
        vec, f32x4 = ir.VectorType(ir.DoubleType(), 4), ir.VectorType(ir.FloatType(), 4)

        def splat(x):
            v = ir.Constant(vec, ir.Undefined)
            for k in range(4):
                v = builder.insert_element(v, x, ir.Constant(ir.IntType(32), k))
            return v

        def planes(column):            # four float32 planes at ``column``, widened exactly
            ptr = builder.bitcast(builder.gep(data, [column]), f32x4.as_pointer())
            return builder.fpext(builder.load(ptr, align=4), vec)

        def vmax(a, b):
            return builder.select(builder.fcmp_ordered(">", a, b), a, b)

        def vmin(a, b):
            return builder.select(builder.fcmp_ordered("<", a, b), a, b)

        def slab(columns, axis):
            column = builder.extract_value(columns, axis)
            o_a, inv_a = splat(builder.extract_value(o_v, axis)), splat(builder.extract_value(inv_v, axis))
            return builder.fmul(builder.fsub(planes(column), o_a), inv_a)

        t0 = vmax(vmax(slab(near_v, 0), slab(near_v, 1)), vmax(slab(near_v, 2), ir.Constant(vec, [0.0] * 4)))
        t1 = vmin(vmin(slab(far_v, 0), slab(far_v, 1)), vmin(slab(far_v, 2), splat(t_max_v)))
        t1 = builder.fmul(t1, ir.Constant(vec, [BOX_SLACK] * 4))
        e = builder.select(builder.fcmp_ordered("<=", t0, t1), t0, ir.Constant(vec, [math.inf] * 4))
        values = [builder.extract_element(e, ir.Constant(ir.IntType(32), k)) for k in range(4)]
        return context.make_tuple(builder, result, values)

    if not (isinstance(box, types.Array) and box.dtype == types.float32 and box.ndim == 1):
        return None
    return result(box, o, inv, near, far, t_max), codegen


@overload(entries)
def _entries(box, o, inv, near, far, t_max):
    return lambda box, o, inv, near, far, t_max: _entries4(box, o, inv, near, far, t_max)

