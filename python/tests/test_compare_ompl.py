"""A small run of scripts/compare_ompl.py: both planners solve, the tables print."""

import re
import subprocess
import sys


def test_compare_ompl_small_run(root):
    p = subprocess.run(
        [sys.executable, str(root / "scripts" / "compare_ompl.py"), "--runs", "5", "--scenes", "exp1"],
        capture_output=True, text=True, timeout=300,
    )
    assert p.returncode == 0, p.stderr
    out = p.stdout
    assert re.search(r"Python callback cost \d+\.\d+ us \(no-op checker, \d+ calls\)", out), out
    rows = {
        cells[1]: cells
        for cells in (
            [c.strip() for c in line.strip("|").split("|")] for line in out.splitlines() if line.startswith("| exp1 |")
        )
    }
    for planner in ["urplan RRT-Connect", "OMPL RRTConnect, default range", "OMPL RRTConnect, range 0.2"]:
        assert planner in rows, out
        assert rows[planner][2] == "5/5", rows[planner]
        median = float(rows[planner][3].split("/")[0])
        assert median > 0.0
    # The discrete-validator table: 6 cells, every run solved, counts out of the solved runs.
    recheck = [r for r in rows.values() if len(r) == 6]
    assert len(recheck) == 1 and recheck[0][1] == "5/5", out
    assert re.fullmatch(r"\d/5", recheck[0][3]) and re.fullmatch(r"\d/5", recheck[0][4])


def test_compare_ompl_rejects_a_bad_scene(root, tmp_path):
    p = subprocess.run(
        [sys.executable, str(root / "scripts" / "compare_ompl.py"), "--runs", "1", "--scenes", str(tmp_path / "no.json")],
        capture_output=True, text=True, timeout=60,
    )
    assert p.returncode == 2
    assert "compare_ompl: unknown scene" in p.stderr
