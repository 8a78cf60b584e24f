"""The report's figures (matplotlib, Agg: no display). Only the benchmark imports this."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import ticker  # noqa: E402

from benchmarks.errors import STEP, TIE, pareto_front, shown  # noqa: E402

#: Okabe–Ito, as the viewer's rays (docs: classroom conventions).
COLORS = {"samples": "#0072B2", "depth": "#D55E00", "threshold": "#009E73", "cross": "#CC79A7",
          "precision": "#E69F00"}
MARKERS = {"samples": "o", "depth": "s", "threshold": "^", "cross": "D", "precision": "x"}


def seconds_label(seconds: float) -> str:
    """A time as people say it: 50 µs, 2 ms, 0.1 s, 12 s."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-6:.3g} µs"


def count_label(n: float) -> str:
    """A count as people write it: 500, 3,000, 20k, 1M."""
    if n >= 1e6:
        return f"{n / 1e6:.3g}M"
    if n >= 1e4:
        return f"{n / 1e3:.3g}k"
    return f"{n:,.4g}"


#: Room a tick label takes along its axis, in pixels at the report's 110 dpi: across
#: the x axis its width ("100 ms" and a gap), up the y axis its height.
_LABEL_ROOM = {"x": 58, "y": 18}


def _log_axis(axis, label=seconds_label) -> None:
    """A log axis labelled as people read it (``label``: seconds in s, ms and µs by
    default): the powers of ten, and between them 2× and 5× (and 3×) where the panel
    has room for them, so a range of one or two decades is not left with one label, and
    a narrow panel's labels do not run into each other (matplotlib's own 2×10⁻³, 3×10⁻³
    did)."""
    room = _LABEL_ROOM["x" if axis.axis_name == "x" else "y"]

    def minor(x, _):
        low, high = sorted(axis.get_view_interval())          # at drawing time, the final limits
        if not (low > 0 and x > 0 and high > low):
            return ""
        box = axis.axes.bbox
        per_decade = (box.width if axis.axis_name == "x" else box.height) / math.log10(high / low)
        wanted = (2, 3, 5) if 0.176 * per_decade >= room else (2, 5) if 0.301 * per_decade >= room else ()
        leading = round(x / 10 ** math.floor(math.log10(x) + 1e-9))
        return label(x) if leading in wanted else ""

    axis.set_major_formatter(ticker.FuncFormatter(lambda x, _: label(x) if x > 0 else ""))
    axis.set_minor_formatter(ticker.FuncFormatter(minor))


def error_against_time(results: list[dict], path: Path) -> Path:
    """One panel per scene: RMSE against tracing time (log-log), each sweep in its own
    colour and marker, the Pareto front joined and its points ringed."""
    n = len(results)
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 4.6 * rows), squeeze=False)
    for ax, result in zip(axes.flat, results):
        data = result["rows"]
        for group in COLORS:
            pts = [r for r in data if r["group"] == group]
            if pts:
                ax.scatter([r["seconds"] for r in pts], [max(r["rmse"], 1e-7) for r in pts], s=22,
                           c=COLORS[group], marker=MARKERS[group], alpha=0.8,
                           label="float32 (the rest float64)" if group == "precision" else group)
        front = [data[k] for k in pareto_front([(r["seconds"], r["rmse"]) for r in data], TIE)]
        ax.plot([r["seconds"] for r in front], [max(r["rmse"], 1e-7) for r in front], "-", color="black", lw=1)
        ax.scatter([r["seconds"] for r in front], [max(r["rmse"], 1e-7) for r in front], s=70,
                   facecolors="none", edgecolors="black", label="Pareto front")
        for tag, r in (("live", result["advice"]["live"]), ("final", result["advice"]["final"])):
            # the live setting is among the fastest (the left), the final one the slowest: its
            # label goes to the left of its point, inside the panel
            ax.annotate(f"{tag}: {r['label']}", (r["seconds"], max(r["rmse"], 1e-7)), fontsize=7,
                        xytext=(6, 6) if tag == "live" else (-6, -14), textcoords="offset points",
                        ha="left" if tag == "live" else "right")
        floor = result["reference"].self_check["rmse"] / 2
        ax.axhline(floor, color="grey", ls=":", lw=1, label="the reference's own error (est.)")
        ax.axhline(STEP, color="grey", ls="--", lw=0.8, label="1/255")
        ax.set_xscale("log")
        ax.set_yscale("log")
        _log_axis(ax.xaxis)
        ax.set_xlabel("tracing time per image (median)")
        ax.set_ylabel("RMSE against the reference")
        ax.set_title(f"{result['name']} ({result['width']}×{result['height']})", fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def error_maps(result: dict, path: Path) -> Path:
    """The reference, then each chosen setting's per-pixel error (worst channel, displayed
    values), on one colour scale from 0 to 8/255."""
    maps = result["maps"]
    fig, axes = plt.subplots(1, len(maps) + 1, figsize=(2.9 * (len(maps) + 1) + 0.8, 2.6), squeeze=False,
                             layout="constrained")
    gamma = result["gamma"]
    axes[0, 0].imshow(shown(result["reference"].image, gamma))
    axes[0, 0].set_title("reference", fontsize=8)
    image = None
    for ax, (label, error) in zip(axes[0, 1:], maps.items()):
        image = ax.imshow(error, cmap="magma", vmin=0.0, vmax=8 * STEP)
        share = float((error > STEP).mean())
        ax.set_title(f"{label}\n{share:.0%} of pixels off > 1/255", fontsize=8)
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    if image is not None:
        fig.colorbar(image, ax=list(axes.flat), shrink=0.8, label="|error| (up to 8/255)")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def scaling(measurements: list[dict], path: Path) -> Path:
    """Time against size, log-log, one panel per quantity, with the fitted line."""
    import numpy as np  # noqa: PLC0415
    fig, axes = plt.subplots(1, len(measurements), figsize=(3.6 * len(measurements), 3.4), squeeze=False)
    for ax, m in zip(axes.flat, measurements):
        xs = np.array([p["x"] for p in m["points"]], float)
        ys = np.array([p["timing"].median for p in m["points"]])
        lows = ys - np.array([p["timing"].low for p in m["points"]])
        highs = np.array([p["timing"].high for p in m["points"]]) - ys
        ax.errorbar(xs, ys, yerr=[lows, highs], fmt="o", color="#0072B2", ms=4, capsize=2)
        fit = np.polyfit(np.log(xs), np.log(ys), 1)
        grid = np.geomspace(xs.min(), xs.max(), 50)
        ax.plot(grid, np.exp(np.polyval(fit, np.log(grid))), "--", color="#D55E00",
                label=f"slope {m['slope']:.2f}")
        if m.get("slope_upper") is not None:
            upper = len(xs) // 2
            fit = np.polyfit(np.log(xs[upper:]), np.log(ys[upper:]), 1)
            grid = np.geomspace(xs[upper], xs.max(), 20)
            ax.plot(grid, np.exp(np.polyval(fit, np.log(grid))), ":", color="black",
                    label=f"larger half, slope {m['slope_upper']:.2f}")
        if m.get("pack_slope") is not None:
            packs = np.array([p["pack_seconds"] for p in m["points"]])
            ax.plot(xs, packs, "s", color="#009E73", ms=3, label=f"hierarchy build, slope {m['pack_slope']:.2f}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        _log_axis(ax.yaxis)
        _log_axis(ax.xaxis, count_label)
        ax.set_xlabel(m["kind"])
        ax.set_ylabel("tracing time")
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
