"""Fuzzing the ``raytree`` command with scenes and command lines of its own.

Seeded hypothesis strategies build valid scenes (every shape, the cylinder and an inline
mesh among them; transforms; materials, checkers; lights) and mutate them: values (huge,
tiny, NaN, infinite, 2^63), types, lengths, nesting, missing and unknown keys; or garble
their text; and build command lines around them (overrides, pixels, output paths, scene
paths that are folders, FIFOs or devices). Each case runs ``raytree`` in this process
(:func:`viewer.cli.main`, the command's own entry point) and must keep the contract:

- exit 0 with a finite image (``render``) or a tree whose JSON has no NaN (``inspect``),
  and on stderr nothing but warnings; an unmutated valid scene must be accepted;
- or exit 2 with exactly one line on stderr that names the scene file (or the option or
  the output path at fault), an earlier output file left as it was;
- never an exception, a numpy RuntimeWarning, or a case longer than ``SECONDS``.

The work limit is scaled down for the run (``limits.MAX_SECONDS``), so that every case the
command accepts traces in milliseconds and the ones it refuses exercise the refusal;
``--force``, which lifts it, is left to tests/test_bad_input.py.

In CI each test runs ``RAYTREE_FUZZ_EXAMPLES`` cases (default 1000, 3000 in all, about
45 s on two cores); a longer run, and another seed:

    RAYTREE_FUZZ_EXAMPLES=20000 RAYTREE_FUZZ_SEED=7 python -m pytest tests/test_fuzz.py -n 0
"""

from __future__ import annotations

import json
import math
import os
import re
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, seed, settings
from hypothesis import strategies as st

import tracer
from tracer import limits

from conftest import run_raytree, strict_json

EXAMPLES = int(os.environ.get("RAYTREE_FUZZ_EXAMPLES", "1000"))
SEED = os.environ.get("RAYTREE_FUZZ_SEED")
#: The most one case may take (the slowest legal case here traces a few hundred rays).
SECONDS = 10.0


def fuzz(test):
    """Seeded: a fixed seed in CI (derandomize), another one by RAYTREE_FUZZ_SEED."""
    test = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=SEED is None,
                    suppress_health_check=list(HealthCheck), print_blob=True)(test)
    return seed(int(SEED))(test) if SEED is not None else test


# ---- valid scenes ------------------------------------------------------------------------

small = st.floats(-3, 3, allow_nan=False, width=32).map(float)
unit_interval = st.floats(0, 1, allow_nan=False, width=32).map(float)
point = st.lists(small, min_size=3, max_size=3)
colour = st.lists(unit_interval, min_size=3, max_size=3)
#: A vector whose y is at least 0.2 (a plane facing up, an axis, a cylinder standing up).
upward = st.tuples(small, st.floats(0.2, 3), small).map(list)


@st.composite
def transforms(draw):
    kind = draw(st.sampled_from(["scale", "rotate", "translate", "all", "matrix"]))
    if kind == "matrix":
        angle = draw(st.floats(0, 2 * math.pi))
        s = draw(st.floats(0.3, 2.0))
        c, n = math.cos(angle) * s, math.sin(angle) * s
        return {"matrix": [[c, -n, 0.0, draw(small)], [n, c, 0.0, draw(small)], [0.0, 0.0, s, draw(small)],
                           [0, 0, 0, 1]]}
    t = {}
    if kind in ("scale", "all"):
        t["scale"] = draw(st.one_of(st.floats(0.3, 2.5), st.lists(st.floats(0.3, 2.5), min_size=3, max_size=3)))
    if kind in ("rotate", "all"):
        axis = draw(upward)
        t["rotate"] = {"axis": axis, "degrees": draw(st.floats(-360, 360))}
    if kind in ("translate", "all"):
        t["translate"] = draw(point)
    return t


@st.composite
def objects(draw, materials):
    shape = draw(st.sampled_from(tracer.loader.shapes.SHAPES))
    z = draw(st.floats(2.0, 6.0))
    centre = [draw(st.floats(-1, 1)), draw(st.floats(-1, 1)), z]
    obj = {"shape": shape}
    if shape == "sphere":
        obj.update(center=centre, radius=draw(st.floats(0.2, 1.5)))
    elif shape == "plane":
        obj.update(point=[0.0, draw(st.floats(-2, 0)), 0.0],
                   normal=draw(upward))
    elif shape == "box":
        size = [draw(st.floats(0.1, 1.5)) for _ in range(3)]
        obj.update(min=[c - s for c, s in zip(centre, size)], max=[c + s for c, s in zip(centre, size)])
    elif shape == "triangle":
        obj["vertices"] = [[c + draw(small) / 3 for c in centre] for _ in range(3)]
    elif shape == "cylinder":
        top = [c + d for c, d in zip(centre, draw(upward))]
        obj.update(base=centre, top=top, radius=draw(st.floats(0.1, 1.0)))
    else:                                           # an inline tetrahedron
        obj.update(vertices=[centre, [centre[0] + 1, centre[1], z], [centre[0], centre[1] + 1, z],
                             [centre[0], centre[1], z + 1]],
                   faces=[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    if materials and draw(st.booleans()):
        obj["material"] = draw(st.sampled_from(sorted(materials)))
    if draw(st.booleans()):
        obj["name"] = draw(st.sampled_from(["ball", "floor", "Obj 1"]))
    if draw(st.integers(0, 3)) == 0:
        obj["transform"] = draw(transforms())
    return obj


@st.composite
def materials(draw):
    m = {}
    for name in draw(st.lists(st.sampled_from(["glass", "mirror", "matte"]), max_size=3, unique=True)):
        kr = draw(st.floats(0, 0.6))
        mat = {"color": draw(colour), "ka": draw(unit_interval) / 4, "kd": draw(unit_interval) / 2,
               "ks": draw(unit_interval) / 4, "shininess": draw(st.floats(0, 200)), "kr": kr,
               "kt": draw(st.floats(0, 1 - kr)), "ior": draw(st.floats(1.0, 2.5))}
        if draw(st.booleans()):
            mat["checker"] = {"color2": draw(colour), "size": draw(st.floats(0.2, 2))}
        m[name] = mat
    return m


@st.composite
def valid_scenes(draw):
    mats = draw(materials())
    scene = {
        "camera": {"vrp": [draw(st.floats(-0.5, 0.5)), draw(st.floats(-0.5, 0.5)), 0.0],
                   "vpn": [draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3)), 1.0],
                   "up": [draw(st.floats(-0.3, 0.3)), 1.0, 0.0],
                   "window": [-1.0, 1.0, -1.0, 1.0], "eye": [0.0, 0.0, -draw(st.floats(1, 3))]},
        "image": {"width": draw(st.integers(2, 4)), "height": draw(st.integers(2, 4))},
        "render": {"max_depth": draw(st.integers(0, 4)), "samples_per_pixel": draw(st.sampled_from([1, 4])),
                   "sampler": draw(st.sampled_from(["grid", "jitter"])), "seed": draw(st.integers(0, 2**63 - 1)),
                   "min_contribution": draw(st.sampled_from([0.0, 0.01, 0.3])),
                   "background": draw(colour), "ambient": draw(colour)},
        "light": [{"position": [draw(small), draw(st.floats(0, 5)), draw(st.floats(-5, 2))],
                   "intensity": draw(colour)} for _ in range(draw(st.integers(0, 2)))],
        "material": mats,
        "object": [draw(objects(mats)) for _ in range(draw(st.integers(1, 3)))],
    }
    if draw(st.booleans()):
        scene["render"]["gamma"] = draw(st.floats(1.0, 2.4))
    if draw(st.booleans()):
        del scene["camera"]["vpn"]
        scene["camera"]["angles"] = [draw(st.floats(0, 30)), draw(st.floats(0, 360))]
    return scene


# ---- mutations -----------------------------------------------------------------------------

EDGE_FLOATS = [1e308, -1e308, 1.7976931348623157e308, 5e-324, -5e-324, 1e15, -1e15, 1.0000001e15, 1e16,
               1e-15, 9e-16, 1e-300, 0.0, -0.0, math.nan, math.inf, -math.inf, 7e299, 2.0, -1.0, 0.5]
EDGE_INTS = [0, 1, -1, 2, 3, 2**31, 2**53 + 1, 2**63 - 1, 2**63, -(2**63), -(2**63) - 1, 2**64, 10**20,
             10**300, limits.MAX_DEPTH, limits.MAX_DEPTH + 1, limits.MAX_SIDE + 1, 4096, 4097]
WORDS = ["sphere", "plane", "box", "triangle", "mesh", "cylinder", "grid", "jitter", "glass", "default",
         "", "nothere.ply", "x" * 300 + ".ply", "/dev/zero", "folder", "fifo", "scene.toml", "é☃"]

text = st.text(st.characters(blacklist_categories=("Cs", "Cc")), max_size=12)


class Deep:
    """``levels`` arrays (or inline tables) around ``leaf``, written straight as TOML text:
    a writer that recursed would fail on 1000 levels before the loader is reached."""

    def __init__(self, leaf, levels: int, table: bool):
        self.leaf, self.levels, self.table = leaf, levels, table

    def toml(self) -> str:
        opening, closing = ("{a = ", "}") if self.table else ("[", "]")
        return opening * self.levels + toml_value(self.leaf) + closing * self.levels


number = st.one_of(st.sampled_from(EDGE_FLOATS), st.sampled_from(EDGE_INTS), st.floats(), st.integers(),
                   st.floats(-1e16, 1e16), st.sampled_from([5, 10, 20, 60, 100, 1000, 16, 64, 256, 1024]))
leaf = st.one_of(number, st.booleans(), st.sampled_from(WORDS), text)
wild = st.one_of(
    leaf,
    st.lists(st.one_of(st.sampled_from(EDGE_FLOATS), st.floats(-10, 10)), max_size=6),
    st.lists(st.lists(st.floats(-5, 5), max_size=4), max_size=4),
    st.dictionaries(st.sampled_from(["a", "axis", "degrees", "color2", "size", "shape"]), leaf, max_size=3),
    st.builds(Deep, leaf, st.sampled_from([2, 8, 31, 33, 40, 1000]), st.booleans()),
)


def paths(x, path=()):
    """Every place in the document (a container's own path included, the root excluded)."""
    if path:
        yield path
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else ()
    for key, value in items:
        yield from paths(value, (*path, key))


#: Settings and coefficients that the limits watch, and values around the limits.
LIMITED = {
    ("image", "width"): [2, 100, 1000, limits.MAX_SIDE, limits.MAX_SIDE + 1, 10**9],
    ("image", "height"): [2, 100, 1000, limits.MAX_SIDE, limits.MAX_SIDE + 1],
    ("render", "max_depth"): [0, 5, 20, 60, 1000, limits.MAX_DEPTH, limits.MAX_DEPTH + 1, 10**7, 2**62],
    ("render", "samples_per_pixel"): [1, 4, 16, 64, 1024, 4096, 4097, 100_000_000, 2**64, 3],
    ("render", "min_contribution"): [0.0, 1e-300, 0.001, 0.5, 1.0, 1e15, 1e16],
    ("render", "seed"): [0, 2**63 - 1, 2**63, -1],
}
COEFFICIENTS = ("ka", "kd", "ks", "kr", "kt", "ior", "shininess")
COEFFICIENT_VALUES = [0.0, 0.5, 1.0, 1.5, 2.0, 10.0, 1e15, 1e16, 1e-15, 1e-16, 7e299]


def mutate(doc: dict, draw) -> dict:
    if draw(st.integers(0, 3)) == 0:              # a setting or a coefficient near its limit
        if doc.get("material") and isinstance(doc["material"], dict) and draw(st.booleans()):
            table = doc["material"][draw(st.sampled_from(sorted(doc["material"])))]
            if isinstance(table, dict):
                table[draw(st.sampled_from(COEFFICIENTS))] = draw(st.sampled_from(COEFFICIENT_VALUES))
            return doc
        (table, key), values = draw(st.sampled_from(sorted(LIMITED.items())))
        if isinstance(doc.get(table), dict):
            doc[table][key] = draw(st.sampled_from(values))
        return doc
    places = list(paths(doc))
    path = draw(st.sampled_from(places))
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown", "wrap", "length"]))
    old = parent[key]
    if op == "replace":
        is_number = isinstance(old, (int, float)) and not isinstance(old, bool)
        parent[key] = draw(number if is_number and draw(st.booleans()) else wild)
    elif op == "delete":
        del parent[key]
    elif op == "unknown" and isinstance(parent, dict):
        parent[draw(st.one_of(text, st.sampled_from(["radius", "colour", "vnp", "lights", "shape"])))] = draw(wild)
    elif op == "wrap":
        parent[key] = draw(st.sampled_from([[parent[key]], {"value": parent[key]}]))
    elif op == "length" and isinstance(parent[key], list):
        value = parent[key]
        parent[key] = draw(st.sampled_from([value[:-1], value + value[-1:], value * 2, []])) if value else [0.0]
    return doc


# ---- TOML ------------------------------------------------------------------------------


def toml_value(x) -> str:
    if isinstance(x, Deep):
        return x.toml()
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf") if math.isinf(x) else repr(x)
    if isinstance(x, str):
        return json.dumps(x, ensure_ascii=False)
    if isinstance(x, list):
        return "[" + ", ".join(toml_value(v) for v in x) + "]"
    return "{" + ", ".join(f"{json.dumps(str(k), ensure_ascii=False)} = {toml_value(v)}" for k, v in x.items()) + "}"


def toml(doc: dict) -> str:
    """The document as TOML: [tables] and [[arrays of tables]] where they are tables, inline otherwise."""
    lines = []
    for key, value in doc.items():
        name = json.dumps(str(key), ensure_ascii=False)
        if isinstance(value, dict):
            lines.append(f"[{name}]")
            lines += [f"{json.dumps(str(k), ensure_ascii=False)} = {toml_value(v)}" for k, v in value.items()]
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for table in value:
                lines.append(f"[[{name}]]")
                lines += [f"{json.dumps(str(k), ensure_ascii=False)} = {toml_value(v)}" for k, v in table.items()]
        else:
            lines.insert(0, f"{name} = {toml_value(value)}")           # before any [table]
    return "\n".join(lines) + "\n"


# ---- running a case -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A folder with the special paths a scene or an output may name; the kernels compiled."""
    root = tmp_path_factory.mktemp("fuzz")
    (root / "folder").mkdir()
    (root / "folder.png").mkdir()
    os.mkfifo(root / "fifo")
    with open(root / "big.toml", "wb") as f:
        f.truncate(limits.MAX_SCENE_BYTES + 1)
    (root / "out").mkdir()
    scene = tracer.parse_scene({"image": {"width": 2, "height": 2}}, "warm-up")
    tracer.render(scene)
    tracer.trace_pixel(scene, 0, 0)
    return root


@pytest.fixture(autouse=True)
def small_work_limit(monkeypatch):
    """Every accepted case traces at most ~2e5 ray-object tests; warnings start at 1e4."""
    monkeypatch.setattr(limits, "MAX_SECONDS", 2e5 / limits.TESTS_PER_SECOND)
    monkeypatch.setattr(limits, "WARN_SECONDS", 1e4 / limits.TESTS_PER_SECOND)


EARLIER = b"an earlier output"


def check(argv: list, scene: Path | None, output: Path | None, out_dir: Path, must_accept: bool = False) -> int:
    """Run ``raytree ARGV`` and check the contract; returns the exit status. An output in
    ``out_dir`` is given earlier content first, which a refusal must leave."""
    keep = output is not None and output.parent == out_dir and len(output.name) < 200
    if keep:
        output.write_bytes(EARLIER)
    start = time.perf_counter()
    status, out, err = run_raytree(argv, 3 * SECONDS)
    seconds = time.perf_counter() - start
    event(f"{argv[0]}: exit {status}")                 # --hypothesis-show-statistics shows the mix
    if status == 2:
        event("refused: " + re.sub(r"\d+|'[^']*'|\[[^]]*\]|/\S*|got .*", "_", err.strip())[:90])
    assert seconds < SECONDS, f"{argv} took {seconds:.1f} s"
    assert "Traceback" not in err and "not finite" not in err, err    # the last guard must never trip
    lines = err.splitlines()
    if status == 2:
        assert len(lines) == 1 and lines[0].startswith("raytree"), f"{argv}: {err!r}"
        names = [f"raytree {argv[0]}: ", "raytree: unknown command"]
        names += [str(scene)] if scene is not None else [str(tracer.DEFAULT_SCENE)]
        names += [str(output)[:30]] if output is not None else []
        assert any(n in lines[0] for n in names), f"{argv}: the refusal names no file: {lines[0]}"
        assert not must_accept, f"a valid scene was refused: {lines[0]}"
        if keep:
            assert output.read_bytes() == EARLIER, "a refusal touched the earlier output"
    else:
        assert status == 0, f"{argv}: exit {status}: {err}"
        assert all(line.startswith(("raytree: warning: ", "{\"rays\"")) for line in lines), err
        if argv[0] == "render":
            if output.suffix.lower() == ".npy":
                image = np.load(output)
            else:
                from PIL import Image
                image = np.asarray(Image.open(output))
            assert image.ndim == 3 and image.shape[2] == 3 and np.isfinite(image).all()
        elif "--json" in argv:
            assert all(math.isfinite(c) for c in strict_json(out)["color"])
        else:
            assert out.startswith("pixel (") and not re.search(r"\b(nan|inf)\b", out), out[:300]
    assert not [p for p in out_dir.iterdir() if p.name.startswith(".raytree-")], "a temporary file was left"
    return status


def clean(folder: Path) -> None:
    for p in folder.iterdir():
        if p.is_file():
            p.unlink()


def command(draw, place: Path, scene: Path) -> tuple[list, Path | None]:
    """A command line on ``scene``: mostly plain, sometimes with overrides or odd values."""
    out = place / "out"
    name = draw(st.sampled_from(["image.png", "image.npy", "image.NPY", "image.PNG"]))
    argv, output = ["render", scene, "-o", out / name], out / name
    if draw(st.booleans()):
        argv = ["inspect", scene, "--pixel", draw(st.integers(0, 3)), draw(st.integers(0, 3))]
        output = None
        if draw(st.booleans()):
            argv.append("--json")
    return argv, output


# ---- the fuzzing tests ---------------------------------------------------------------------


@fuzz
@given(st.data())
def test_mutated_scenes_keep_the_contract(place, data):
    """Valid scenes, 0–3 mutations each; an unmutated one must be accepted."""
    clean(place / "out")
    doc = data.draw(valid_scenes())
    mutations = data.draw(st.integers(0, 3))
    for _ in range(mutations):
        if not doc:
            break
        doc = mutate(doc, data.draw)
    scene = place / "scene.toml"
    scene.write_text(toml(doc), encoding="utf-8")
    argv, output = command(data.draw, place, scene)
    check(argv, scene, output, place / "out", must_accept=mutations == 0 and "--pixel" not in argv)


@fuzz
@given(st.data())
def test_garbled_scene_text_keeps_the_contract(place, data):
    """The text of a valid scene cut, spliced or sprinkled with bytes: TOML errors, bad UTF-8."""
    clean(place / "out")
    raw = toml(data.draw(valid_scenes())).encode()
    for _ in range(data.draw(st.integers(1, 3))):
        at = data.draw(st.integers(0, len(raw)))
        op = data.draw(st.sampled_from(["cut", "insert", "splice"]))
        if op == "cut":
            raw = raw[:at] + raw[at + data.draw(st.integers(1, 20)):]
        elif op == "insert":
            raw = raw[:at] + data.draw(st.sampled_from(
                [b"[", b"]", b"{", b"}", b"=", b'"', b"\n", b"#", b"\xff", b"\x00", b",", b"[[object]]\n",
                 b"e308", b"99999999999999999999", b"nan", b"inf", b"'''"])) + raw[at:]
        else:
            raw = raw[:at] + data.draw(st.binary(max_size=8)) + raw[at:]
    scene = place / "scene.toml"
    scene.write_bytes(raw)
    argv, output = command(data.draw, place, scene)
    check(argv, scene, output, place / "out")


OVERRIDE_VALUES = st.one_of(
    st.integers(-3, 5).map(str), st.sampled_from(
        ["0", "1", "2", "4", "9", "16", "-1", "4096", "4097", "16384", "16385", "20000", "20001",
         "99999999999999999999", "9223372036854775808", "1e400", "nan", "inf", "-inf", "0.5", "1e-300",
         "abc", "", "3.0", "0x10", " 2"]))


@fuzz
@given(st.data())
def test_wild_command_lines_keep_the_contract(place, data):
    """A valid scene (or the built-in one) and command lines around it: overrides of any value,
    pixels inside and out, outputs that are folders, /proc, too long or of the wrong kind,
    scenes that are folders, FIFOs, devices, missing or too big."""
    clean(place / "out")
    scene = place / "scene.toml"
    scene.write_text(toml(data.draw(valid_scenes())), encoding="utf-8")
    scene = data.draw(st.sampled_from([scene] * 6 + [
        None, place / "folder", place / "fifo", Path("/dev/zero"), Path("/dev/null"), place / "missing.toml",
        place / "big.toml", place / ("s" * 300 + ".toml")]))
    command_name = data.draw(st.sampled_from(["render", "inspect"]))
    argv = [command_name] + ([scene] if scene is not None else [])
    output = None
    if command_name == "render":
        output = data.draw(st.sampled_from([
            place / "out" / "a.png", place / "out" / "a.npy", place / "out" / "A.NPY", place / "out" / "a.jpg",
            place / "folder", place / "folder.png", place / "missing" / "a.png", Path("/proc/raytree.png"),
            Path("/sys/raytree.png"), place / "out" / ("o" * 300 + ".png"), place / "out" / "a.png.npy"]))
        if data.draw(st.sampled_from([True] * 9 + [False])):
            argv += ["-o", output]
        if data.draw(st.booleans()):
            argv.append("--stats")
    else:
        if data.draw(st.sampled_from([True] * 9 + [False])):
            argv += ["--pixel", data.draw(st.sampled_from(["0", "1", "3", "-1", "99999999999999999999", "x"])),
                     data.draw(st.sampled_from(["0", "1", "2", "-5"]))]
        if data.draw(st.booleans()):
            argv.append("--json")
    for option in data.draw(st.lists(st.sampled_from(
            ["--width", "--height", "--spp", "--depth", "--min-contribution", "--bogus"]), max_size=3, unique=True)):
        argv += [option, data.draw(OVERRIDE_VALUES)]
    argv = [a if isinstance(a, str) else str(a) for a in argv]
    if scene is None and "--width" not in argv:                     # the built-in scene, a little smaller
        argv += ["--width", "8", "--height", "6"]
    status = check(argv, scene, output, place / "out")
    if scene == place / "fifo":
        assert status == 2
