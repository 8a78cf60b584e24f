"""The viewer's choices that its state, its panels and its session files share."""

KINDS = ("primary", "reflected", "transmitted", "shadow", "normal")   # what the 3D pane can show
LINE_MODES = ("pixel", "row", "column")      # whose primary rays are drawn: the pixel's, its row's, column's
THEMES = ("dark", "light")                   # light: for a projector
FONT_SCALES = (0.6, 3.0)                     # the text size, smallest and largest
