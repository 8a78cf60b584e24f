"""One module per shape: everything a shape needs, everywhere, behind one small interface.

A shape module (``sphere``, ``plane``, ``box``, ``triangle``, ``mesh``, ``cylinder``) has

- a frozen dataclass (``Sphere``, ``Plane``, ...) whose fields are its scene-file keys (``KEYS``), and
  ``parse(t, warnings)`` that checks them in an ``[[object]]`` table (:class:`tracer.table.Table`);
- ``pack(shape)``: its row of floats for the kernel, and the tables it needs besides
  (``TABLES`` names them: ``"triangles"``, and for a mesh its ``"bvh"``);
- the kernel's part, in object space (numba): ``hit`` (nearest root, slides 13–14),
  ``crossings`` (for shadow rays), ``surface`` (the hit point reprojected and the outward
  normal), and ``leaves_for_good(outward)``, the "cannot meet this surface again" rule;
  optionally ``occludes`` (any hit at all, for shadow rays past an opaque surface), and
  ``VECTOR_HIT = True`` where ``hit`` has no branch a compiler cannot make a select, so
  the image kernel's batches inline it and test several rays at once (sphere, box);
- for the viewer and the loader's warnings: ``preview`` (triangles), ``bounds`` (points
  that bound it, or ``None`` if it is infinite), ``contains``, ``flat_faces``;
- ``to_table(shape)``: its keys back as scene-file values (sessions, lessons).

Adding a shape is its module plus one line in :data:`SHAPES`: the kernel's dispatch
(:mod:`tracer.kernel.dispatch`) is generated from this list. A module is imported only
when a scene uses that shape (or when the kernel is compiled), so ``import tracer``
stays light.
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: The registered shapes, by scene-file name; a shape's kernel code is its index here.
SHAPES = ("sphere", "plane", "box", "triangle", "mesh", "cylinder")


def module(name: str) -> ModuleType:
    """The module of shape ``name`` (one of :data:`SHAPES`)."""
    return importlib.import_module(f"{__name__}.{name}")


def of(shape) -> ModuleType:
    """The module of a shape dataclass instance."""
    return module(shape.kind)


def code(name: str) -> int:
    """The kernel's number for shape ``name``."""
    return SHAPES.index(name)
