"""The speed targets, every row against its target, side by side with LaPy in one run.

``python -m experiments.bench.scorecard [--reps 3] [--out DIR]`` (also
``python -m experiments.bench --only scorecard`` and the first part of ``make bench``) writes
``scorecard.json`` and ``scorecard.md``. Trivial P1, k = 50, one BLAS thread; every run is a
fresh process (:mod:`experiments.bench.worker`, or the command line itself) reading an OFF
file, LaPy 1.7 (CHOLMOD) alternating with bundledna, medians of ``--reps``:

- whole process on the Fibonacci sphere (100k), the icosphere (level 7, 164k: eigenvalues in
  clusters of 2l + 1) and the kitten of ``data/meshes`` subdivided twice (160k) and three times
  (640k, also peak memory): at most 0.5 of LaPy's time, at most 1.2 of its memory at 640k;
- the kitten (10k) read, prepared and solved again and again in one process, as ``index``
  pays per shape: at most 0.6 (median over all shapes);
- the whole ``bundledna spectrum --bundles trivial`` process at 10k (the kitten and the
  level-5 icosphere) against LaPy's script: at most 1.0;
- all 16 bundles of the 89k genus-2 mesh on all cores against one LaPy run: at most 2.5;
- ``load_mesh`` (read and validate) of the 100k sphere's OFF in one process against LaPy's
  ``TriaMesh.read_off``: at most 1.0;
- every whole-process row once more on bundledna's ARPACK path (solve counts are
  deterministic, one run): block solves at most ARPACK's.

Each row keeps the per-phase breakdown of :mod:`experiments.bench.targets`.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.sphere import fibonacci_sphere, sphere
from experiments.bench.figures import scorecard_markdown
from experiments.bench.runner import K, add_reps, alternate, part_main, run_command, run_task
from experiments.bench.targets import all_bundles_tasks, run_phases, write_off
from experiments.data import MESHES

# row kind -> (quantity, target)
TARGETS = {
    "large": ("time", 0.5),
    "memory": ("peak memory", 1.2),
    "per shape": ("time per shape", 0.6),
    "command": ("whole process", 1.0),
    "bundles": ("time, 16 bundles vs one LaPy run", 2.5),
    "load": ("load_mesh vs read_off", 1.0),
}


def scorecard_meshes(folder: Path) -> dict[str, str]:
    """The rows' meshes as OFF files in ``folder`` (written once, then reused)."""
    import igl

    kitten = read_mesh(MESHES / "kitten.off")
    eight = read_mesh(MESHES / "eight.off")
    makers = {
        "Fibonacci sphere 100k": lambda: fibonacci_sphere(100_000),
        "icosphere 164k": lambda: sphere(7),
        "kitten x2 160k": lambda: igl.upsample(*kitten, 2),
        "kitten x3 640k": lambda: igl.upsample(*kitten, 3),
        "icosphere 10k": lambda: sphere(5),
        "genus-2 89k": lambda: igl.upsample(*eight, 2),
    }
    out = {"kitten 10k": str(MESHES / "kitten.off")}
    for name, make in makers.items():
        path = folder / (name.replace(" ", "_").lower() + ".off")
        if not path.exists():
            write_off(path, *make())
        out[name] = str(path)
    return out


def _ok(rows: list[dict]) -> list[dict]:
    return [r for r in rows if "error" not in r]


def _ratio(ours: float | None, theirs: float | None) -> float | None:
    return ours / theirs if ours and theirs else None


def _row(kind: str, value: float | None, ours, lapy, **extra) -> dict:
    quantity, target = TARGETS[kind]
    met = None if value is None else bool(value <= target)
    return {"kind": kind, "quantity": quantity, "bundledna": ours, "lapy": lapy,
            "ratio": value, "target": target, "met": met, **extra}  # fmt: skip


def _whole_process(mesh: str, reps: int, memory: bool) -> tuple[list[dict], dict]:
    """Rows of one mesh: time (and memory) against LaPy, solves against the ARPACK path."""
    base = {"mesh": mesh, "k": K, "read": True}
    rows = alternate(
        {"lapy": {"tool": "lapy", **base}, "bundledna": {"tool": "bundledna", **base}}, reps
    )
    arpack = alternate({"arpack": {"tool": "bundledna", "method": "arpack", **base}}, 1)
    phases = {
        "lapy": run_phases(rows["lapy"]),
        "bundledna": run_phases(rows["bundledna"]),
        "bundledna arpack": run_phases(arpack["arpack"]),
    }
    ours, theirs = phases["bundledna"], phases["lapy"]
    solves = {
        "solves": ours["solves_count"],
        "arpack_solves": phases["bundledna arpack"]["solves_count"],
    }
    out = [_row("large", _ratio(ours["wall"], theirs["wall"]), ours["wall"], theirs["wall"],
                **solves)]  # fmt: skip
    if memory:
        mem = _ratio(ours["rss_mib"], theirs["rss_mib"])
        out.append(_row("memory", mem, ours["rss_mib"], theirs["rss_mib"]))
    return out, phases


def _per_shape(mesh: str, reps: int) -> dict:
    base = {"tool": "per_shape", "mesh": mesh, "k": K, "reps": 5}
    rows = alternate({side: {**base, "side": side} for side in ("lapy", "bundledna")}, reps)
    per = {side: [t for r in _ok(x) for t in r["per_shape"]] for side, x in rows.items()}
    if not (per["lapy"] and per["bundledna"]):
        return _row("per shape", None, None, None)
    ours, theirs = float(np.median(per["bundledna"])), float(np.median(per["lapy"]))
    return _row("per shape", _ratio(ours, theirs), ours, theirs, shapes=len(per["bundledna"]))


def _command(mesh: str, reps: int, folder: Path) -> dict:
    """``bundledna spectrum`` as a user runs it against LaPy's script, whole processes."""
    cli = [sys.executable, "-m", "bundledna", "spectrum", mesh, "--bundles", "trivial",
           "--k", str(K), "--json", str(folder / "spectrum.json")]  # fmt: skip
    script = {"tool": "lapy", "mesh": mesh, "k": K, "read": True}
    runs: dict[str, list[dict]] = {"lapy": [], "bundledna": []}
    for r in range(reps):
        for side in ("lapy", "bundledna") if r % 2 == 0 else ("bundledna", "lapy"):
            runs[side].append(run_task(script) if side == "lapy" else run_command(cli))
    walls = {side: [x["wall"] for x in _ok(x)] for side, x in runs.items()}
    ours = float(np.median(walls["bundledna"])) if walls["bundledna"] else None
    theirs = float(np.median(walls["lapy"])) if walls["lapy"] else None
    counts = {
        key: run_task({**script, "tool": "bundledna", **opts}).get("solves")
        for key, opts in (("solves", {}), ("arpack_solves", {"method": "arpack"}))
    }
    return _row("command", _ratio(ours, theirs), ours, theirs, **counts)


def _bundles(mesh: str, reps: int) -> tuple[dict, dict]:
    rows = alternate(all_bundles_tasks(mesh), max(1, reps - 1))
    phases = {name: run_phases(r) for name, r in rows.items()}
    ours, theirs = phases["bundledna all"]["wall"], phases["lapy"]["wall"]
    return _row("bundles", _ratio(ours, theirs), ours, theirs), phases


def _load(mesh: str) -> dict:
    res = alternate({"load": {"tool": "load", "mesh": mesh, "reps": 9}}, 1)["load"][0]
    if "error" in res:
        return _row("load", None, None, None)
    ours, theirs = float(np.median(res["load"]["bundledna"])), float(np.median(res["load"]["lapy"]))
    return _row("load", _ratio(ours, theirs), ours, theirs)


def run_scorecard(out: Path, reps: int) -> dict:
    """Every row of the module docstring; per row its ratio, target and whether it is met."""
    meshes = scorecard_meshes(out / "meshes")
    doc: dict = {"k": K, "reps": reps, "meshes": meshes, "rows": {}, "phases": {}}
    for name in ("Fibonacci sphere 100k", "icosphere 164k", "kitten x2 160k", "kitten x3 640k"):
        rows, phases = _whole_process(meshes[name], reps, memory=name.endswith("640k"))
        for row in rows:
            doc["rows"][f"{name}, {row['quantity']}"] = row
        doc["phases"][name] = phases
    doc["rows"]["kitten 10k, per shape in one process"] = _per_shape(meshes["kitten 10k"], reps)
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("kitten 10k", "icosphere 10k"):
            doc["rows"][f"{name}, bundledna spectrum"] = _command(meshes[name], reps, Path(tmp))
    row, phases = _bundles(meshes["genus-2 89k"], reps)
    doc["rows"]["genus-2 89k, all 16 bundles on 2 cores"] = row
    doc["phases"]["genus-2 89k all bundles"] = phases
    doc["rows"]["Fibonacci sphere 100k, load_mesh"] = _load(meshes["Fibonacci sphere 100k"])
    return doc


def main(argv=None) -> int:
    return part_main(
        argv,
        "scorecard",
        __doc__,
        lambda out, a: run_scorecard(out, a.reps),
        scorecard_markdown,
        add_reps,
    )


if __name__ == "__main__":
    raise SystemExit(main())
