import json
import math
from pathlib import Path

import numpy as np
import pytest

from aemcarl.benchmark import compare, load_suite, play, write_report
from aemcarl.benchmark.compare import mean_test, rate_test
from aemcarl.benchmark.execute import EPISODES_FILE, EpisodeLog
from aemcarl.benchmark.report import markdown_tables, summarize_cells
from aemcarl.benchmark.suite import SHIPPED_SUITES, suite_from_dict
from aemcarl.errors import ConfigError

TINY = {"name": "tiny", "preset": "paper", "cases": 6, "policies": ["orca", "sarl"], "humans": [5],
        "visible": [False]}


@pytest.mark.parametrize("name", SHIPPED_SUITES)
def test_shipped_suites_load(name):
    suite = load_suite(name)
    assert suite.cells() and suite.cases >= 1
    from aemcarl.cli import build_parser

    benchmark = build_parser()._subparsers._group_actions[0].choices["benchmark"]  # the CLI names it
    assert name in next(a for a in benchmark._actions if "--suite" in a.option_strings).help


@pytest.mark.parametrize("path", sorted(str(p) for p in (Path(__file__).parents[2] / "benchmarks").rglob("*.toml")))
def test_the_experiment_suites_in_benchmarks_load(path):
    """The suite files of benchmarks/ (the teacher experiment, the at-fault pass) stay valid suites.

    A suite of checkpoints trained into a local run folder (`runs/...`, never committed) may only lack those.
    """
    try:
        suite = load_suite(path)
    except ConfigError as exc:
        assert "no checkpoint at 'runs/" in str(exc)
        return
    assert suite.cells() and suite.cases >= 1


def test_the_fault_pass_is_the_paper_suite_on_fewer_cases():
    halves = [load_suite(str(Path(__file__).parents[2] / f"benchmarks/fault/paper_{v}.toml"))
              for v in ("invisible", "visible")]
    paper = load_suite("paper")
    assert all(h.policy_names() == paper.policy_names() and h.preset == "paper" and h.cases == 100 for h in halves)
    assert {(c.humans, c.visible) for h in halves for c in h.cells()} == {(c.humans, c.visible) for c in paper.cells()}


def test_paper_suite_is_the_paper_protocol():
    suite = load_suite("paper")
    assert suite.preset == "paper" and suite.phase == "test" and suite.cases == 500
    assert {c.humans for c in suite.cells()} == {5, 10, 15, 20} and {c.visible for c in suite.cells()} == {False, True}
    assert "orca" in suite.policy_names() and "aemcarl" in suite.policy_names()


@pytest.mark.parametrize(("change", "message"), [
    ({"colour": 1}, "suite 'tiny': unknown key 'colour'"),
    ({"policies": ["sarl", "sarll"]}, "suite 'tiny': unknown policy 'sarll'"),
    ({"preset": "fast"}, "suite 'tiny': unknown preset 'fast'"),
    ({"cases": 501}, "case 500 is out of range for phase 'test'"),
    ({"scenarios": ["replay"]}, "needs recordings"),
])
def test_bad_suites_are_one_line_errors(change, message):
    with pytest.raises(ConfigError, match=message):
        suite_from_dict({**TINY, **change})


def test_a_missing_suite_file_is_a_clear_error():
    with pytest.raises(ConfigError, match="suite 'nowhere.toml' not found"):
        load_suite("nowhere.toml")


def test_cells_are_the_product_of_the_axes():
    suite = suite_from_dict({**TINY, "humans": [5, 10], "visible": [False, True]})
    assert len(suite.cells()) == 2 * 2 * 2
    replay = suite_from_dict({**TINY, "scenarios": ["replay"], "recordings": ["eth_univ", "ucy_zara01"]})
    assert [c.recording for c in replay.cells()] == ["eth_univ", "ucy_zara01"] * 2
    assert all(c.humans is None for c in replay.cells())


def summaries(out):
    return [{k: v for k, v in row.items()} for row in json.loads((out / "summary.json").read_text())["cells"]]


def run(suite, out, **kwargs):
    log, seconds = play(suite, out, show_progress=False, chunk=3, **kwargs)
    write_report(out, suite, log, [{"seconds": seconds, "workers": kwargs.get("workers", 1), "backend": "local",
                                    "episodes": len(log.rows)}], render=False)
    return log


def test_workers_give_the_same_records_as_one_process(tmp_path):
    suite = suite_from_dict(TINY)
    one = run(suite, tmp_path / "one")
    two = run(suite, tmp_path / "two", workers=2)
    assert one.rows == two.rows and len(one.rows) == 2 * 6
    assert summaries(tmp_path / "one") == summaries(tmp_path / "two")
    for name in ("summary.csv", "tables.md", "figures/success_vs_humans.png"):
        assert (tmp_path / "one" / name).is_file() or name.endswith(".png")  # one crowd size: no curve to draw


def _played_and_empty(tmp_path, name):
    """A finished TINY run, its episode lines, and an empty results folder `name` to damage them into."""
    suite = suite_from_dict(TINY)
    full = run(suite, tmp_path / "full")
    out = tmp_path / name
    out.mkdir()
    return suite, full, out, (tmp_path / "full" / EPISODES_FILE).read_text().splitlines(keepends=True)


def test_resuming_a_killed_benchmark_neither_duplicates_nor_drops(tmp_path):
    suite, full, out, lines = _played_and_empty(tmp_path, "killed")
    (out / EPISODES_FILE).write_text("".join(lines[:5]) + lines[5][:17])  # five episodes and a torn line
    from aemcarl.benchmark.execute import CorruptRecordWarning

    with pytest.warns(CorruptRecordWarning, match=f"{EPISODES_FILE}:6: not JSON"):
        resumed = run(suite, out)
    text = (out / EPISODES_FILE).read_text().splitlines()
    keys = [(json.loads(line)["cell"], json.loads(line)["case"]) for line in text]
    assert len(keys) == len(set(keys)) == 12
    assert resumed.rows == full.rows
    assert summaries(out) == summaries(tmp_path / "full")


def test_ray_gives_the_same_summaries_as_local_workers(tmp_path):
    pytest.importorskip("ray")
    suite = suite_from_dict(TINY)
    run(suite, tmp_path / "local", workers=2)
    log, seconds = play(suite, tmp_path / "ray", workers=2, use_ray=True, show_progress=False, chunk=3)
    write_report(tmp_path / "ray", suite, log, [{"seconds": seconds, "workers": 2, "backend": "ray",
                                                 "episodes": len(log.rows)}], render=False)
    assert summaries(tmp_path / "ray") == summaries(tmp_path / "local")


def test_tables_and_comparison_of_a_run_with_itself(tmp_path):
    suite = suite_from_dict(TINY)
    log = run(suite, tmp_path / "a")
    rows = summarize_cells(suite, log)
    text = markdown_tables(rows)
    assert "| ORCA |" in text and "| SARL |" in text and "0.43 / 0.57 / 10.93 / 0.00" in text
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    diffs = compare(summary, summary)
    assert diffs and not any(d["significant"] for d in diffs)
    assert all(d["difference"] == 0 or d["difference"] != d["difference"] for d in diffs)


def test_significance_tests_on_known_values():
    assert rate_test(50, 100, 50, 100) == pytest.approx(1.0)
    assert rate_test(40, 100, 60, 100) == pytest.approx(0.004678, abs=1e-5)  # z = 2.8284
    assert mean_test(1.0, [0.9, 1.1], 1.0, [0.8, 1.2]) == pytest.approx(1.0)
    assert mean_test(0.0, [-0.1, 0.1], 0.3, [0.2, 0.4]) < 0.001


def test_episode_log_skips_repeated_episodes(tmp_path):
    log = EpisodeLog(tmp_path / EPISODES_FILE)
    row = {"cell": "orca|circle_crossing|5|invisible", "case": 3, "outcome": "success"}
    assert log.add(row) and not log.add(dict(row))
    log.close()
    assert len((tmp_path / EPISODES_FILE).read_text().splitlines()) == 1


def test_ray_missing_is_a_clear_error(tmp_path, monkeypatch):
    import sys

    from aemcarl.errors import DependencyNotInstalled

    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    with pytest.raises(DependencyNotInstalled, match=r"pip install 'aemcarl\[ray\]'"):
        play(suite_from_dict(TINY), tmp_path, use_ray=True, show_progress=False)


def test_a_results_folder_of_another_suite_is_refused(tmp_path, capsys):
    from aemcarl.cli import main

    (tmp_path / "suite.json").write_text(json.dumps({"name": "paper"}))
    (tmp_path / "episodes.jsonl").write_text('{"cell": "orca|circle_crossing|5|invisible", "case": 0}\n')  # its work
    assert main(["benchmark", "--suite", "quick", "--out", str(tmp_path), "--no-progress"]) == 2
    assert "holds another suite" in capsys.readouterr().err


def test_a_suite_with_added_or_dropped_policies_goes_on_in_its_folder(tmp_path, capsys):
    """The old policies' episodes are kept, a new one's cells played, a dropped one's left out of the tables; any
    other change (another order, other cases, a name with other settings) is refused."""
    from aemcarl.cli import main

    def suite_file(name, policies, cases=4):
        path = tmp_path / f"{name}.toml"
        listed = policies if isinstance(policies, str) else json.dumps(policies)  # a string: TOML as written
        path.write_text(f'name = "grow"\npreset = "paper"\ncases = {cases}\npolicies = {listed}\n'
                        'humans = [5]\nvisible = [false]\n')
        return str(path)

    out = tmp_path / "results"
    args = ["--out", str(out), "--no-progress", "--no-render"]
    assert main(["benchmark", "--suite", suite_file("one", ["orca"]), *args]) == 0
    first = (out / EPISODES_FILE).read_text()
    assert main(["benchmark", "--suite", suite_file("two", ["orca", "linear"]), *args]) == 0
    assert "adds linear" in capsys.readouterr().out
    rows = [json.loads(line) for line in (out / EPISODES_FILE).read_text().splitlines()]
    assert (out / EPISODES_FILE).read_text().startswith(first)  # nothing replayed
    assert sorted(row["policy"] for row in rows) == ["linear"] * 4 + ["orca"] * 4
    for changed in (suite_file("swap", ["linear", "orca"]), suite_file("more", ["orca", "linear"], cases=5),
                    suite_file("renamed", '["orca", {name = "linear", policy = "orca"}]')):
        assert main(["benchmark", "--suite", changed, *args]) == 2
        assert "holds another suite" in capsys.readouterr().err
    kept = (out / EPISODES_FILE).read_text()
    assert main(["benchmark", "--suite", suite_file("drop", ["linear"]), *args]) == 0  # orca dropped: nothing played
    assert "drops orca (their episodes stay in the folder, out of its tables)" in capsys.readouterr().out
    assert (out / EPISODES_FILE).read_text() == kept
    assert [row["policy"] for row in json.loads((out / "summary.json").read_text())["cells"]] == ["linear"]


def test_only_plays_the_named_policies_and_a_later_run_the_rest(tmp_path, capsys):
    """`--only` plays one policy's cells of the suite now; the folder keeps the whole suite, and a run without
    it plays the others and replays nothing."""
    from aemcarl.cli import main

    suite = tmp_path / "two.toml"
    suite.write_text('name = "two"\npreset = "paper"\ncases = 3\npolicies = ["orca", "linear"]\nhumans = [5]\n'
                     'visible = [false]\n')
    args = ["benchmark", "--suite", str(suite), "--out", str(tmp_path / "r"), "--no-progress", "--no-render"]
    assert main([*args, "--only", "linear"]) == 0
    log = tmp_path / "r" / EPISODES_FILE
    first = log.read_text()
    assert {json.loads(line)["policy"] for line in first.splitlines()} == {"linear"}
    assert json.loads((tmp_path / "r" / "suite.json").read_text())["policies"] == ["orca", "linear"]
    assert main(args) == 0
    assert log.read_text().startswith(first) and len(log.read_text().splitlines()) == 6
    assert main([*args, "--only", "sarl"]) == 2
    assert "--only sarl: not a policy of suite 'two' (its policies: orca, linear)" in capsys.readouterr().err


def test_failures_are_drawn_from_the_log(tmp_path):
    """The first failed cases of each cell at the render crowd, one figure per cell; none where all succeed."""
    from aemcarl.benchmark.report import failed_cases

    suite = suite_from_dict({**TINY, "policies": ["linear", "orca"], "humans": [5, 10],
                             "render": {"humans": 5, "failures": 2, "gif": False}})
    log = run(suite, tmp_path)
    chosen = failed_cases(suite, log)
    assert chosen and all(cell.humans == 5 and 1 <= len(cases) <= 2 for cell, cases in chosen)
    for cell, cases in chosen:
        outcomes = {r.case: r.outcome for r in log.records(cell)}
        assert all(outcomes[case] != "success" for case in cases)
        assert cases == sorted(case for case, outcome in outcomes.items() if outcome != "success")[:2]
    written = write_report(tmp_path, suite, log, [], render=True)
    assert sorted(p.name for p in written["failures"]) == sorted(
        cell.key.replace("|", "_") + ".png" for cell, _ in chosen)
    assert all(p.stat().st_size > 0 for p in written["failures"])
    animated = suite_from_dict({**TINY, "policies": ["linear"], "humans": [5],
                                "render": {"cases": [], "humans": 5, "failures": 1}})
    log = run(animated, tmp_path / "gif")
    (cell, _), = failed_cases(animated, log)
    drawn = write_report(tmp_path / "gif", animated, log, [], render=True)["failures"]
    assert sorted(p.name for p in drawn) == [cell.key.replace("|", "_") + ".gif", cell.key.replace("|", "_") + ".png"]
    for bad in (-1, True, 1.5):
        with pytest.raises(ConfigError, match="failures must be a whole number"):
            suite_from_dict({**TINY, "render": {"failures": bad}})


def test_episodes_of_other_weights_are_replayed(tmp_path):
    from aemcarl.benchmark.execute import weights_fingerprint

    suite = suite_from_dict(TINY)
    run(suite, tmp_path)
    path = tmp_path / EPISODES_FILE
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    for row in rows:
        if row["policy"] == "sarl":
            row["weights"] = "0123456789ab"  # as if an older sarl checkpoint had played them
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    log = run(suite, tmp_path)
    assert len(log.rows) == 12
    assert {r["weights"] for r in log.rows.values() if r["policy"] == "sarl"} == {weights_fingerprint("sarl")}
    assert all(r["weights"] is None for r in log.rows.values() if r["policy"] == "orca")


def test_episodes_among_walls_played_under_other_wall_rules_are_replayed_and_no_others(tmp_path):
    """A change of the planners' wall rules replays a learned policy's episodes in scenes with walls only."""
    from aemcarl.benchmark.execute import cell_fingerprint, weights_fingerprint
    from aemcarl.policies.base import WALL_RULES

    suite = suite_from_dict({**TINY, "cases": 2, "scenarios": ["circle_crossing", "corridor"]})
    run(suite, tmp_path)
    path = tmp_path / EPISODES_FILE
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    sarl = weights_fingerprint("sarl")
    assert {(r["scenario"], r["weights"]) for r in rows if r["policy"] == "sarl"} == {
        ("circle_crossing", sarl), ("corridor", f"{sarl}+walls{WALL_RULES}")}
    for row in rows:
        if row["policy"] == "sarl":
            row["weights"] = sarl  # as if played before the rules had a version: corridor stale, open plane not
            row["outcome"] = "stale"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    log = run(suite, tmp_path)
    after = {(r["scenario"], r["outcome"] == "stale") for r in log.rows.values() if r["policy"] == "sarl"}
    assert after == {("circle_crossing", True), ("corridor", False)}
    assert all(r["weights"] == cell_fingerprint(None, r["scenario"]) is None
               for r in log.rows.values() if r["policy"] == "orca")


def test_a_corrupt_record_is_skipped_with_a_warning_naming_its_line_then_replayed(tmp_path):
    from aemcarl.benchmark.execute import CorruptRecordWarning

    suite, full, out, lines = _played_and_empty(tmp_path, "corrupt")
    lines[2] = "{\"cell\": 17, \"case\": \"x\"}\n"  # valid JSON, not a record
    lines[4] = "\x00\x13garbage\n"
    (out / EPISODES_FILE).write_text("".join(lines))
    with pytest.warns(CorruptRecordWarning) as caught:  # no `match`: pytest re-emits the warnings it leaves
        resumed = run(suite, out)
    messages = [str(w.message) for w in caught]
    assert any(f"{EPISODES_FILE}:3: not an episode record" in m for m in messages)
    assert any(f"{EPISODES_FILE}:5: not JSON" in m for m in messages)
    assert resumed.rows == full.rows and summaries(out) == summaries(tmp_path / "full")


def test_a_benchmark_killed_at_random_moments_resumes_to_the_same_records(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    import numpy as np

    suite_file = tmp_path / "tiny.toml"
    suite_file.write_text('name = "tiny"\npreset = "paper"\ncases = 24\npolicies = ["orca", "sarl"]\n'
                          'humans = [5]\nvisible = [false]\n')
    command = [sys.executable, "-m", "aemcarl.cli", "benchmark", "--suite", str(suite_file), "--workers", "1",
               "--chunk", "4", "--no-progress", "--no-render"]
    start = time.perf_counter()
    subprocess.run([*command, "--out", str(tmp_path / "whole")], check=True, capture_output=True)
    whole = time.perf_counter() - start
    out = tmp_path / "killed"
    rng = np.random.default_rng(11)
    kills = 0
    for _ in range(3):
        child = subprocess.Popen([*command, "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 env={**os.environ})
        try:
            child.wait(timeout=float(rng.uniform(0.4, 0.9)) * whole)
        except subprocess.TimeoutExpired:
            child.send_signal(signal.SIGKILL)
            child.wait()
            kills += 1
    subprocess.run([*command, "--out", str(out)], check=True, capture_output=True)
    assert kills >= 1
    read = [json.loads(line) for line in (out / EPISODES_FILE).read_text().splitlines()]
    keys = [(row["cell"], row["case"]) for row in read]
    assert len(keys) == len(set(keys)) == 2 * 24
    assert summaries(out) == summaries(tmp_path / "whole")


def test_paired_tests_on_known_values():
    from aemcarl.benchmark.compare import mcnemar_exact, paired_bootstrap

    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(5, 5) == pytest.approx(1.0)
    assert mcnemar_exact(0, 10) == pytest.approx(2 / 1024)  # ten discordant pairs, all one way
    assert mcnemar_exact(2, 12) == pytest.approx(0.01294, abs=1e-5)
    from aemcarl.benchmark.compare import paired_success_difference

    a = {case: case < 12 for case in range(20)}  # 12 successes; B: cases 10-19 and a case A never played
    b = {case: case >= 10 for case in range(1, 21)}
    diff, p = paired_success_difference(a, b)  # common cases 1..19: A alone 1-9, B alone 12-19
    assert diff == pytest.approx((9 - 8) / 19) and p == pytest.approx(mcnemar_exact(9, 8))
    assert paired_success_difference({0: True}, {1: True}) is None
    rng = np.random.default_rng(0)
    a = rng.normal(10, 1, (200, 1))
    assert paired_bootstrap(a, a + 0.5, lambda r: float(r[:, 0].mean())) < 0.001
    assert paired_bootstrap(a, a + rng.normal(0, 0.01, a.shape), lambda r: float(r[:, 0].mean())) > 0.05


def test_compare_pairs_the_cases_of_two_results_folders(tmp_path, capsys):
    from aemcarl.cli import main

    suite = suite_from_dict(TINY)
    run(suite, tmp_path / "a")
    run(suite, tmp_path / "b")
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["test"] for r in rows} == {"McNemar exact", "paired bootstrap"}
    assert all(r["difference"] == 0 and not r["significant"] for r in rows if math.isfinite(r["difference"]))
    assert {r["pairs"] for r in rows if r["metric"] == "success_rate"} == {6}
    from aemcarl.benchmark.compare import case_successes

    by_case = case_successes(tmp_path / "a")  # what the paired tables of scripts/ read
    logged = [json.loads(line) for line in (tmp_path / "a" / EPISODES_FILE).read_text().splitlines()]
    assert sum(len(cases) for cases in by_case.values()) == len(logged)
    assert all(by_case[(r["policy"], r["humans"])][r["case"]] == (r["outcome"] == "success") for r in logged)


def test_paired_compare_counts_wall_hits_apart_in_scenes_with_walls_only():
    from aemcarl.benchmark.compare import compare_paired

    def rows(scene: str, walls: list[bool]) -> list[dict]:
        return [{"cell": f"sarl|{scene}|10|invisible", "scenario": scene, "case": case, "steps": 10,
                 "outcome": "collision" if wall else "success", "obstacle_collision": wall, "time": 9.0,
                 "path_length": 9.0, "discounted_return": 0.5, "jerk": 1.0, "danger_steps": 0,
                 "intrusion_steps": 0} for case, wall in enumerate(walls)]

    before, after = [True] * 8 + [False] * 12, [False] * 20  # eight wall hits gone, case by case
    wall = next(r for r in compare_paired(rows("corridor", before), rows("corridor", after))
                if r["metric"] == "collision_obstacle_rate")
    assert (wall["a"], wall["b"], wall["pairs"]) == (0.4, 0.0, 20) and wall["p"] == pytest.approx(2 * 0.5 ** 8)
    assert "collision_obstacle_rate" not in {r["metric"] for r in compare_paired(rows("circle_crossing", before),
                                                                               rows("circle_crossing", after))}


def test_the_paired_readers_skip_a_half_written_line_and_never_rewrite_a_live_folder(tmp_path):
    """A report read beside a benchmark still appending: the half-written last line is left out with a
    warning, the file stays byte for byte (the writer's handle would otherwise point at a replaced file)."""
    from aemcarl.benchmark.compare import case_successes
    from aemcarl.benchmark.execute import CorruptRecordWarning

    run(suite_from_dict(TINY), tmp_path / "a")
    file = tmp_path / "a" / EPISODES_FILE
    whole = file.read_text()
    file.write_text(whole + whole.splitlines()[0][:40])  # a writer mid-line
    before = file.read_bytes()
    with pytest.warns(CorruptRecordWarning, match=f"{EPISODES_FILE}:{len(whole.splitlines()) + 1}: not JSON"):
        by_case = case_successes(tmp_path / "a", key=lambda row: row["cell"] if row["case"] % 2 == 0 else None)
    assert file.read_bytes() == before
    logged = [json.loads(line) for line in whole.splitlines()]
    assert by_case == {cell: {r["case"]: r["outcome"] == "success" for r in logged
                              if r["cell"] == cell and r["case"] % 2 == 0} for cell in {r["cell"] for r in logged}}


def test_a_results_page_keeps_the_sections_other_commands_wrote(tmp_path):
    from aemcarl.benchmark import write_results_page

    suite = suite_from_dict(TINY)
    run(suite, tmp_path / "a")
    page = tmp_path / "docs" / "results.md"
    write_results_page(page, tmp_path / "a", suite, "aemcarl benchmark ...")
    assert "| ORCA |" in page.read_text() and "<!--" not in page.read_text()
    section = "<!-- extra table: python make_extra.py -->\n| a | b |\n<!-- end extra table -->"
    page.write_text(page.read_text().replace("## Figures", section + "\n\n## Figures"))
    write_results_page(page, tmp_path / "a", suite, "aemcarl benchmark ...")
    text = page.read_text()
    assert text.count(section) == 1 and text.index("| ORCA |") < text.index(section) < text.index("## Figures")


def test_the_workers_of_a_killed_benchmark_exit(tmp_path):
    """Killed mid-run, a benchmark leaves no process behind playing or waiting for nobody."""
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    code = (
        "import multiprocessing, os, signal, sys, threading, time\n"
        "from pathlib import Path\n"
        "from aemcarl.benchmark import play\n"
        "from aemcarl.benchmark.suite import suite_from_dict\n"
        "def kill_when_playing(out):\n"
        "    while not (out / 'episodes.jsonl').is_file() or not (out / 'episodes.jsonl').read_text():\n"
        "        time.sleep(0.1)\n"
        "    print(' '.join(str(p.pid) for p in multiprocessing.active_children()), flush=True)\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
        "if __name__ == '__main__':\n"
        "    out = Path(sys.argv[1])\n"
        "    threading.Thread(target=kill_when_playing, args=(out,), daemon=True).start()\n"
        "    suite = suite_from_dict({'name': 'long', 'preset': 'paper', 'cases': 400, 'policies': ['orca'],\n"
        "                             'humans': [5], 'visible': [False]})\n"
        "    play(suite, out, workers=2, chunk=2, show_progress=False)\n"
    )
    parent = subprocess.run([sys.executable, "-c", code, str(tmp_path / "out")], capture_output=True, text=True,
                            timeout=300)
    assert parent.returncode == -signal.SIGKILL, parent.stderr
    children = [Path(f"/proc/{pid}/status") for pid in parent.stdout.split()]
    assert len(children) >= 3  # the row queue's manager and two workers

    def alive(status):
        return status.exists() and "\nState:\tZ" not in status.read_text()

    deadline = time.monotonic() + 30
    while any(alive(s) for s in children) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(alive(s) for s in children)


def test_a_folder_whose_first_run_played_nothing_takes_the_corrected_suite(tmp_path):
    from aemcarl.cli import main

    suite = tmp_path / "s.toml"
    body = 'name = "s"\npreset = "paper"\ncases = 2\npolicies = [{{name = "x", policy = "{}"}}]\nhumans = [2]\n' \
           'scenarios = ["circle_crossing"]\nvisible = [false]\n'
    suite.write_text(body.format("sarl_papr"))  # a typo: refused before anything is played
    assert main(["benchmark", "--suite", str(suite), "--out", str(tmp_path / "r"), "--no-render"]) == 2
    (tmp_path / "r").mkdir(exist_ok=True)
    (tmp_path / "r" / "suite.json").write_text('{"name": "s", "policies": ["orca"]}')  # left by a failed run
    (tmp_path / "r" / "episodes.jsonl").write_text("")
    suite.write_text(body.format("linear"))
    assert main(["benchmark", "--suite", str(suite), "--out", str(tmp_path / "r"), "--no-render",
                 "--no-progress"]) == 0


def test_every_method_of_a_figure_is_told_apart_and_only_aemcarl_is_red():
    from aemcarl.benchmark.report import AEMCARL_RED, line_style

    policies = ["sarl", "lstm_rl", "rgl_linear", "aemcarl", *(f"method{i}" for i in range(10))]  # 14 methods
    styles = [line_style(p, policies) for p in policies]
    assert len({(str(s["color"]), s["marker"]) for s in styles}) == len(policies)
    assert [p for p, s in zip(policies, styles, strict=True) if s["color"] == AEMCARL_RED] == ["aemcarl"]
    assert max(styles, key=lambda s: s["zorder"]) is styles[policies.index("aemcarl")]  # drawn on top
