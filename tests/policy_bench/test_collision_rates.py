from __future__ import annotations

import json

from policy_bench import collision_rates


def test_collision_rates_cover_every_policy(tmp_path, capsys) -> None:
    out = tmp_path / "rates.json"
    code = collision_rates.main(["--episodes", "2", "--ids", "ri_gym/Corridor1D-v0",
                                 "--out", str(out)])
    assert code == 0
    rows = json.loads(out.read_text())
    assert {r["policy"] for r in rows} == {"expert", "never", "always", "every_5", "clearance"}
    assert all(0.0 <= r["success_rate"] <= 1.0 for r in rows)
    assert "| policy |" in capsys.readouterr().out
