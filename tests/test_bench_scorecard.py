"""The scorecard's bookkeeping: each row against its target, its table, and the load task."""

from __future__ import annotations

from experiments.bench.figures import scorecard_markdown
from experiments.bench.runner import run_command, run_task
from experiments.bench.scorecard import TARGETS, _command, _row
from experiments.data import MESHES


def test_a_row_is_met_at_or_below_its_target_only():
    assert _row("large", 0.5, 1.0, 2.0)["met"] is True
    assert _row("large", 0.51, 1.02, 2.0)["met"] is False
    assert _row("memory", 1.25, 2500.0, 2000.0)["met"] is False
    assert _row("bundles", None, None, 5.0)["met"] is None
    assert {r: TARGETS[r][1] for r in ("per shape", "command", "load")} == {
        "per shape": 0.6, "command": 1.0, "load": 1.0,
    }  # fmt: skip


def test_table_marks_what_is_not_met():
    doc = {
        "k": 50,
        "reps": 3,
        "rows": {
            "sphere, time": _row("large", 0.48, 3.5, 7.3, solves=229, arpack_solves=206),
            "kitten, memory": _row("memory", 1.18, 2327.0, 1977.0),
            "kitten 10k, per shape": _row("per shape", 0.7, 0.21, 0.30),
        },
        "phases": {},
    }
    md = scorecard_markdown(doc)
    assert "| sphere, time | 3.500 s | 7.300 s | 0.480 | ≤ 0.5 | yes | 229 / 206 (not met) |" in md
    assert "| kitten, memory | 2327 MiB | 1977 MiB | 1.180 | ≤ 1.2 | yes | — |" in md
    assert "| kitten 10k, per shape | 0.210 s | 0.300 s | 0.700 | ≤ 0.6 | **no** | — |" in md


def test_load_task_times_both_readers():
    res = run_task({"tool": "load", "mesh": str(MESHES / "kitten.off"), "reps": 2})
    assert "error" not in res, res.get("error")
    assert [len(res["load"][s]) for s in ("bundledna", "lapy")] == [2, 2]


def test_a_failing_command_reports_its_last_error_line():
    res = run_command(["python", "-c", "import sys; sys.exit('no such mesh')"])
    assert res["error"] == "no such mesh" and res["wall"] > 0


def test_command_row_times_the_cli_and_counts_both_paths_solves(tmp_path):
    row = _command(str(MESHES / "eight-hole.off"), 1, tmp_path)
    assert row["kind"] == "command" and row["bundledna"] > 0 and row["lapy"] > 0
    # the counts come from bundledna's block and ARPACK paths, not from LaPy's script
    assert row["solves"] > 0 and row["arpack_solves"] > 0
