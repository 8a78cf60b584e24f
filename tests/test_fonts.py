"""The shipped font has every glyph the viewer and the lessons can show (the ImGui default
font drew `?` for Σ and the subscripts), and ImGui really draws them from it."""

import ast
from pathlib import Path

import numpy as np
import pytest
from fontTools.ttLib import TTFont

from viewer.fonts import BOLD, REGULAR

from conftest import gl_target

ROOT = Path(__file__).resolve().parent.parent


def shown_strings():
    """Every string the code can put on screen: literals and f-string parts under viewer/ and
    tracer/ (refusals and ray trees are shown in the viewer), docstrings left out; and the
    text of every lesson file."""
    for path in sorted((ROOT / "viewer").rglob("*.py")) + sorted((ROOT / "tracer").rglob("*.py")):
        if path.name == "glyphs.py":               # its table lists stand-ins for glyphs a font may lack
            continue
        tree = ast.parse(path.read_text())
        docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                      if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef))
                      and node.body and isinstance(node.body[0], ast.Expr)
                      and isinstance(node.body[0].value, ast.Constant)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
                yield path.relative_to(ROOT), node.value
    for path in sorted((ROOT / "lessons").rglob("*.toml")):
        yield path.relative_to(ROOT), path.read_text(encoding="utf-8")


@pytest.mark.parametrize("font", [REGULAR, BOLD], ids=lambda p: p.name)
def test_every_character_the_viewer_can_show_is_in_the_font(font):
    cmap = TTFont(font).getBestCmap()
    missing = {}
    for where, text in shown_strings():
        for ch in text:
            if ord(ch) >= 32 and ch not in "\t\n\r" and ord(ch) not in cmap:
                missing.setdefault(ch, str(where))
    assert missing == {}, {f"U+{ord(c):04X} {c}": w for c, w in missing.items()}
    assert (ROOT / "assets" / "fonts" / "LICENSE-DejaVu.txt").is_file()


def test_imgui_draws_the_formula_glyphs_not_the_fallback():
    """Σ, φ, ₗ and · each drawn alone differ from the fallback '?' drawn the same way."""
    from imgui_bundle import imgui

    def draw(text):
        def frame(ctx, fbo, width, height):
            fbo.clear(0.0, 0.0, 0.0)
            imgui.get_foreground_draw_list().add_text((10, 10), 0xFFFFFFFF, text)
        with gl_target((64, 40)) as target:
            for _ in range(2):                   # the first frame bakes the glyphs
                target.draw_frame(frame)
            return target.read_rgb()

    fallback = draw("?")
    assert fallback.max() > 0                    # something is drawn at all
    for glyph in ("Σ", "φ", "ₗ", "ᵀ", "≤"):
        image = draw(glyph)
        assert image.max() > 0 and not np.array_equal(image, fallback), glyph
