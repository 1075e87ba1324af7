"""The ceiling page: rows from the (cached) clairvoyant planner, the policies against it, a figure."""

import json

from aemcarl.benchmark.ceiling_page import Setting, ceiling_figure, ceiling_page, ceiling_rows, policy_success
from aemcarl.cli import main

TINY = (Setting("5 humans", 5, None, 3), Setting("10 humans", 10, None, 3))


def test_rows_page_and_figure(tmp_path):
    rows = ceiling_rows(TINY, (0.0, 0.2), cache=tmp_path / "cache", progress=False)
    assert [(r["setting"], r["margin"]) for r in rows] == [("5 humans", 0.0), ("5 humans", 0.2), ("10 humans", 0.0),
                                                            ("10 humans", 0.2)]
    assert all(r["cases"] == 3 and 0 <= r["ceiling"] <= 1 for r in rows)
    again = ceiling_rows(TINY, (0.0, 0.2), cache=tmp_path / "cache", progress=False)
    assert all(r["computed"] == 0 for r in again)  # the second time only reads
    results = tmp_path / "bench"
    results.mkdir()
    (results / "summary.json").write_text(json.dumps({"protocol": {"preset": "paper"}, "cells": [
        {"policy": "sarl", "scenario": "circle_crossing", "recording": None, "humans": 5, "visible": False,
         "human_policy": None, "success_rate": 0.5}]}))
    success = policy_success([results])
    page = ceiling_page(rows, success)
    assert "| 5 humans | 0 | 3 |" in page and "| SARL | " in page
    ceiling_figure(rows, tmp_path / "f.png", success)
    assert (tmp_path / "f.png").stat().st_size > 1000


def test_an_unknown_page_is_a_one_line_error(capsys):
    assert main(["report", "ceilings"]) == 2
    assert "unknown report page 'ceilings'" in capsys.readouterr().err


def test_cached_only_searches_nothing(tmp_path):
    rows = ceiling_rows(TINY[:1], (0.0,), cache=tmp_path / "empty", progress=False, only_cached=True)
    assert rows[0]["ceiling"] is None and not (tmp_path / "empty").exists()
    assert "| 5 humans | 0 | 3 | not computed yet |" in ceiling_page(rows)
