"""One atomic counter, so the image kernel's threads take work as they get free.

numba has no atomic operations for CPU code; :func:`take` is LLVM's ``atomicrmw add``
written as a numba intrinsic (a few lines of llvmlite), the way a C tracer's threads
share a ``std::atomic<int>`` of the next tile.
"""

from numba.core import types
from numba.core.extending import intrinsic


@intrinsic
def take(typingctx, counter):
    """``counter[0]`` before adding one to it, atomically: each call gets a number no
    other call (in any thread) gets. ``counter`` is a one-element int64 array."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64):
        return None
    signature = types.int64(counter)

    def codegen(context, builder, sig, args):
        array = context.make_array(sig.args[0])(context, builder, args[0])
        one = context.get_constant(types.int64, 1)
        return builder.atomic_rmw("add", array.data, one, "monotonic")
    return signature, codegen
