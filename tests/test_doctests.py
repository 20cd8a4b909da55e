"""The ``>>>`` examples of the packages that install under ``ri_gym`` from their own folders.

``pytest --doctest-modules`` collects ``ri_gym/`` itself; ``baselines/``, ``training/`` and the
other folders install as ``ri_gym.baselines``, ``ri_gym.training``, ... (pyproject's
``package-dir``), so their examples run here, on the modules as a user imports them.
"""

from __future__ import annotations

import doctest
import importlib

import pytest

from tests.test_layout import _layer, _modules

MAPPED = sorted(
    name for name, path in _modules().items()
    if _layer(name) != "ri_gym" and ">>>" in path.read_text(encoding="utf-8")
)


def test_the_mapped_packages_have_examples() -> None:
    assert "ri_gym.baselines.heuristics" in MAPPED
    assert not any(name.startswith(("ri_gym.envs", "ri_gym.maps")) for name in MAPPED)


@pytest.mark.parametrize("module", MAPPED)
def test_examples_run(module: str) -> None:
    mod = importlib.import_module(module)
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(mod, module) if t.examples]
    assert tests, f"{module} has '>>>' but no example was found"
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {module}"
