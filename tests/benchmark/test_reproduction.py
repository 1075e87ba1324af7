"""The reproduction page's verdicts: seeds counted, paired tests on the shared cases, claims held or not."""

import json

from aemcarl.benchmark.reproduction import CLAIMS, Claim, reproduction_page, seed_mean_difference, verdict
from aemcarl.benchmark.suite import load_suite
from aemcarl.cli import main


def _seeds(rate: float, count: int, cases: int = 200, shift: int = 0) -> list[dict[int, bool]]:
    return [{c: (c + 7 * s + shift) % 100 < 100 * rate for c in range(cases)} for s in range(count)]


def test_a_claim_is_reproduced_only_with_three_seeds_and_a_significant_paired_win():
    strong = {"aemcarl": {20: _seeds(0.8, 3)}, "sarl": {20: _seeds(0.5, 3)}}
    claim = Claim("beats SARL", "aemcarl", ("sarl",), target=0.74, crowds=(20,))
    assert verdict(claim, strong)[0] == "reproduced"
    weak = {"aemcarl": {20: _seeds(0.5, 3)}, "sarl": {20: _seeds(0.8, 3)}}
    result, evidence = verdict(claim, weak)
    assert result == "not reproduced" and any("aemcarl - sarl at 20 humans: -0.300" in e for e in evidence)
    assert verdict(claim, {"aemcarl": {20: _seeds(0.8, 1)}})[0] == "not testable here yet"
    assert verdict(claim, {"aemcarl": {20: _seeds(0.8, 3)}, "sarl": {20: _seeds(0.5, 1)}})[0] == "not testable here yet"
    diff, p = seed_mean_difference(_seeds(0.6, 3), _seeds(0.6, 3, shift=1))
    assert abs(diff) < 0.02 and p > 0.05


def test_the_page_from_a_results_folder(tmp_path):
    folder = tmp_path / "results"
    folder.mkdir()
    rows = [{"cell": f"{policy}|circle_crossing|{humans}|invisible", "policy": policy, "humans": humans, "case": c,
             "outcome": "success" if ok else "collision"}
            for policy, rate in (("aemcarl@0", 0.9), ("aemcarl@1", 0.8), ("aemcarl@2", 0.85), ("orca", 0.4))
            for humans in (5, 20) for c, ok in _seeds(rate, 1, 100)[0].items()]
    (folder / "episodes.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    page = reproduction_page(folder, [], None, "aemcarl report reproduction")
    assert "| ORCA | 0.43 / 0.57 / 10.93 | 0.400 |" in page
    assert "0.850 +- 0.050 (0.900 / 0.800 / 0.850)" in page and page.count("Verdict:") == len(CLAIMS)
    assert main(["report", "reproduction", "--results", str(tmp_path), "--out", str(tmp_path / "r.md")]) == 2
    assert main(["report", "reproduction", "--out", str(tmp_path / "s.md")]) == 0  # the shipped recorded rates
    assert "aemcarl_gru1" in (tmp_path / "s.md").read_text() or "GRU" in (tmp_path / "s.md").read_text()


def test_the_reproduction_suite_ships():
    suite = load_suite("reproduction")
    assert suite.cases == 500 and {"aemcarl@2", "aemcarl_gru3", "aemcarl_vanilla"} <= {p.name for p in suite.policies}
