"""``bundledna demo --out DIR``: the main job on shapes the project generates itself."""

from __future__ import annotations

import sys
from pathlib import Path

from ..output import write_json


def register(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the main job on a generated dataset",
        description="Generate shapes, compute their bundle spectra and write the results.",
    )
    p.add_argument("--out", default="demo-output", help="output folder (default demo-output)")
    p.set_defaults(func=run)


def run(args) -> int:
    import igl

    from descriptors.spectra import bundle_spectra
    from experiments.shapes import torus_of_revolution

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    V, F = torus_of_revolution(1.0, 0.4, 90, 36)
    mesh = out / "torus.off"
    igl.write_triangle_mesh(str(mesh), V, F)
    spectra = bundle_spectra(V, F, k=20, order=2)
    doc = spectra.as_dict(path=str(mesh))
    write_json(doc, str(out / "torus_spectrum.json"))
    print(f"torus of revolution R=1, r=0.4: {len(V)} vertices, beta {spectra.problem.beta}",
          file=sys.stderr)
    for b in spectra.bundles:
        print(f"  chi={b.chi}: " + " ".join(f"{x:.4f}" for x in b.eigenvalues[:6]),
              file=sys.stderr)
    print(f"wrote {out / 'torus_spectrum.json'}", file=sys.stderr)
    return 0
