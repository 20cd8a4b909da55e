"""The wheel installs one top-level name, ``ri_gym``, and leaves other people's packages alone.

The repository's folders ``baselines/``, ``training/``, ``reproduction/``, ``policy_bench/`` and
``ri_cli/`` install as ``ri_gym.baselines``, ... ``ri_gym.cli`` (pyproject's ``package-dir``):
OpenAI's ``baselines`` on the package index installs a top-level ``baselines`` too.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.test_layout import FOLDERS, ROOT, _modules


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The project's wheel, built from a copy of the source tree (no output in the checkout)."""
    src = tmp_path_factory.mktemp("src") / "ri-gym"
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.split()
    for rel in tracked:
        if (ROOT / rel).is_file():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, src / rel)
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--no-build-isolation", "--wheel-dir", str(out), str(src)], check=True)
    (whl,) = out.glob("ri_gym-*.whl")
    return whl


def test_the_wheel_installs_only_ri_gym(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names}
    assert {t for t in top if not t.endswith(".dist-info")} == {"ri_gym"}
    assert "ri_gym/baselines/rrt/planner.py" in names
    assert "ri_gym/cli/main.py" in names
    assert any(n.startswith("ri_gym/training/zoo/") and n.endswith(".zip") for n in names)
    assert "ri_gym/policy_bench/thresholds.yml" in names
    assert "ri_gym/baselines/reference_costs.json" in names
    from ri_gym.maps import suite_paths

    heldout = [f"ri_gym/scenarios/heldout/{p.name}" for p in suite_paths("heldout")]
    assert len(heldout) >= 8 and set(heldout) <= set(names), sorted(set(heldout) - set(names))
    assert "ri_gym/scenarios/heldout/README.md" in names


def test_the_wheel_holds_every_module_of_the_checkout(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    tracked = set(subprocess.run(["git", "ls-files", "*.py"], cwd=ROOT, capture_output=True,
                                 text=True, check=True).stdout.split())
    expected = {
        name.replace(".", "/") + ("/__init__.py" if path.name == "__init__.py" else ".py")
        for name, path in _modules().items() if str(path.relative_to(ROOT)) in tracked
    }
    assert expected and expected <= names, sorted(expected - names)
    assert set(FOLDERS.values()) <= {n.rpartition("/")[0].replace("/", ".") for n in names}


def test_installing_leaves_an_existing_baselines_package_intact(wheel: Path,
                                                                tmp_path: Path) -> None:
    """A venv that already holds a top-level ``baselines`` (OpenAI's name) keeps it."""
    import venv

    env = tmp_path / "venv"
    venv.create(env, with_pip=False)
    python = env / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; "
                                "print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    theirs = site / "baselines" / "__init__.py"
    theirs.parent.mkdir(parents=True)
    theirs.write_text("OWNER = 'openai'\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet",
                    "--no-deps", str(wheel)], check=True)
    assert theirs.read_text() == "OWNER = 'openai'\n"
    assert {p.name for p in site.iterdir() if not p.name.endswith((".dist-info", ".pth"))
            and not p.name.startswith("_")} == {"baselines", "ri_gym"}
    assert (site / "ri_gym" / "baselines" / "rrt" / "planner.py").is_file()
    # theirs still imports as theirs (this venv has no numpy: ri_gym itself is not imported)
    run = subprocess.run([str(python), "-c", "import baselines; print(baselines.OWNER)"],
                         capture_output=True, text=True, check=True, cwd=tmp_path)
    assert run.stdout.split() == ["openai"]
