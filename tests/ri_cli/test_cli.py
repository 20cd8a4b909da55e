"""The ``ri-gym`` CLI in-process (``main([...])``), plus one run of the installed script."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ri_gym import __version__
from ri_gym.cli import main as cli
from ri_gym.maps import load_map, scenario_names, scenario_path


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def good_map():
    return load_map("multi_obstacle").to_dict()


def write(tmp_path, name, content):
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return str(path)


def test_maps_list(capsys):
    code, out, err = run_cli(capsys, "maps", "list")
    assert code == 0 and err == ""
    lines = out.strip().splitlines()
    assert [line.split()[0] for line in lines] == scenario_names()
    row = dict(line.split(None, 1) for line in lines)
    assert row["corridor_1d"].startswith("1-D") and "0 obstacles" in row["corridor_1d"]
    assert row["multi_obstacle"].startswith("2-D") and "6 obstacles" in row["multi_obstacle"]


@pytest.mark.parametrize("name", ["diagonal_wall", "corridor_1d"])
def test_maps_show_prints_the_json(capsys, name):
    code, out, err = run_cli(capsys, "maps", "show", name)
    assert code == 0 and err == ""
    assert json.loads(out) == load_map(name).to_dict()


def test_maps_show_a_file(capsys, tmp_path):
    path = write(tmp_path, "m.json", good_map())
    code, out, _ = run_cli(capsys, "maps", "show", path)
    assert code == 0 and json.loads(out) == good_map()


def test_maps_validate_builtin_files(capsys):
    files = [str(scenario_path(n)) for n in scenario_names()]
    code, out, err = run_cli(capsys, "maps", "validate", *files)
    assert code == 0 and err == ""
    assert out.splitlines() == [f"ok: {n}" for n in scenario_names()]


def _bad(edit):
    d = good_map()
    edit(d)
    return d


BAD_FILES = {
    "not_json": ('{"name": "x",\n "bounds": [[0, 1]\n', "invalid JSON at line 3"),
    "not_object": ("[1, 2, 3]", "map must be a JSON object"),
    "unknown_obstacle": (_bad(lambda d: d["obstacles"].append({"type": "cone"})),
                         "unknown obstacle type 'cone'"),
    "wrong_dims": (_bad(lambda d: d.update(W=[[0.001]])), "W must have shape [2, 2]"),
    "non_pd": (_bad(lambda d: d["start"].update(P=[[1e-4, 0], [0, -1e-4]])),
               "start.P is not positive definite"),
    "start_outside": (_bad(lambda d: d["start"].update(x=[11.0, 5.0])), "outside the bounds"),
    "goal_outside": (_bad(lambda d: d["goal"].update(max=[10.5, 5.5])), "outside the bounds"),
    "start_ellipse_touches": (_bad(lambda d: d["start"].update(x=[4.49, 4.5])),
                              "start chi^2 ellipse"),
    "inverted_box": (_bad(lambda d: d["obstacles"][0].update(max=[3.0, 2.45])),
                     "empty or inverted"),
    "self_intersecting": (_bad(lambda d: d["obstacles"][5].update(
        vertices=[[7.6, 0.9], [8.4, 2.2], [8.8, 1.2], [7.5, 1.9]])), "self-intersecting"),
    "missing_key": (_bad(lambda d: d.pop("confidence")), "missing key(s) 'confidence'"),
}


@pytest.mark.parametrize("kind", sorted(BAD_FILES))
def test_maps_validate_rejects_each_kind_in_one_line(capsys, tmp_path, kind):
    content, fragment = BAD_FILES[kind]
    path = write(tmp_path, f"{kind}.json", content)
    code, out, err = run_cli(capsys, "maps", "validate", path)
    assert code == 2 and out == ""  # bad input: 2, as every other command
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("ri-gym: error: ")
    assert path in lines[0] and fragment in lines[0]
    assert "Traceback" not in err


def test_maps_validate_mixed(capsys, tmp_path):
    good = write(tmp_path, "good.json", good_map())
    bad = write(tmp_path, "bad.json", "{")
    code, out, err = run_cli(capsys, "maps", "validate", good, bad, str(tmp_path / "none.json"))
    assert code == 2
    assert out.splitlines() == ["ok: multi_obstacle"]
    assert len(err.splitlines()) == 2 and "no such map file" in err


@pytest.mark.parametrize("name", ["corridor_1d", "diagonal_wall"])
def test_maps_plot_writes_a_png(capsys, tmp_path, name):
    out_png = tmp_path / f"{name}.png"
    code, out, err = run_cli(capsys, "maps", "plot", name, "--out", str(out_png))
    assert code == 0 and err == ""
    data = out_png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert sorted(p.name for p in tmp_path.iterdir()) == [out_png.name]  # no temp left


@pytest.mark.parametrize(
    "argv,fragment",
    [(["maps", "show", "nope"], "unknown map 'nope'"),
     (["maps", "plot", "corridor_1d", "--out", "/dev/null/x.png"], "File exists"),
     (["maps", "show", "missing.json"], "missing.json: no such map file")],
)
def test_errors_are_one_line_exit_2(capsys, argv, fragment):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("ri-gym: error: ") and fragment in err


def test_usage_errors_and_version(capsys):
    code, _, err = run_cli(capsys)
    assert code == 2 and "required" in err
    code, _, err = run_cli(capsys, "maps", "frobnicate")
    assert code == 2 and "invalid choice" in err
    code, out, _ = run_cli(capsys, "--version")
    assert code == 0 and out.strip() == f"ri-gym {__version__}"
    code, out, _ = run_cli(capsys, "maps", "--help")
    assert code == 0 and "validate" in out


def test_interrupt_and_internal_errors(capsys, monkeypatch):
    from ri_gym.cli.commands import maps as maps_command

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(maps_command, "_list", interrupted)
    code, _, err = run_cli(capsys, "maps", "list")
    assert code == 130 and err.strip() == "ri-gym: interrupted"

    def broken():
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(maps_command, "_list", broken)
    monkeypatch.delenv("RI_GYM_DEBUG", raising=False)
    code, _, err = run_cli(capsys, "maps", "list")
    assert code == 1 and len(err.splitlines()) == 1 and "RuntimeError: boom second line" in err
    monkeypatch.setenv("RI_GYM_DEBUG", "1")
    with pytest.raises(RuntimeError):
        cli.main(["maps", "list"])


def test_every_listed_command_has_the_interface():
    import importlib

    for name in cli.COMMANDS:
        module = importlib.import_module(f"ri_gym.cli.commands.{name}")
        assert callable(module.add_parser) and callable(module.run)


def test_help_texts_show_defaults_and_no_doubled_percent(capsys):
    helps = {}
    for command in ("evaluate", "benchmark", "plan", "train"):
        code, helps[command], _ = run_cli(capsys, command, "--help")
        assert code == 0 and "%%" not in helps[command], command
    plan = " ".join(helps["plan"].split())
    assert "(default: 4000)" in plan and "(default: 0.1)" in plan


def test_installed_console_script_help():
    exe = Path(sys.executable).parent / "ri-gym"
    script = str(exe) if exe.exists() else shutil.which("ri-gym")
    if script is None:
        pytest.skip("the ri-gym console script is not installed")
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run([script, "--help"], capture_output=True, text=True, timeout=120,
                          env=env, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "usage: ri-gym" in proc.stdout and "maps" in proc.stdout


def test_the_train_commands_choices_are_the_librarys():
    # kept in step by hand so that `ri-gym train --help` imports no torch
    from ri_gym.cli.commands import train as command
    from ri_gym.training.callbacks import SELECTIONS
    from ri_gym.training.train import ALGOS, SHAPINGS

    assert command.ALGO_NAMES == tuple(ALGOS)
    assert command.SHAPING_NAMES == SHAPINGS
    assert command.SELECTION_NAMES == SELECTIONS
