"""The guides' Python examples run as written (in a scratch folder), so the documentation cannot rot."""

import re
from pathlib import Path

import pytest

GUIDES = Path(__file__).resolve().parents[1] / "docs" / "guide"
BLOCKS = [(page.name, i, code) for page in sorted(GUIDES.glob("*.md"))
          for i, code in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S))]


def test_the_guides_have_examples():
    assert {name for name, _, _ in BLOCKS} >= {"getting-started.md", "train.md", "human-models.md", "policies.md",
                                               "robot.md", "crowds.md"}


@pytest.mark.parametrize(("page", "index", "code"), BLOCKS, ids=[f"{n}:{i}" for n, i, _ in BLOCKS])
def test_guide_example_runs(page, index, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    from aemcarl.sim.humans.base import HUMAN_MODELS

    before = dict(HUMAN_MODELS._entries)
    try:
        exec(compile(code, f"{page}:{index}", "exec"), {"__name__": f"doc_{index}"})
    finally:
        HUMAN_MODELS._entries = before  # examples may register plugins; the next test starts clean


README = Path(__file__).resolve().parents[1] / "README.md"
README_BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_shows_the_navigator():
    assert any("Navigator.from_checkpoint" in code for code in README_BLOCKS)


@pytest.mark.parametrize("index", range(len(README_BLOCKS)))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(README_BLOCKS[index], f"README.md:{index}", "exec"), {"__name__": f"readme_{index}"})


def test_the_readme_is_a_front_door():
    text = README.read_text()
    assert len(text.splitlines()) <= 150, "the README holds at most 150 lines: results prose lives in docs/"
    assert text.count("![") == 1, "one picture"
