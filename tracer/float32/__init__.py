"""The kernel again, in single precision: the same source, every float made float32.

    from tracer.float32.kernel import trace       # tracer.kernel.trace, float32 throughout

Nothing here is written twice. The kernel's modules (:mod:`tracer.kernel`) and the
shapes' (:mod:`tracer.shapes`) are read as they are and rewritten, once per version of
their source, into a folder beside numba's cache; that folder is this package's path,
so ``tracer.float32.kernel.trace`` is ``tracer/kernel/trace.py`` with

- ``REAL = np.float64`` (in :mod:`tracer.kernel.vec`) made ``np.float32``, so every
  constant derived from it (``INF``, the slab test's slack, the offset sizes) and every
  buffer the kernel allocates follows;
- each float literal, ``float(x)`` and ``math.inf`` in a compiled function made
  ``REAL(...)``, so no operation is promoted back to float64 (numba types ``0.5`` as a
  double; a float32 times it would be one);
- the imports of ``tracer.kernel`` and ``tracer.shapes`` pointed here.

:func:`double_operations` counts what float64 arithmetic is left in the compiled code,
and a test keeps it at none. Only images are traced in float32 (``tracer.render(scene,
precision="float32")``); ray trees, the viewer and the readable tracer stay float64.
"""

from __future__ import annotations

import ast
import hashlib
import os
import re
import tempfile
from pathlib import Path

import tracer.kernel  # noqa: F401 -- sets numba's cache folder before anything here compiles

_TRACER = Path(__file__).resolve().parent.parent
#: The packages rewritten here, and where their rewritten copies are imported from.
_PACKAGES = ("kernel", "shapes")
_DECORATORS = {"jit", "inline", "njit"}


class _Single(ast.NodeTransformer):
    """Rewrites one module (``everything``: every function is compiled code, as in the
    dispatch's generated source; otherwise only decorated ones)."""

    def __init__(self, everything: bool = False):
        self.everything = everything
        self.depth = 0

    def visit_ImportFrom(self, node: ast.ImportFrom) -> ast.ImportFrom:
        for package in _PACKAGES:
            if node.module == f"tracer.{package}" or (node.module or "").startswith(f"tracer.{package}."):
                node.module = "tracer.float32." + node.module.removeprefix("tracer.")
        return node

    def visit_Assign(self, node: ast.Assign) -> ast.AST:
        if self.depth == 0 and [getattr(t, "id", None) for t in node.targets] == ["REAL"]:
            node.value = ast.parse("_numpy.float32", mode="eval").body
            return node
        return self.generic_visit(node)

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.AST:
        compiled = self.everything or any(_decorator_name(d) in _DECORATORS for d in node.decorator_list)
        if not compiled and self.depth == 0:             # plain Python (a shape's parse, pack, preview): as it is
            return node
        self.depth += 1
        node.body = [self.visit(statement) for statement in node.body]
        self.depth -= 1
        return node

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        if self.depth and getattr(node.func, "id", None) == "float":
            return _call("_REAL", *node.args)
        if self.depth == 0 and getattr(node.func, "id", None) == "compile":
            node.args[0] = _call("single_source", node.args[0], ast.Constant(True))
        return node

    def visit_Constant(self, node: ast.Constant) -> ast.AST:
        if self.depth and type(node.value) is float:
            return _call("_REAL", node)
        return node

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        if self.depth and node.attr == "inf" and getattr(node.value, "id", None) == "math":
            return _call("_REAL", node)
        return self.generic_visit(node)


def _decorator_name(decorator: ast.expr) -> str | None:
    target = decorator.func if isinstance(decorator, ast.Call) else decorator
    return getattr(target, "id", None) or getattr(target, "attr", None)


def _call(name: str, *args: ast.expr) -> ast.Call:
    return ast.Call(func=ast.Name(id=name, ctx=ast.Load()), args=list(args), keywords=[])


_PRELUDE = "import numpy as _numpy\n_REAL = _numpy.float32\nfrom tracer.float32 import single_source\n"


def single_source(source: str, everything: bool = False) -> str:
    """``source`` (a kernel or shape module, or the dispatch's generated code with
    ``everything``) rewritten to float32, as text."""
    tree = _Single(everything).visit(ast.parse(source))
    body = tree.body
    at = 0
    while at < len(body) and (isinstance(body[at], ast.ImportFrom) and body[at].module == "__future__"
                              or at == 0 and isinstance(body[at], ast.Expr)
                              and isinstance(body[at].value, ast.Constant)):
        at += 1
    tree.body = body[:at] + ast.parse(_PRELUDE).body + body[at:]
    return ast.unparse(ast.fix_missing_locations(tree))


def _sources() -> dict[str, str]:
    """Relative path → rewritten text, for every module of the rewritten packages."""
    out = {}
    for package in _PACKAGES:
        for path in sorted((_TRACER / package).glob("*.py")):
            relative = f"{package}/{path.name}"
            if relative == "kernel/__init__.py":     # it only sets numba's cache folder, once, above
                out[relative] = '"""The compiled kernel in float32 (see tracer.float32)."""\n'
            else:
                out[relative] = (f"# Made by tracer.float32 from tracer/{relative}: edit that file, not this one.\n"
                                 + single_source(path.read_text()))
    return out


def _write(folder: Path, sources: dict[str, str]) -> None:
    """Each file written only if it differs (numba's cache is keyed by the file's stamp),
    and atomically (two processes may write it at once)."""
    for relative, text in sources.items():
        target = folder / relative
        if target.exists() and target.read_text() == text:
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=target.parent, suffix=".tmp")
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(temporary, target)


def _folder(sources: dict[str, str]) -> Path:
    import numba  # noqa: PLC0415

    digest = hashlib.sha1("".join(f"{k}\0{v}\0" for k, v in sorted(sources.items())).encode())
    return Path(numba.config.CACHE_DIR) / f"float32-source-{digest.hexdigest()[:12]}"


_SOURCES = _sources()
FOLDER = _folder(_SOURCES)
try:
    _write(FOLDER, _SOURCES)
except OSError:                       # a read-only cache: this process's own copy (compiled each run)
    FOLDER = Path(tempfile.mkdtemp(prefix="raytree-float32-"))
    _write(FOLDER, _SOURCES)
__path__ = [str(FOLDER)]  # noqa: F811 -- this package's modules are the rewritten ones


def double_operations(dispatcher) -> dict[str, int]:
    """How many float64 operations (by LLVM instruction) the compiled ``dispatcher``'s
    code holds, over every signature it was compiled for: none in a float32 kernel."""
    counts: dict[str, int] = {}
    pattern = re.compile(r"= (fadd|fsub|fmul|fdiv|frem|fcmp \w+|fneg) (?:\w+ )*double\b|call double @llvm\.(\w+)\.f64")
    for text in dispatcher.inspect_llvm().values():
        for match in pattern.finditer(text):
            name = match.group(1) or match.group(2)
            counts[name] = counts.get(name, 0) + 1
    return counts
