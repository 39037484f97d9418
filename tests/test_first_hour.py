"""The README's first hour (issue 18): output that pipes, experiments that say where they
write, the start shape named in the summary, and the animation's frames."""

import io
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from gaitopt import errors, experiments, models, plan, plot
from gaitopt.cli import _StartProgress, main

ROOT = Path(__file__).resolve().parent.parent
FINISHED = re.compile(r"^  start (\d+): (\d+) IPOPT iterations, objective \S+, infeasibility \S+$")


def test_piped_plan_output_has_short_lines_and_one_line_per_start():
    done = subprocess.run([sys.executable, "-m", "gaitopt", "plan", "problems/purcell_forward.toml"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    for stream in (done.stdout, done.stderr):
        assert "\r" not in stream
        assert all(len(line) <= 200 for line in stream.splitlines())
    finished = [FINISHED.match(line) for line in done.stderr.splitlines()]
    assert all(finished), done.stderr  # nothing but the finished line of each start
    starts = int(re.search(r"starts (\d+), converged", done.stdout).group(1))
    assert [int(m.group(1)) for m in finished] == list(range(1, starts + 1))
    assert "  start shape   reference shape s* (alpha_1=0.523599, alpha_2=-0.523599)" in done.stdout


@pytest.mark.parametrize("command", [["models"]] + [[c, m] for c in ("brackets", "check") for m in models.available()])
def test_no_output_line_over_200_characters(command, capsys):
    main(command)
    captured = capsys.readouterr()
    assert all(len(line) <= 200 for line in (captured.out + captured.err).splitlines())
    if command[0] == "check":
        assert "gait controllable:" in captured.out


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_quotes_a_maximised_objective_with_its_own_sign():
    """IPOPT minimises minus the efficiency; the progress line printed that negative number (session 21)."""
    stream = io.StringIO()
    progress = _StartProgress(stream, "efficiency")
    progress(7, -0.0642, 1e-9)
    progress.close()
    assert stream.getvalue() == "  start 1: 7 IPOPT iterations, efficiency 6.420000e-02, infeasibility 1.00e-09\n"


@pytest.mark.parametrize("stream", [io.StringIO(), _Terminal()])
def test_progress_redraws_only_on_a_terminal(stream):
    progress = _StartProgress(stream)
    for iterations in (3, 12):  # two starts: IPOPT counts from 0 in each
        for k in range(iterations + 1):
            progress(k, 1.0 / (k + 1), 10.0 ** -k)
    progress.close()
    text = stream.getvalue()
    finished = [line.rsplit("\r", 1)[-1].rstrip() for line in text.split("\n")[:-1]]
    assert text.endswith("\n") and len(finished) == 2
    assert [FINISHED.match(line).group(2) for line in finished] == ["3", "12"]
    if stream.isatty():
        assert text.count("\r") == 3 + 1 + 12 + 1 + 2  # every iteration redrawn, then the finished line
        assert "start 2: IPOPT iteration   12" in text
    else:
        assert "\r" not in text and len(text.splitlines()) == 2


@pytest.fixture(scope="module")
def one_experiment():
    return experiments.run_all()[:1]


def test_experiments_write_where_asked(one_experiment, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(experiments, "run_all", lambda: one_experiment)
    monkeypatch.chdir(tmp_path)
    assert main(["experiments", "--out", "figs"]) == 0
    out = capsys.readouterr().out
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [f"experiment_{one_experiment[0].name}.png", "experiments.md"]
    assert f"2 files in {(tmp_path / 'figs').resolve()}" in out
    assert one_experiment[0].name in out and all(len(line) <= 200 for line in out.splitlines())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figs"]


def test_experiments_without_out_use_a_new_directory_and_say_which(one_experiment, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(experiments, "run_all", lambda: one_experiment)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "docs" / "figures").mkdir(parents=True)
    for _ in range(2):
        assert main(["experiments"]) == 0
    made = sorted(tmp_path.glob("gaitopt-experiments-*"))
    assert len(made) == 2  # never reused
    out = capsys.readouterr().out
    for d in made:
        assert (d / "experiments.md").is_file() and f"2 files in {d.resolve()}" in out
    assert not any((tmp_path / "docs" / "figures").iterdir())


def test_free_start_is_named_with_its_optimised_values(tmp_path, capsys):
    pb = tmp_path / "free.toml"
    pb.write_text('model = "purcell"\n[target]\nx = 0.02\n[gait]\nstart = "free"\n[discretisation]\nintervals = 20\nstarts = 1\n')
    assert main(["plan", str(pb), "--quiet"]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if x.startswith("  start shape")]
    assert len(line) == 1 and line[0].startswith("  start shape   free (optimised: alpha_1=")
    values = [float(v.split("=")[1]) for v in line[0].split("(optimised: ")[1].rstrip(")").split(", ")]
    assert not np.allclose(values, models.purcell().reference_shape, atol=1e-3)  # it did move off s*


@pytest.fixture(scope="module")
def two_cycles():
    return plan(models.purcell(), (0.02, 0.01, 0.05), cycles=2, starts=1, intervals=20)


def test_animation_frames_show_the_body_moving(two_cycles, tmp_path):
    path = plot.animate(two_cycles, tmp_path / "a.gif", frames=24, fps=12, dpi=60)
    with Image.open(path) as im:
        assert im.n_frames == 24 and im.size == (300, 270) and im.info["loop"] == 0
        assert abs(im.info["duration"] - 1000 / 12) <= 5  # GIF delays are in hundredths of a second
        frames = []
        for k in (0, 6, 12, 23):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=float))
    # the start and the end of a gait with a net rotation differ; the body is drawn in every frame
    assert np.abs(frames[0] - frames[-1]).mean() > 0.1
    assert all(np.abs(a - b).mean() > 0.01 for a, b in zip(frames, frames[1:]))
    blue = np.array([31.0, 119.0, 180.0])  # tab:blue, the body
    assert all((np.abs(f - blue).sum(axis=2) < 30).sum() > 50 for f in frames)


def test_mp4_pipes_every_frame_to_ffmpeg(two_cycles, tmp_path, monkeypatch):
    from matplotlib import rcParams
    from matplotlib.animation import FFMpegWriter

    fake = tmp_path / "ffmpeg"
    fake.write_text(f"#!{sys.executable}\nimport sys\nsys.argv[-1:] and open(sys.argv[-1], 'w').write("
                    "' '.join(sys.argv[1:]) + '\\n' + str(len(sys.stdin.buffer.read())))\n")
    fake.chmod(0o755)
    monkeypatch.setitem(rcParams, "animation.ffmpeg_path", str(fake))
    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: True))
    path = plot.animate(two_cycles, tmp_path / "a.mp4", frames=5, dpi=40)
    args, size = path.read_text().splitlines()
    assert "-s 200x180" in args and "-pix_fmt rgb24" in args
    assert int(size) == 5 * 200 * 180 * 3


@pytest.mark.parametrize("path, kwargs, match", [
    ("a.png", {}, "must end in .gif or .mp4"),
    ("a.gif", {"frames": 1}, "frames must be an integer >= 2"),
    ("a.gif", {"fps": 0}, "fps must be an integer >= 1"),
    ("a.gif", {"dpi": 2.5}, "dpi must be an integer >= 1"),
])
def test_animation_rejects_bad_options(two_cycles, tmp_path, path, kwargs, match):
    with pytest.raises(errors.InputError, match=match):
        plot.animate(two_cycles, tmp_path / path, **kwargs)
    assert not (tmp_path / path).exists()


def test_piped_sweep_has_no_progress_bar(tmp_path, capsys):
    spec = tmp_path / "sweep.toml"
    spec.write_text('model = "purcell"\n[axes]\nx = [0.01, 0.02]\n[discretisation]\nintervals = 20\nstarts = 1\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "s.jsonl"), "--workers", "1"]) == 0
    captured = capsys.readouterr()
    assert "2 tasks: 2 run now" in captured.out
    assert "\r" not in captured.err and all(len(line) <= 200 for line in (captured.out + captured.err).splitlines())


def test_plan_refuses_an_animation_it_cannot_write_before_planning(tmp_path, capsys, monkeypatch):
    import gaitopt.problem_file

    monkeypatch.setattr(gaitopt.problem_file.ProblemFile, "planner", lambda *a, **k: pytest.fail("planned anyway"))
    assert main(["plan", str(ROOT / "problems/purcell_forward.toml"), "--animate", str(tmp_path / "a.png")]) == 2
    err = capsys.readouterr().err
    assert "animation file must end in .gif or .mp4" in err and "a.png" in err


def test_an_interrupted_start_is_not_reported_as_finished():
    stream = io.StringIO()
    progress = _StartProgress(stream)
    for k in range(8):
        progress(k, 1.0, 1e-3)
    progress.close(interrupted=True)  # Ctrl-C in the middle of the start
    assert stream.getvalue() == "  start 1: interrupted after 7 IPOPT iterations, objective 1.000000e+00, infeasibility 1.00e-03\n"
