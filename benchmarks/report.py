"""The report: Markdown tables and the plots of :mod:`benchmarks.plots`, from run()'s results."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks import plots
from benchmarks.peers import PROBE_RENDERS, PROBE_SIZE, WAKE_SECONDS


def _s(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def _t(timing) -> str:
    """median (min–max) of a Timing."""
    return f"{_s(timing.median)} ({_s(timing.low)}–{_s(timing.high)})"


def _table(header: list[str], rows: list[list]) -> list[str]:
    return (["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
            + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows])


def _setting(row: dict) -> str:
    return row["label"]


def _stretches(r: dict) -> tuple:
    return (("the headline", r["headline_load"]), *((s["name"], s["load"]) for s in r["sweeps"]),
            ("precision", r["precision_load"]), ("casting", r["casting_load"]), ("scaling", r["scaling_load"]))


def _probes(r: dict) -> list[float]:
    """Every speed probe of the run (machine.LoadMeter), in seconds."""
    return [t for _, l in (*_stretches(r), ("the run", r["load"])) if l.probe for t in l.probe]


def fastest_probe(r: dict) -> float | None:
    """The fastest speed probe of the run, or None if none was timed."""
    return min(_probes(r), default=None)


def headline_slowed(r: dict) -> str:
    """' — the machine ran N× slower …' where the headline's speed probe says so, else ''."""
    best = fastest_probe(r)
    ratio = r["headline_load"].slowed(best) if best else None
    if not ratio:
        return ""
    slow = max(r["headline_load"].probe)
    return (f" — **the machine ran slower while it was measured** (the headline's speed probe took "
            f"{slow * 1e3:.1f} ms, {ratio:.2f}× the run's fastest, {best * 1e3:.1f} ms): rerun for figures to compare")


def machine_section(r: dict) -> list[str]:
    m, load = r["machine"], r["load"]
    lines = ["## Machine and load", "",
             f"{m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable), numba {m['numba']} with "
             f"{m['numba_threads']} threads, numpy {m['numpy']}, Python {m['python']}; {m['platform']}.", "",
             f"Over the whole run ({r['seconds']:.0f} s): {load.summary()}.", ""]
    stretches = _stretches(r)
    busy = [name for name, l in stretches if l.busy]
    if load.busy or busy:
        lines += [f"> **Warning: other work was running** during {', '.join(busy) or 'the run'}. "
                  "Absolute times here are slower and noisier than on an idle machine; the ratios to the "
                  "numpy peer, measured alternately in the same run, carry the headline.", ""]
    best = fastest_probe(r)
    if best is not None:
        slowed = [(name, l.slowed(best)) for name, l in stretches if l.slowed(best)]
        lines += [f"Speed probe (the default scene at {PROBE_SIZE[0]}×{PROBE_SIZE[1]}, the fastest of {PROBE_RENDERS} "
                  f"renders, timed before and after each stretch): fastest {best * 1e3:.2f} ms, slowest "
                  f"{max(_probes(r)) * 1e3:.2f} ms in this run.", ""]
        if slowed:
            lines += ["> **Warning: the machine ran slower** during "
                      + ", ".join(f"{name} (the probe took {ratio:.2f}× its fastest)" for name, ratio in slowed)
                      + ", with no other process to show for it (a virtual machine's host can do this). Those "
                      "times are low against the rest of the run and against other runs; the ratios to the numpy "
                      "peer, measured alternately, less so. Rerun for figures to compare.", ""]
    p = r["parallel"]
    n = p["threads"]
    lines += [f"Parallel check (headline image): {n} threads trace it {p['speedup']:.2f}× as fast as 1 "
              f"(ideal {n}×); the smallest call that uses them all ({p.get('launch_pixels', 1):,} pixels) takes "
              f"{p['launch_ms']:.2f} ms with {n} threads and {p[1]['launch'].median * 1e3:.2f} ms with 1 (a call "
              "that waits milliseconds waits for a busy core).", ""]
    c = r["compile"]
    rows = []
    if c["cold"]:
        rows.append(["empty cache (compiles)", _s(c["cold"]["import_s"]), _s(c["cold"]["load_s"]),
                     _s(c["cold"]["first_render_s"])])
    rows.append(["cache filled (loads)", _s(c["cached"]["import_s"]), _s(c["cached"]["load_s"]),
                 _s(c["cached"]["first_render_s"])])
    lines += ["Start-up, in a fresh interpreter each (not in any tracing time below):", "",
              *_table(["numba cache", "import tracer", "load the default scene", "first 4×3 render"], rows), ""]
    return lines


def headline_section(r: dict) -> list[str]:
    h, cfg = r["headline"], r["config"]
    w, ht = cfg.headline
    k, p = h["kernel"], h["peer"]
    rows = [["numba kernel (`tracer.render`)", _t(k), f"{h['rays'] / k.median / 1e6:.1f}",
             f"**{h['ratio']:.1f}×** ({h['ratio_low']:.1f}–{h['ratio_high']:.1f}× per pair)", _s(h["warm"]["kernel"])],
            ["numpy wavefront peer", _t(p), f"{h['peer_rays'] / p.median / 1e6:.2f}", "1×", _s(h["warm"]["peer"])]]
    return ["## Headline", "",
            f"Whitted scene, {w}×{ht}, 1 sample, max_depth 5, float64, {h['rays']:,} rays per image; "
            f"{len(k.runs)} alternating runs each after one warm-up, the kernel's threads kept busy "
            f"{WAKE_SECONDS * 1e3:.0f} ms on a small image before each of its runs (on a virtual machine an idle "
            "core can come back late); whole `render` calls (the kernel's "
            f"tracing alone: {_s(h['trace_only'].median)}). Load: {r['headline_load'].summary()}"
            f"{headline_slowed(r)}.", "",
            *_table(["implementation", "median (min–max)", "Mrays/s", "speed-up", "warm-up"], rows), "",
            f"Images agree to {h['max_abs_diff']:.1e} (largest difference); rays per image "
            f"{'identical' if h['rays'] == h['peer_rays'] else 'DIFFER: ' + str(h['peer_rays'])}.", ""]


def advice_line(s: dict) -> str:
    a = s["advice"]
    live, final = a["live"], a["final"]
    at_640 = live["seconds_640x480"]
    live_why = ("the most accurate whose pass would take ≤ 150 ms at 640×480, from its rays at the "
                f"scene's best measured rate, {s['rate'] / 1e6:.1f} Mrays/s" if a["live_fits"]
                else "none would take ≤ 150 ms at 640×480: the fastest")
    final_why = ("the fastest with ≤ 1% of pixels off by more than 1/255" if a["final_meets"]
                 else "none has ≤ 1% of pixels off by more than 1/255: the fastest within 1.25× of the "
                      "smallest RMSE measured")
    return (f"**{s['name']}**: live, **{live['label']}** (≈{_s(at_640)} at 640×480, RMSE {live['rmse']:.4f}; "
            f"{live_why}); final picture, **{final['label']}** ({_s(final['seconds'])}, "
            f"{final['share_off']:.1%} of pixels off; {final_why}).")


def sweep_section(r: dict, out: Path) -> list[str]:
    cfg = r["config"]
    lines = ["## Speed against error", "",
             "Each setting's image against a converged reference of the same scene and size: many jittered "
             "samples (another seed than any swept setting), the depth past which the image stops changing "
             "(the first D of 16, 32, … whose 1-sample image is within 1/4 of an 8-bit step of the one at 2D, "
             "or whose weights bound what lies deeper below that), no threshold. Errors are on displayed values (clamped to [0, 1], the scene's gamma): RMSE over all "
             "channels, the largest error, and the share of pixels whose worst channel is off by more than "
             "1/255. Times are the kernel's tracing only, medians of at least "
             f"{cfg.repeats} runs interleaved over the settings (more for short ones). On a busy machine the "
             "short times scatter most: a kernel thread that waits for a core waits a scheduler slice, several "
             "milliseconds (the spread column, and the parallel check above). A setting's pass at the viewer's 640×480 is estimated from its rays per "
             f"pixel at the scene's best measured rate. Sweeps: samples ({', '.join(map(str, cfg.spps))}; "
             f"grid and jitter) at the scene's depth; max_depth {min(cfg.depths)}..{max(cfg.depths)} at 1 sample; "
             f"min_contribution {', '.join(f'{c:g}' for c in cfg.thresholds)} at depth {max(cfg.depths)}"
             + ("; and samples × depth × threshold crossed" if cfg.cross else "") + ".", "",
             "### What to use", "",
             "In the model's float64 (the float32 build is weighed in its own section below):", "",
             *[f"- {advice_line(s)}" for s in r["sweeps"]], "",
             f"![error against time]({plots.error_against_time(r['sweeps'], out / 'error_vs_time.png').name})", ""]
    for s in r["sweeps"]:
        ref = s["reference"]
        bound = "∞ (kr + kt = 1 somewhere)" if ref.bound == float("inf") else f"{ref.bound:.1e}"
        lines += [f"### {s['name']} — `{s['file']}` at {s['width']}×{s['height']}", "",
                  f"Reference: {ref.setting.label} ({ref.rays:,} rays, {_s(ref.seconds)}); "
                  + (f"its 1-sample image changes by {ref.depth_change:.1e} at most from max_depth "
                     f"{ref.setting.max_depth} to twice that (the weights' bound on what lies deeper: {bound}); "
                     if ref.depth_change is not None else
                     f"what rays deeper than max_depth {ref.setting.max_depth} could add is at most {bound} "
                     "(the weights' bound), so no deeper image was traced; ")
                  + f"the same with a quarter of its samples is RMSE "
                  f"{ref.self_check['rmse']:.4f} from it ({ref.self_check['share_off']:.1%} of pixels off), so the "
                  f"reference's own error is about a third to a half of that (≈{ref.self_check['rmse'] / 2:.4f}, "
                  "the dotted line of the plot): errors near it are the reference's noise, not the setting's. "
                  f"Packing (the mesh's hierarchy included): {_s(s['pack_seconds'])}. Load: {s['load'].summary()}.", ""]
        rows = [[_setting(x), f"{_s(x['seconds'])} ±{x['spread'] / 2:.0%}", f"{x['rays']:,}", f"{x['mrays_per_s']:.1f}",
                 f"{x['rmse']:.4f}", f"{x['max_abs']:.3f}", f"{x['share_off']:.1%}"]
                for x in sorted((x for x in s["rows"] if x["pareto"]), key=lambda x: x["seconds"])]
        lines += ["The Pareto front (no other setting is both faster and more accurate); every setting is in "
                  "`sweep.csv`:", "",
                  *_table(["setting", "time ±half-spread", "rays", "Mrays/s", "RMSE", "max abs", "off > 1/255"], rows),
                  "", *_axis_lines(s), ""]
        if s["maps"]:
            name = f"error_maps_{s['file'].removesuffix('.toml')}.png"
            lines += [f"![per-pixel error, {s['name']}]({plots.error_maps(s, out / name).name})", ""]
    return lines


def _axis_lines(s: dict) -> list[str]:
    """One line per sweep: how the error and the time move along it."""
    out = []
    for group, what in (("samples", "samples"), ("depth", "max_depth"), ("threshold", "min_contribution")):
        rows = [x for x in s["rows"] if x["group"] == group]
        if rows:
            out.append(f"- {what}: " + "; ".join(f"{x['label']} {_s(x['seconds'])} RMSE {x['rmse']:.4f}"
                                                  for x in rows))
    return out


def casting_section(r: dict) -> list[str]:
    lines = ["## Ray casting against Embree and Mitsuba 3", "",
             "Embree and Mitsuba do not implement this shading model, so only casting is compared: the same "
             "primary rays (1 per pixel) on the same geometry, no lights, no secondary rays; the kernel still "
             "adds an ambient term per hit. Embree and Mitsuba work in float32, the kernel in float64. "
             f"Medians of {r['config'].repeats} runs after warm-up (Mitsuba's JIT compiles on its first calls). "
             f"Load: {r['casting_load'].summary()}.", ""]
    rows = []
    for x in r["casting"]:
        if "skipped" in x:
            rows.append([x["case"], x["peer"], "—", "—", "—", "—", f"skipped: {x['skipped']}"])
        else:
            rows.append([x["case"], x["peer"], x["threads"], _t(x["timing"]), f"{x['mrays_per_s']:.1f}",
                         f"{x['vs_kernel']:.2f}×", f"{x['agree']:.2%} of hits/misses as the kernel's"])
    return lines + _table(["geometry", "caster", "threads", "median (min–max)", "Mrays/s", "speed vs kernel",
                           "notes"], rows) + [""]


def scaling_section(r: dict, out: Path) -> list[str]:
    rows = []
    for m in r["scaling"]:
        pts = m["points"]
        rows.append([m["kind"], f"{pts[0]['x']:,}..{pts[-1]['x']:,}",
                     ", ".join(_s(p["timing"].median) for p in pts), f"{m['slope']:.2f}",
                     f"{m['slope_upper']:.2f}" if m["slope_upper"] is not None else "—",
                     f"build {m['pack_slope']:.2f} ({_s(pts[-1]['pack_seconds'])} at the largest)"
                     if m.get("pack_slope") is not None else ""])
    name = plots.scaling(r["scaling"], out / "scaling.png").name
    cfg = r["config"]
    return ["## Scaling", "",
            f"Tracing time (median of {cfg.repeats} or more) against each quantity, the rest fixed: the Whitted scene's "
            f"width (4:3); seeded clouds of spheres, a generated torus mesh and the Whitted scene with its light "
            f"split into n, each at {cfg.scaling_width}×{cfg.scaling_height}, 1 sample. The slope of log time "
            "against log size: 1 is linear, 0 flat; over all points and over the larger half (where fixed "
            f"costs matter least). Load: {r['scaling_load'].summary()}.", "",
            *_table(["quantity", "range", "times", "slope", "slope, larger half", "notes"], rows), "",
            f"![scaling]({name})", ""]


def precision_section(r: dict) -> list[str]:
    p, cfg = r["precision"], r["config"]
    if p is None:
        return ["## Precision: float32 against float64", "",
                "Not measured in this run (`--quick`: the float32 build's first compile alone takes about 30 s); "
                "`raytree bench` measures it.", ""]
    h = p["headline"]
    t64, t32 = h["times"]["float64"], h["times"]["float32"]
    w, ht = cfg.headline
    e = h["error"]
    lines = ["## Precision: float32 against float64", "",
             "The float32 build of the kernel (`tracer.float32`: the same source with every float made float32, "
             "the self-intersection offset scaled to float32's rounding, 1e-5 instead of 1e-11) against the "
             f"model's float64. Load: {r['precision_load'].summary()}.", "",
             f"Headline image ({w}×{ht}, 1 sample, depth 5), {len(t64.runs)} alternating runs each: float64 "
             f"{_t(t64)}, float32 {_t(t32)}: float32 is **{h['speedup']:.2f}×** as fast "
             f"({h['low']:.2f}–{h['high']:.2f}× per pair). Its image against float64's: RMSE {e['rmse']:.4f}, "
             f"largest error {e['max_abs']:.3f}, {e['share_off']:.2%} of pixels off by more than 1/255; rays "
             f"{h['rays']['float32']:,} against {h['rays']['float64']:,}.", ""]
    rows = []
    for s in r["sweeps"]:
        by_setting = {(x["spp"], x["sampler"], x["max_depth"], x["min_contribution"], x["precision"]): x
                      for x in s["rows"]}
        for x in (x for x in s["rows"] if x["precision"] == "float32"):
            d = by_setting.get((x["spp"], x["sampler"], x["max_depth"], x["min_contribution"], "float64"))
            if d is not None:
                rows.append([s["name"], d["label"], _s(d["seconds"]), _s(x["seconds"]),
                             f"{d['seconds'] / x['seconds']:.2f}×", f"{d['rmse']:.4f} / {x['rmse']:.4f}",
                             f"{d['share_off']:.1%} / {x['share_off']:.1%}"])
    if rows:
        lines += ["The same settings of each swept scene in both, against the same converged reference "
                  "(float32's rows are in the plot and in `sweep.csv` too):", "",
                  *_table(["scene", "setting", "float64", "float32", "float32 speed-up", "RMSE 64 / 32",
                           "off > 1/255, 64 / 32"], rows), ""]
    cases = [[x["case"], x["what"], f"{x['rmse']:.4f}", f"{x['max_abs']:.3f}", f"{x['share_off']:.2%}",
              "same" if x["rays64"] == x["rays32"] else f"{x['rays32'] - x['rays64']:+,}"]
             for x in p["hard_cases"]]
    lines += ["The hard cases (docs/hard-cases.md), each float32 image against its float64 one, which the "
              "test suite holds to the exact answers:", "",
              *_table(["case", "what", "RMSE", "max abs", "off > 1/255", "rays, 32 vs 64"], cases), "",
              "float64 stays the default: " + _precision_verdict(h, p["hard_cases"]), ""]
    return lines


def _precision_verdict(h: dict, cases: list[dict]) -> str:
    """One line from the figures: what float32 buys here, and where it breaks."""
    worst = max(cases, key=lambda x: x["share_off"])
    gain = (f"float32 bought {h['speedup']:.2f}× on the headline image" if h["speedup"] >= 1.05
            else f"float32 bought no speed on the headline image ({h['speedup']:.2f}×: most of the kernel is "
                 "scalar, where float and double arithmetic cost the same on this CPU; only its batches' sphere "
                 "and box tests run on several rays at once)")
    spacing = float(np.spacing(np.float32(1e4)))
    return (f"{gain}, and its worst hard case, {worst['case']}, has {worst['share_off']:.0%} of pixels off by "
            f"more than 1/255 (float32 holds a coordinate near 10,000 to {spacing:.1g}).")


def not_measured() -> list[str]:
    return ["## Not in this report", "",
            "- The viewer's live side (a plot of the image's change per pass): not part of `raytree bench`.", ""]


def default_advice(r: dict) -> str:
    """The one line for the default scene (the first one swept)."""
    s = r["sweeps"][0]
    a = s["advice"]
    return (f"For the default scene, use **{a['live']['label']}** live and **{a['final']['label']}** for a "
            f"final picture (measured in this run: see What to use).")


def write(r: dict, out: Path) -> str:
    cfg = r["config"]
    head = r["headline"]
    lines = [f"# raytree bench ({cfg.name}), {r['date']}", "",
             f"`raytree bench{' --quick' if cfg.name == 'quick' else ''}`: {r['seconds']:.0f} s. "
             f"Headline: the kernel traced **{head['rays'] / head['kernel'].median / 1e6:.1f} Mrays/s**, "
             f"**{head['ratio']:.1f}×** the numpy peer in the same run, on {r['machine']['cpu']} "
             f"({r['machine']['cores_usable']} cores) with {r['load'].summary()}"
             + (" — **other work was running**" if r["load"].busy else "") + headline_slowed(r) + ". "
             + default_advice(r), "",
             *machine_section(r), *headline_section(r), *sweep_section(r, out), *precision_section(r),
             *casting_section(r),
             *scaling_section(r, out), *not_measured()]
    text = "\n".join(lines)
    (out / "report.md").write_text(text, encoding="utf-8")
    return text


def summary(r: dict) -> str:
    """What the command prints: the headline, the advice and the peers, as Markdown."""
    return "\n".join([*headline_section(r), "### What to use", "", default_advice(r), "",
                      *[f"- {advice_line(s)}" for s in r["sweeps"]],
                      "", *casting_section(r), f"Machine: {r['machine']['cpu']}, {r['load'].summary()}"
                      + ("; **other work was running**" if r["load"].busy else "") + "."])
