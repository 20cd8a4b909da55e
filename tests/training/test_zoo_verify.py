"""The zoo is a reproducible record: a card retrains to its own numbers (marker ``release``).

Run before each release: ``python -m pytest -q -m release`` (about 5 minutes on 2 cores;
neither CI tier selects it).
"""

from __future__ import annotations

import pytest

from ri_gym.training.zoo import ZOO_DIR, verify


@pytest.mark.release
def test_the_corridor_ppo_card_retrains_to_its_numbers(tmp_path) -> None:
    result = verify(ZOO_DIR / "Corridor1D" / "ppo.yml", out=tmp_path / "run", progress=False)
    assert result["ok"], result
