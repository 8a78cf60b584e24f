"""Room in the compiled function's own stack frame, for a kernel that allocates nothing
(see vec.OPTIONS): a bounding volume hierarchy walk keeps the nodes still to visit in it.

``stack = stack_slots(STACK)`` reserves STACK int64 slots (``float_slots``: ones of the kernel's REAL)
with LLVM's ``alloca`` in the entry block of the function being compiled (once per call,
not once per loop turn); ``put(stack, k, value)`` and ``get(stack, k)`` write and read
slot k. The memory lives until that function returns, starts undefined, and is not
bounds-checked: callers keep k below the count they asked for.
"""

import numba
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload

from tracer.kernel.vec import REAL


def stack_slots(count):
    """``count`` int64 slots (plain Python, as the readable tracer runs this code: a list)."""
    return [0] * count


def float_slots(count):
    """``count`` float64 slots (plain Python: a list)."""
    return [0.0] * count


def put(slots, k, value):
    """slots[k] = value."""
    slots[k] = value


def get(slots, k):
    """slots[k]."""
    return slots[k]


def _alloca_of(dtype):
    @intrinsic
    def alloca(typingctx, count):
        """A pointer to ``count`` (a compile-time constant) slots of ``dtype`` in the function's frame."""
        if not isinstance(count, types.IntegerLiteral):
            return None

        def codegen(context, builder, signature, args):
            return cgutils.alloca_once(builder, context.get_value_type(dtype), size=count.literal_value)
        return types.CPointer(dtype)(count), codegen
    return alloca


_alloca_int, _alloca_float = _alloca_of(types.int64), _alloca_of(numba.from_dtype(REAL))


@intrinsic
def _store(typingctx, slots, k, value):
    def codegen(context, builder, signature, args):
        ptr, index, x = args
        x = context.cast(builder, x, signature.args[2], signature.args[0].dtype)
        builder.store(x, builder.gep(ptr, [index]))
        return context.get_dummy_value()
    return types.void(slots, k, value), codegen


@intrinsic
def _load(typingctx, slots, k):
    def codegen(context, builder, signature, args):
        ptr, index = args
        return builder.load(builder.gep(ptr, [index]))
    return slots.dtype(slots, k), codegen


# Compiled, these are the frame's slots (the overloads run at typing time).
@overload(stack_slots)
def _stack_slots(count):
    return lambda count: _alloca_int(count)


@overload(float_slots)
def _float_slots(count):
    return lambda count: _alloca_float(count)


@overload(put)
def _put(slots, k, value):
    return lambda slots, k, value: _store(slots, k, value)


@overload(get)
def _get(slots, k):
    return lambda slots, k: _load(slots, k)
