"""The report's interactive view of the smoothest direction fields."""

from __future__ import annotations

import json

import pytest

from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.report.build import build_report
from experiments.report.field_view import field_view, write_field_view

pytest.importorskip("plotly")


@pytest.mark.parametrize(
    "mesh, chi",
    [(lambda: sphere(2), 2), (lambda: torus_of_revolution(1.0, 0.4, 24, 12), 0)],
    ids=["sphere", "torus"],
)
def test_every_field_has_index_sum_chi(mesh, chi):
    V, F = mesh()
    fig, summary = field_view(V, F, symmetries=(1, 2, 4), max_segments=100)
    assert summary["euler_characteristic"] == chi
    for n, f in summary["fields"].items():
        assert f["index_sum"] == pytest.approx(chi, abs=1e-9)  # Poincaré–Hopf
        assert all(abs(i * int(n) - round(i * int(n))) < 1e-9 for i in f["indices"])
    # surface + (segments, positive, negative markers) per N; one dropdown entry per N
    assert len(fig.data) == 1 + 3 * 3
    buttons = fig.layout.updatemenus[0].buttons
    assert [b.label for b in buttons] == ["N = 1", "N = 2", "N = 4"]
    shown = [b.args[0]["visible"] for b in buttons]
    assert all(v[0] for v in shown)  # the surface always
    assert [sum(v) for v in shown] == [4, 4, 4]


def test_sphere_vector_field_has_two_plus_one_singularities():
    # the smoothest vector field of the round sphere turns like a rotation field: two
    # singularities of index +1 (the mesh's symmetry may split neither)
    V, F = sphere(3)
    _, summary = field_view(V, F, symmetries=(1,), max_segments=50)
    f = summary["fields"]["1"]
    assert f["singularities"] == 2 and f["indices"] == [1.0]


def test_report_embeds_the_field_view(tmp_path):
    V, F = sphere(2)
    mesh = tmp_path / "sphere.off"
    mesh.write_text(
        "OFF\n"
        f"{len(V)} {len(F)} 0\n"
        + "".join(f"{x} {y} {z}\n" for x, y, z in V)
        + "".join(f"3 {a} {b} {c}\n" for a, b, c in F)
    )
    summary = write_field_view(tmp_path / "fields", mesh=mesh, symmetries=(1, 4))
    doc = json.loads((tmp_path / "fields" / "field_view.json").read_text())
    assert doc["fields"]["4"]["index_sum"] == pytest.approx(2.0)
    assert summary["files"] == {"figure": "field_figure.json"}
    html = build_report(tmp_path).read_text()
    assert "Smoothest direction fields" in html
    assert "id='fieldview'" in html
    assert html.count('<script src="plotly.min.js"></script>') == 1
    assert (tmp_path / "plotly.min.js").stat().st_size > 1_000_000
