"""``benchmarks/collision_rates.py`` (the README's collision-rate table), run as the README says."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_collision_rates_cover_every_policy_and_every_episode(tmp_path) -> None:
    out = tmp_path / "rates.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "collision_rates.py"), "--episodes", "2",
         "--ids", "ri_gym/Corridor1D-v0", "--out", str(out)],
        capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"}, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(out.read_text())
    assert {r["policy"] for r in rows} == {"expert", "never", "always", "every_5", "clearance"}
    for r in rows:
        # every episode ends one way: success, crash, timeout or no plan
        ends = r["success_rate"] + r["collision_rate"] + r["timeout_rate"] + r["no_plan"] / 2
        assert abs(ends - 1.0) < 1e-9, r
        assert r["episodes"] == 2
        assert r["mean_bits"] >= 0.0 and r["mean_cost"] >= r["mean_distance"] - 1e-9
    by_policy = {r["policy"]: r for r in rows}
    # "never" senses only to finish at the goal, "always" at every step: the bits tell them apart
    assert by_policy["never"]["mean_bits"] < by_policy["always"]["mean_bits"]
    assert "| `Corridor1D-v0` | expert |" in proc.stdout
