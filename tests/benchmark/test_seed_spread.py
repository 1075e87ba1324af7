"""Benchmark tables give the spread of a policy played as several training seeds (NAME@SEED)."""

from aemcarl.benchmark.report import markdown_tables, seed_spread


def _row(policy, humans, success):
    return {"policy": policy, "humans": humans, "success_rate": success, "scenario": "circle_crossing",
            "recording": None, "visible": False, "success_rate_ci": [0.0, 1.0], "collision_rate": 0.0,
            "timeout_rate": 0.0, "nav_time": 10.0, "discounted_return": 0.3, "danger_frequency": 0.0,
            "min_separation": 0.2, "path_length": 9.0, "intrusion_share": 0.0, "jerk": 1.0}


def test_seeds_of_one_policy_give_mean_std_and_each_seed():
    rows = [_row(f"aemcarl@{s}", h, v) for s, vals in enumerate(((0.99, 0.6), (0.98, 0.5), (1.0, 0.7)))
            for h, v in zip((5, 20), vals, strict=True)] + [_row("sarl", 5, 0.98), _row("sarl", 20, 0.8)]
    lines = seed_spread(rows, [5, 20])
    assert lines[1].startswith("| method | seeds | 5 | 20 |")
    assert ("| AEMCARL | 0, 1, 2 | 0.990 +- 0.010 (0.990 / 0.980 / 1.000) | 0.600 +- 0.100 (0.600 / 0.500 / 0.700) |"
            in lines)
    assert not any("SARL" in line for line in lines)
    assert "across training seeds" in markdown_tables(rows)


def test_one_seed_is_no_spread():
    assert seed_spread([_row("aemcarl@0", 5, 0.99), _row("sarl", 5, 0.98)], [5]) == []


def test_each_human_model_of_a_crowd_axis_gets_its_own_tables():
    rows = [{**_row("sarl", h, v), "human_policy": model}
            for model, values in (("orca", (0.9, 0.7)), ("social_force", (0.8, 0.4))) for h, v in zip((5, 20), values,
                                                                                                  strict=True)]
    text = markdown_tables(rows)
    orca, social_force = text.split("### ")[1:]
    assert orca.startswith("circle_crossing, orca humans") and "| SARL | 0.900 | 0.700 |" in orca
    assert social_force.startswith("circle_crossing, social_force humans")
    assert "| SARL | 0.800 | 0.400 |" in social_force
