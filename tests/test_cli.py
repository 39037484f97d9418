"""The command line: exit codes, one-line errors, files written."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from gaitopt.cli import main

ROOT = Path(__file__).resolve().parents[1]


def not_blank(path):
    img = imread(str(path))
    return path.stat().st_size > 2000 and float(np.std(img)) > 0.01


def test_models(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for name in ("stretching", "sliding", "growing", "telescopic", "scallop", "purcell", "nlink"):
        assert name in out
    assert "sigma in [0.2618, 2.88]" in out


def test_brackets_show_printed_values(capsys):
    assert main(["brackets", "growing"]) == 0
    out = capsys.readouterr().out
    assert "[b_plus, [sigma, b_plus]]" in out or "[[sigma, b_plus], b_plus]" in out
    assert "printed" in out and "agrees" in out


def test_check_exit_codes(capsys):
    assert main(["check", "stretching"]) == 0
    assert "gait controllable: True" in capsys.readouterr().out
    assert main(["check", "scallop"]) == 1
    assert "scallop theorem" in capsys.readouterr().out


def test_plan_writes_plot_animation_and_json_then_verify(tmp_path, capsys):
    png, gif, js = tmp_path / "p.png", tmp_path / "p.gif", tmp_path / "p.json"
    rc = main(["plan", str(ROOT / "problems/purcell_forward.toml"), "--plot", str(png), "--animate", str(gif), "--json", str(js), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0
    for word in ("status", "optimal", "energy", "duration", "verified", "pose error", "loop closure", "IPOPT iterations"):
        assert word in out
    assert not_blank(png) and gif.stat().st_size > 10_000
    assert json.loads(js.read_text())["model"] == "purcell"
    assert main(["verify", str(js)]) == 0
    assert "PASSED" in capsys.readouterr().out
    # a saved gait drawn again, without planning it (the summary figure and the animation)
    png2, gif2 = tmp_path / "again.png", tmp_path / "again.gif"
    assert main(["show", str(js), "--plot", str(png2), "--animate", str(gif2)]) == 0
    out = capsys.readouterr().out
    assert "status        optimal" in out and f"wrote {png2}" in out and not_blank(png2) and gif2.stat().st_size > 10_000
    assert main(["show", str(js)]) == 2
    assert "give --plot PNG, --animate GIF, or both" in capsys.readouterr().err
    assert main(["show", str(js), "--plot", str(js)]) == 2  # never over the gait file
    assert "cannot write a .json" in capsys.readouterr().err


def test_plan_shows_progress_unless_quiet(capsys):
    assert main(["plan", str(ROOT / "problems/purcell_forward.toml")]) == 0
    assert "IPOPT iteration" in capsys.readouterr().err


def test_plan_with_threads_prints_no_progress_and_refuses_zero(capsys):
    problem = str(ROOT / "problems/purcell_forward.toml")
    assert main(["plan", problem, "--threads", "2"]) == 0
    captured = capsys.readouterr()
    assert "IPOPT iteration" not in captured.err and "status        optimal" in captured.out
    assert main(["plan", problem, "--threads", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip() == "gaitopt: error: --threads must be an integer >= 1, got 0" and captured.out == ""
    assert main(["plan", problem, "--threads", "65"]) == 2
    assert "--threads = 65 is above the limit 64 (gaitopt.limits)" in capsys.readouterr().err


def test_failures_are_one_line_without_traceback(tmp_path, capsys):
    assert main(["plan", str(ROOT / "problems/scallop_forward.toml"), "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("gaitopt: cannot plan:") and "Traceback" not in err and len(err.splitlines()) == 1
    bad = tmp_path / "bad.toml"
    bad.write_text('model = "sliding"\nspeed = 3\n[target]\nx = 1\n')
    assert main(["plan", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "unknown key 'speed'" in err and len(err.splitlines()) == 1
    assert main(["brackets", "sliding", "--at", "pi/4", "9"]) == 2
    assert "outside the bounds" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["models", "brackets", "check", "plan", "show", "verify", "experiments"])
def test_help_has_examples(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    assert "example" in capsys.readouterr().out


def test_python_dash_m():
    out = subprocess.run([sys.executable, "-m", "gaitopt", "models"], capture_output=True, text=True, check=True)
    assert "purcell" in out.stdout
