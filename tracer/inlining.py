"""numba's ``inline="always"`` without the IR copies that took a quarter of the kernel's first compile.

The kernel inlines its helpers at numba's IR level (:data:`tracer.kernel.vec.inline`),
so the scene tuple is not passed call by call. numba's inliner builds the callee's IR
afresh for every call site and then deep-copies it twice (numba/numba#8989, open;
numba-cuda's open pull request 689 proposes the same change), each block on its own,
and each block's copy copies the whole variable scope with it: the tracer inlined into
the image kernel is ~250 blocks over ~3,400 variables, so its copies alone took 6 s.

:func:`install` rewrites ``InlineWorker.inline_ir`` from numba's own source, changing
two things only:

- the IR built for the call (``inline_function``, the one path that builds it fresh
  and drops the untouched copy it gets back) is used as it is, not copied;
- where a copy is still made (numba's other callers hand in IR they keep), the blocks
  are copied in one ``deepcopy``, so they share one copy of their scope, as the original
  blocks share one scope.

The inlined code, and so the compiled kernel, is the same; the first compile of the
image kernel went from 30-37 s to 24-28 s on the 2-core machine (docs/speed.md). If the
installed numba's source is not the one this was written against, nothing is changed
(:data:`installed` says why) and the kernel compiles as slowly as before, no differently.
"""

from __future__ import annotations

import inspect
import textwrap
import types

#: Whether :func:`install` changed numba's inliner, or why not.
installed: bool | str = "not yet"

_COPY_EACH_BLOCK = """        kernel_copy.blocks = {}
        for block_label, block in the_ir.blocks.items():
            new_block = copy.deepcopy(the_ir.blocks[block_label])
            kernel_copy.blocks[block_label] = new_block
        return kernel_copy"""
_COPY_ALL_BLOCKS = """        kernel_copy.blocks = copy.deepcopy(the_ir.blocks)   # one scope copy for them all
        return kernel_copy"""
_REPLACEMENTS = (
    (_COPY_EACH_BLOCK, _COPY_ALL_BLOCKS),
    ("    callee_ir = copy_ir(callee_ir)\n",
     "    if not fresh:\n        callee_ir = copy_ir(callee_ir)\n"),
    ("    callee_ir_original = copy_ir(callee_ir)\n",
     "    callee_ir_original = callee_ir if fresh else copy_ir(callee_ir)\n"),
    ("arg_typs=None):", "arg_typs=None, fresh=False):"),
)


def install() -> bool | str:
    """Give numba's inliner the two changes above (once); True, or the reason it did not."""
    global installed
    if installed is True:
        return installed
    try:
        from numba.core import inline_closurecall  # noqa: PLC0415
        worker = inline_closurecall.InlineWorker
        source = textwrap.dedent(inspect.getsource(worker.inline_ir))
    except (ImportError, AttributeError, OSError, TypeError) as error:
        installed = f"numba's inliner is not where it was: {error}"
        return installed
    calls = textwrap.dedent(inspect.getsource(worker.inline_function))
    if "callee_ir = self.run_untyped_passes(function)" not in calls or calls.count("self.inline_ir(") != 1:
        installed = f"numba {_numba_version()}'s inline_function differs from the one this replaces"
        return installed
    for old, new in _REPLACEMENTS:
        if source.count(old) != 1:
            installed = f"numba {_numba_version()}'s inline_ir differs from the one this rewrites"
            return installed
        source = source.replace(old, new)
    namespace: dict = {}
    exec(compile(source, inline_closurecall.__file__, "exec"), vars(inline_closurecall).copy(), namespace)  # noqa: S102 -- numba's own source, two edits
    rewritten = namespace["inline_ir"]
    # the module's own globals, not a copy: names numba rebinds later are seen as numba sees them
    inline_ir = types.FunctionType(rewritten.__code__, vars(inline_closurecall), "inline_ir",
                                   rewritten.__defaults__, rewritten.__closure__)
    inline_ir.__kwdefaults__, inline_ir.__doc__ = rewritten.__kwdefaults__, worker.inline_ir.__doc__

    def inline_function(self, caller_ir, block, i, function, arg_typs=None):
        """numba's, but the IR it builds for this call is not copied before use."""
        callee_ir = self.run_untyped_passes(function)
        return self.inline_ir(caller_ir, block, i, callee_ir, function.__code__.co_freevars,
                              arg_typs=arg_typs, fresh=True)

    worker.inline_ir = inline_ir
    worker.inline_function = inline_function
    installed = True
    return installed


def _numba_version() -> str:
    import numba  # noqa: PLC0415
    return numba.__version__
