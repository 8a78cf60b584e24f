"""Text the loaded font can draw: a character the font lacks is written with ASCII
(``−`` as ``-``, ``∥`` as ``||``, ``θ`` as ``theta``), never drawn as ``?``.

ImGui's default font has ASCII and Latin-1 only (``·`` and ``×`` are there, ``−`` and
``θ`` are not), so the tracer's messages (``up' = up − (up·n)n``) and the slide formulas
(``Σₗ Sₗ·Iₗ``) pass through :func:`shown`; with a font that has Greek, sub- and
superscripts they show as written.
"""

from __future__ import annotations

import unicodedata

from imgui_bundle import imgui

STAND_INS = {
    "−": "-", "–": "-", "—": "-", "∥": "||", "‖": "||", "⟂": "perp", "⊥": "perp", "≥": ">=", "≤": "<=",
    "≠": "!=", "≈": "~", "→": "->", "←": "<-", "′": "'", "″": "''", "•": ".", "∙": ".", "…": "...",
    "θ": "theta", "φ": "phi", "Σ": "sum", "η": "eta", "λ": "lambda", "π": "pi", "τ": "tau", "∞": "inf",
    "√": "sqrt", "∇": "grad", "⌊": "floor(", "⌋": ")",
}
_known: dict[tuple[str, str], bool] = {}      # (font, character) -> the font draws it


def shown(text: str) -> str:
    """``text`` with each character the current font lacks replaced by its ASCII stand-in
    (STAND_INS, else its compatibility decomposition, else ``?`` as a last resort)."""
    if text.isascii():
        return text
    font = imgui.get_font()
    name = font.get_debug_name()
    return "".join(c if c.isascii() or _has(font, name, c) else _stand_in(font, name, c) for c in text)


def _has(font, name: str, c: str) -> bool:
    key = (name, c)
    if key not in _known:
        _known[key] = bool(font.is_glyph_in_font(ord(c)))
    return _known[key]


def _stand_in(font, name: str, c: str) -> str:
    if c in STAND_INS:
        return STAND_INS[c]
    plain = unicodedata.normalize("NFKD", c)          # ₗ -> l, ² -> 2, é -> e + accent
    plain = "".join(ch for ch in plain if ch.isascii() or _has(font, name, ch))
    return plain if plain else "?"
