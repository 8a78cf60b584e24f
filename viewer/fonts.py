"""The fonts the viewer shows text in, shipped in ``assets/fonts`` (DejaVu Sans, its
licence beside it): the slides' formulas need glyphs the ImGui default font lacks
(Σ, φ θ η, subscripts ₗ and superscripts ᵀ, ·, −, ×, →, ≤, ∥).

ImGui 1.92 bakes glyphs on demand (the renderer creates and updates the atlas
texture as text asks for it), so loading the file is enough: no glyph ranges.
"""

from __future__ import annotations

from pathlib import Path

from imgui_bundle import imgui

FONTS = Path(__file__).resolve().parent.parent / "assets" / "fonts"
REGULAR = FONTS / "DejaVuSans.ttf"
BOLD = FONTS / "DejaVuSans-Bold.ttf"
#: Text size in points at text scale 1 (Ctrl+= / Ctrl+− scale it).
SIZE = 15.0


def load_fonts(io) -> dict[str, imgui.ImFont]:
    """Add the regular and bold faces to the atlas; the regular one becomes the default."""
    fonts = {"regular": io.fonts.add_font_from_file_ttf(str(REGULAR), SIZE),
             "bold": io.fonts.add_font_from_file_ttf(str(BOLD), SIZE)}
    io.font_default = fonts["regular"]
    return fonts
