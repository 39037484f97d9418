"""Issue 18: the problem-file pages are generated from the validators (and cannot drift), and
every repository file named in the CLI help and the docs exists."""

import re
from pathlib import Path

import pytest

from gaitopt import filedoc, problem_file, sweeps
from gaitopt.cli import build_parser
from gaitopt.ipopt_options import FILE_OPTIONS

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", list(filedoc.PAGES))
def test_the_committed_page_is_the_generated_one(name):
    generated = getattr(filedoc, filedoc.PAGES[name])()
    committed = (ROOT / "docs" / name).read_text()
    assert committed == generated, f"docs/{name} is stale: run python -m gaitopt.filedoc --write"


def test_every_accepted_key_is_documented():
    page = filedoc.problem_files_page()
    keys = (problem_file.TOP_KEYS + problem_file.GAIT_KEYS + problem_file.DISCRETISATION_KEYS + problem_file.TARGET_KEYS
            + sweeps.TOP_KEYS + sweeps.TARGET_AXES + sweeps.OTHER_AXES + ("chunk",) + tuple(FILE_OPTIONS))
    for key in keys:
        assert f"| `{key}` |" in page, key


def _help_texts():
    parser = build_parser()
    yield "gaitopt --help", parser.format_help()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        yield f"gaitopt {name} --help", p.format_help()


def _doc_texts():
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "benchmarks").glob("*.md"))]:
        yield str(path.relative_to(ROOT)), path.read_text()


REPO_PATH = re.compile(r"(?<![\w/.-])((?:problems|docs|benchmarks|gaitopt|tests)/[\w./-]*\w)")


@pytest.mark.parametrize("where, text", [*_help_texts(), *_doc_texts()], ids=lambda v: v if len(v) < 40 else "")
def test_every_file_named_exists(where, text):
    missing = sorted({m for m in REPO_PATH.findall(text) if not (ROOT / m).exists() and "*" not in m})
    assert not missing, f"{where} names files that do not exist: {missing}"


def test_every_model_parameter_has_a_default_on_the_page():
    """A default that follows from the other parameters is shown as the default model's value."""
    rows = [line for line in filedoc.problem_files_page().splitlines() if re.match(r"\| `\w+` \| `\w+` \| ", line)]
    assert len(rows) > 20
    assert not [r for r in rows if r.endswith("| - |")]
    assert "| `stretching` | `gamma_range` | (0.5, 1.5) (derived" in "\n".join(rows)
