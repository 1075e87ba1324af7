"""Seeded cases against a literal transcription of CrowdNav's sequential draw loops."""

import numpy as np
import pytest

from aemcarl.errors import ConfigError
from aemcarl.sim import SimConfig, case_seed, sample_case


def crowdnav_reference(seed, cfg, scenario, human_num):
    """CrowdNav's generate_random_human_position, one draw at a time (global RNG replaced by one RandomState)."""
    rng = np.random.RandomState(seed)
    agents = [(0.0, -cfg.circle_radius, 0.0, cfg.circle_radius, cfg.robot_radius)]
    disc = cfg.reward.discomfort_dist

    def attrs():
        if cfg.randomize_attributes:
            v = rng.uniform(0.5, 1.5)
            return rng.uniform(0.3, 0.5), v
        return cfg.human_radius, cfg.human_v_pref

    def norm(x, y):
        return np.linalg.norm((x, y))

    def circle():
        r, v = attrs()
        while True:
            angle = rng.random() * np.pi * 2
            px = cfg.circle_radius * np.cos(angle) + (rng.random() - 0.5) * v
            py = cfg.circle_radius * np.sin(angle) + (rng.random() - 0.5) * v
            if not any(norm(px - a[0], py - a[1]) < r + a[4] + disc or norm(px - a[2], py - a[3]) < r + a[4] + disc
                       for a in agents):
                return (px, py, -px, -py, r, v)

    def square():
        r, v = attrs()
        sign = -1 if rng.random() > 0.5 else 1
        while True:
            px = rng.random() * cfg.square_width * 0.5 * sign
            py = (rng.random() - 0.5) * cfg.square_width
            if not any(norm(px - a[0], py - a[1]) < r + a[4] + disc for a in agents):
                break
        while True:
            gx = rng.random() * cfg.square_width * 0.5 * -sign
            gy = (rng.random() - 0.5) * cfg.square_width
            if not any(norm(gx - a[2], gy - a[3]) < r + a[4] + disc for a in agents):
                break
        return (px, py, gx, gy, r, v)

    if scenario == "mixed":
        static = rng.random() < 0.2
        prob = rng.random()
        static_table = {0: 0.05, 1: 0.2, 2: 0.2, 3: 0.3, 4: 0.1, 5: 0.15}
        table = static_table if static else {1: 0.3, 2: 0.3, 3: 0.2, 4: 0.1, 5: 0.1}
        for key, value in sorted(table.items()):
            if prob - value <= 0:
                human_num = key
                break
            prob -= value
        if static:
            if human_num == 0:
                return np.array([[0, -10, 0, -10, cfg.human_radius, cfg.human_v_pref]], dtype=float)
            for _ in range(human_num):
                r = cfg.human_radius
                sign = -1 if rng.random() > 0.5 else 1
                while True:
                    px = rng.random() * 4 * 0.5 * sign
                    py = (rng.random() - 0.5) * 8
                    if not any(norm(px - a[0], py - a[1]) < r + a[4] + disc for a in agents):
                        break
                agents.append((px, py, px, py, r, cfg.human_v_pref))
        else:
            for i in range(human_num):
                agents.append(circle() if i < 2 else square())
    else:
        for _ in range(human_num):
            agents.append(circle() if scenario == "circle_crossing" else square())
    return np.array([a[:4] + (a[4],) + ((a[5],) if len(a) > 5 else ()) for a in agents[1:]])


def test_design_reference_positions():
    cfg = SimConfig()
    assert np.allclose(sample_case(case_seed("test", 0), cfg).humans[0, :2], [-2.66256, -2.83799], atol=5e-6)
    assert np.allclose(sample_case(case_seed("val", 0), cfg).humans[0, :2], [-3.59815, -1.10491], atol=5e-6)


@pytest.mark.parametrize("scenario", ["circle_crossing", "square_crossing"])
@pytest.mark.parametrize("human_num,randomize", [(5, False), (20, False), (10, True)])
def test_matches_sequential_crowdnav_draws(scenario, human_num, randomize):
    cfg = SimConfig(randomize_attributes=randomize)
    for seed in (0, 1000, 1234, 2000):
        ours = sample_case(seed, cfg, scenario=scenario, human_num=human_num).humans
        ref = crowdnav_reference(seed, cfg, scenario, human_num)
        np.testing.assert_array_equal(ours, ref)


@pytest.mark.parametrize("randomize", [False, True])
def test_mixed_matches_sequential_crowdnav_draws(randomize):
    cfg = SimConfig(randomize_attributes=randomize)
    counts = set()
    for seed in range(80):
        ours = sample_case(seed, cfg, scenario="mixed").humans
        np.testing.assert_array_equal(ours, crowdnav_reference(seed, cfg, "mixed", 5))
        counts.add(len(ours))
    assert len(counts) >= 4  # static and dynamic draws both exercised


def test_case_seed_ranges():
    assert case_seed("val", 99) == 99 and case_seed("test", 0) == 1000 and case_seed("train", 0) == 2000
    with pytest.raises(ConfigError, match="out of range for phase 'test'"):
        case_seed("test", 500)
    with pytest.raises(ConfigError, match="unknown phase 'tset'.*did you mean 'test'"):
        case_seed("tset", 0)


def test_placement_past_its_draw_bound_is_a_one_line_error_naming_what_to_change():
    from aemcarl.errors import ScenarioError
    from aemcarl.sim import make_config
    from aemcarl.sim.scenarios import case_seed, sample_case

    cfg = make_config("crowdnav", human_num=15, placement_draws=1000)  # train case 444 needs 12,117 draws
    with pytest.raises(ScenarioError, match=r"could not place 15 humans \(seed 2444, \d+ placed\) within "
                                            r"placement_draws=1,000 draws.*larger circle \(circle_radius, now 4 m\)"):
        sample_case(case_seed("train", 444), cfg)
    assert len(sample_case(case_seed("train", 444), make_config("crowdnav", human_num=15)).humans) == 15


def test_a_slow_placement_warns_once(monkeypatch):
    from aemcarl.sim import make_config, scenarios

    monkeypatch.setattr(scenarios, "SLOW_PLACEMENT_DRAWS", 100)
    with pytest.warns(scenarios.SlowPlacementWarning, match="placing 15 humans for seed 2444") as caught:
        scenarios.sample_case(2444, make_config("crowdnav", human_num=15))
    assert len(caught) == 1


def test_large_crowds_widen_the_circle_and_small_ones_keep_crowdnavs():
    from aemcarl.sim import make_config
    from aemcarl.sim.scenarios import crossing_radius, sample_case

    cfg = make_config("crowdnav", human_num=30)
    assert crossing_radius(cfg, 20) == 4.0 and crossing_radius(cfg, 30) == 7.5
    case = sample_case(1000, cfg)
    assert len(case.humans) == 30 and case.robot[1] == -7.5 and case.robot[3] == 7.5
    radii = np.hypot(case.humans[:, 0], case.humans[:, 1])
    assert np.all(np.abs(radii - 7.5) <= 0.75)  # on the widened circle, +-0.5 m noise per axis
    kept = make_config("crowdnav", human_num=30, widen_circle=False, placement_draws=2_000_000)
    with pytest.raises(Exception, match="could not place 30 humans"):
        sample_case(1000, kept)


def test_a_widened_circle_stretches_the_time_limit_and_crowdnavs_keeps_it():
    from aemcarl.sim import CrowdSim, Event, make_config, sample_episode

    assert make_config("paper", human_num=20).episode_time_limit == 20.0  # CrowdNav's circle: unchanged
    wide = make_config("paper", human_num=30)
    assert wide.episode_time_limit == 37.5 and wide.max_steps == int(37.5 / 0.2) + 2  # 20 s x 7.5 m / 4 m
    assert make_config("paper", human_num=30, widen_circle=False).episode_time_limit == 20.0
    assert make_config("paper", human_num=30, scenario="square_crossing").episode_time_limit == 20.0
    lively = make_config("paper", human_num=30, scenario="lively", train_scenario="lively")
    assert lively.episode_time_limit == 37.5  # the lively crowd shares the widened circle, robot included
    assert make_config("paper", human_num=20, scenario="lively", train_scenario="lively").episode_time_limit == 20.0
    sim = CrowdSim(wide, batch_size=1)
    sim.reset([sample_episode(wide, "test", 0)[1]])
    events = []
    while not events or events[-1] in (Event.NOTHING, Event.DANGER):  # a robot that stands still
        events.append(sim.step(np.zeros((1, 2))).event[0])
        assert len(events) < wide.max_steps
    before_last_step = sim.state.time[0] - 0.2
    assert events[-1] == Event.TIMEOUT and 36.5 - 1e-9 <= before_last_step < 36.5 + 0.2  # time >= 37.5 - 1
