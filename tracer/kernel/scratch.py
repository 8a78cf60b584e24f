"""Room in the compiled function's own stack frame, for a kernel that allocates nothing
(see vec.OPTIONS): a bounding volume hierarchy walk keeps the nodes still to visit in it.

``stack = stack_slots(STACK)`` reserves STACK int64 slots with LLVM's ``alloca`` in the
entry block of the function being compiled (once per call, not once per loop turn);
``put(stack, k, value)`` and ``get(stack, k)`` write and read slot k. The memory lives
until that function returns, starts undefined, and is not bounds-checked: callers keep
k below STACK.
"""

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload

#: Slots in a hierarchy walk's stack: more than any tree the builder makes is deep.
STACK = 64


def stack_slots(count):
    """``count`` slots (plain Python, as the readable tracer runs this code: a list)."""
    return [0] * count


def put(slots, k, value):
    """slots[k] = value."""
    slots[k] = value


def get(slots, k):
    """slots[k]."""
    return slots[k]


@intrinsic
def _alloca(typingctx, count):
    """A pointer to ``count`` (a compile-time constant) int64 slots in the function's frame."""
    if not isinstance(count, types.IntegerLiteral):
        return None

    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.int64), size=count.literal_value)
    return types.CPointer(types.int64)(count), codegen


@intrinsic
def _store(typingctx, slots, k, value):
    def codegen(context, builder, signature, args):
        ptr, index, x = args
        x = context.cast(builder, x, signature.args[2], types.int64)
        builder.store(x, builder.gep(ptr, [index]))
        return context.get_dummy_value()
    return types.void(slots, k, value), codegen


@intrinsic
def _load(typingctx, slots, k):
    def codegen(context, builder, signature, args):
        ptr, index = args
        return builder.load(builder.gep(ptr, [index]))
    return types.int64(slots, k), codegen


# Compiled, the three are the frame's slots (the overloads run at typing time).
@overload(stack_slots)
def _stack_slots(count):
    return lambda count: _alloca(count)


@overload(put)
def _put(slots, k, value):
    return lambda slots, k, value: _store(slots, k, value)


@overload(get)
def _get(slots, k):
    return lambda slots, k: _load(slots, k)
