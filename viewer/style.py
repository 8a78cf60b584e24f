"""Colours and dash styles of the viewer: the Okabe–Ito palette, safe for colour-blind
students, with a dash style per ray kind so no meaning rests on colour alone."""

from viewer.lines import DASH_DOT, DASHED, DOTTED, SOLID


def _rgba(hex_colour: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    h = hex_colour.lstrip("#")
    return (int(h[0:2], 16) / 255, int(h[2:4], 16) / 255, int(h[4:6], 16) / 255, alpha)


RAY_COLOURS = {
    "dark": {"primary": _rgba("#56B4E9"), "reflected": _rgba("#E69F00"), "transmitted": _rgba("#009E73"),
             "shadow": _rgba("#F0E442"), "blocked": _rgba("#D55E00")},
    "light": {"primary": _rgba("#0072B2"), "reflected": _rgba("#D55E00"), "transmitted": _rgba("#009E73"),
              "shadow": _rgba("#CC79A7"), "blocked": _rgba("#000000")},
}
RAY_DASH = {"primary": SOLID, "reflected": DASHED, "transmitted": DASH_DOT, "shadow": DOTTED, "blocked": DOTTED}
NORMAL_COLOUR = {"dark": _rgba("#FFFFFF", 0.8), "light": _rgba("#000000", 0.7)}
AXIS_COLOURS = (_rgba("#E8564A"), _rgba("#5BBF5B"), _rgba("#4A7FE8"))     # X / u red, Y / v green, Z / n blue
FRAME_COLOUR = {"dark": _rgba("#CCCCCC", 0.9), "light": _rgba("#333333", 0.9)}
GRID_COLOUR = {"dark": _rgba("#CCCCCC", 0.25), "light": _rgba("#333333", 0.25)}
BACKGROUND = {"dark": (0.11, 0.11, 0.13, 1.0), "light": (0.96, 0.96, 0.94, 1.0)}
