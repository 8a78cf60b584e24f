"""The lecture's slides by number (docs/lessons.md lists them for teachers): a lesson step
names the slide it belongs to, and the panel shows "Slide 18: Reflected ray"."""

SLIDES = {
    1: "Implementation issues", 2: "View coordinate system", 3: "View plane: normal direction",
    4: "View plane: directions v and u", 5: "Window and eye", 6: "Transformation from WCS to VCS (2D)",
    7: "Transformation from WCS to VCS", 8: "Transformation from WCS to VCS",
    9: "3D viewing interface (revisit)", 10: "Set up, steps 1-4", 11: "Set up: pixels",
    12: "Set up: the ray", 13: "Set up: shading", 14: "Review: ray casting",
    15: "Recursive ray tracing", 16: "Recursive ray tracing", 17: "Different rays", 18: "Reflected ray",
    19: "Refracted ray: Snell's law", 20: "Refracted ray: the formula", 21: "The ray tree",
    22: "The ray tree", 23: "The ray tree", 24: "When to stop", 25: "Phong illumination model",
    26: "Illumination in shadow", 27: "With reflection and transmission", 28: "Whitted 1980",
    29: "Other example", 30: "Other features", 31: "Anti-aliasing",
}


def slide_names(numbers) -> str:
    """ "Slides 21-23: The ray tree" / "Slides 2, 3: View coordinate system; View plane: normal direction"."""
    numbers = sorted(numbers)
    titles = list(dict.fromkeys(SLIDES[n] for n in numbers))
    if len(numbers) == 1:
        head = f"Slide {numbers[0]}"
    elif numbers == list(range(numbers[0], numbers[-1] + 1)):
        head = f"Slides {numbers[0]}-{numbers[-1]}"
    else:
        head = "Slides " + ", ".join(map(str, numbers))
    return f"{head}: {'; '.join(titles)}"
