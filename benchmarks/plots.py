"""The report's figures (matplotlib, Agg: no display). Only the benchmark imports this."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from benchmarks.errors import STEP, TIE, pareto_front, shown  # noqa: E402

#: Okabe–Ito, as the viewer's rays (docs: classroom conventions).
COLORS = {"samples": "#0072B2", "depth": "#D55E00", "threshold": "#009E73", "cross": "#CC79A7",
          "precision": "#E69F00"}
MARKERS = {"samples": "o", "depth": "s", "threshold": "^", "cross": "D", "precision": "x"}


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
            ax.annotate(f"{tag}: {r['label']}", (r["seconds"], max(r["rmse"], 1e-7)), fontsize=7,
                        xytext=(6, 6 if tag == "live" else -12), textcoords="offset points")
        floor = result["reference"].self_check["rmse"] / 2
        ax.axhline(floor, color="grey", ls=":", lw=1, label="the reference's own error (est.)")
        ax.axhline(STEP, color="grey", ls="--", lw=0.8, label="1/255")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("tracing time per image (s, median)")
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
        ax.set_xlabel(m["kind"])
        ax.set_ylabel("tracing time (s)")
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
