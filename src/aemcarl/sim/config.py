"""Typed simulator configuration and its presets (see docs/protocol.md).

`crowdnav` reproduces CrowdNav's default `env.config` exactly, quirks included; `paper` is the
AEMCARL paper's setting (dt 0.2 s, 20 s limit). Every field can be overridden with
:func:`dataclasses.replace` or :func:`make_config`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from aemcarl.errors import ConfigError, unknown_name

OBSTACLE_SCENES = ("corridor", "doorway", "pillars", "circle_obstacles", "room", "obstacle_mix")
"""Scenarios with static obstacles (`aemcarl.sim.scenes`)."""
SCENARIOS = ("circle_crossing", "square_crossing", "mixed", "replay", "lively", *OBSTACLE_SCENES)
ORCA_BACKENDS = ("numba", "rvo2")
KINEMATICS = ("holonomic", "unicycle")
OUTCOME_ORDERS = ("timeout_first", "collision_first")


@dataclass(frozen=True)
class RewardConfig:
    """Reward of one step; `vanilla` is CrowdNav's, `adaptive` the AEMCARL paper's (Eq. 9-10)."""

    kind: str = "vanilla"
    """A registered reward: `vanilla`, `adaptive` or one added with `aemcarl.sim.rewards.register_reward`."""
    success_reward: float = 1.0
    """Reward on reaching the goal."""
    collision_penalty: float = -0.25
    """Reward on a robot-human collision."""
    discomfort_dist: float = 0.2
    """Clearance (m) below which a step counts as "in danger" and, in the vanilla reward, is penalised."""
    discomfort_penalty_factor: float = 0.5
    """Vanilla reward: (d_min - discomfort_dist) * factor * time_step when in danger."""
    beta: float = 2.0
    """Adaptive reward: weight of the collision probability."""
    sigma_xy: float = 2.0
    """Adaptive reward: std of the Gaussian in position."""
    sigma_theta: float = 2.0
    """Adaptive reward: std of the Gaussian in heading angle (rad)."""
    dt_agent: float = 0.4
    """Adaptive reward: look-ahead (s) of the robot's coverage disc, v_robot * dt_agent ahead."""
    dt_obstacle: float = 0.5
    """Adaptive reward: support radius of a human's distribution is v_human * dt_obstacle."""
    progress: float = 0.0
    """Reward per metre the step brings the robot closer to its goal along its route (`sim.route`: around
    static obstacles, straight on an open plane), added to any reward kind; 0 (the default and CrowdNav's)
    adds nothing. A dense signal for scenes where the sparse goal reward is rarely found."""

    def __post_init__(self) -> None:
        from aemcarl.sim.rewards import REWARDS  # the registry itself: plugins are valid here too

        REWARDS.check(self.kind)
        for name in ("discomfort_dist", "sigma_xy", "sigma_theta", "dt_agent", "dt_obstacle"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"reward.{name} must be > 0, got {getattr(self, name)!r}")
        if not 0 <= self.progress < float("inf"):
            raise ConfigError(f"reward.progress must be a finite number >= 0, got {self.progress!r}")


@dataclass(frozen=True)
class SimConfig:
    """Everything that defines an episode distribution and its dynamics. Units: m, s, rad."""

    time_step: float = 0.25
    """Simulation step dt (s)."""
    time_limit: float = 25.0
    """Episode limit (s) on CrowdNav's circle; CrowdNav times out once global time >= time_limit - 1. A circle
    widened for a large crowd stretches it in proportion (`episode_time_limit`)."""
    outcome_order: str = "timeout_first"
    """`timeout_first` (CrowdNav: a collision on the last step reads as timeout) or `collision_first`."""
    scenario: str = "circle_crossing"
    """Test scenario: circle_crossing, square_crossing, mixed, replay, lively (standing people and groups), or a
    scene with static obstacles: corridor, doorway, pillars, circle_obstacles, room, or obstacle_mix (each case
    one of those five, drawn from its seed) (`aemcarl.sim.scenes`)."""
    train_scenario: str = "circle_crossing"
    """Scenario of the train and val phases (CrowdNav's `train_val_sim`)."""
    human_num: int = 5
    """Number of humans (for `mixed`, the upper bound of its sampled count; with `human_num_min`, the largest)."""
    human_num_min: int | None = None
    """With a value, each episode's crowd size is drawn uniformly in [human_num_min, human_num] from its seed
    (`aemcarl.sim.scenarios.episode_crowd`; CrowdNav's placement stream is untouched), on padded batches."""
    circle_radius: float = 4.0
    """Radius (m) of the circle-crossing circle; also the robot's start/goal distance from the origin."""
    square_width: float = 10.0
    """Side (m) of the square-crossing square."""
    widen_circle: bool = True
    """Above 20 humans, widen the crossing circle to 0.25 m x humans (robot start and goal with it); up to 20
    humans the circle is `circle_radius` exactly. See `aemcarl.sim.scenarios.crossing_radius`."""
    placement_draws: int = 1_000_000_000
    """Most uniform draws CrowdNav's rejection rule may take to place one case's humans (~25 s here); past it
    the case is a `ScenarioError` naming what to change, where CrowdNav would draw on for hours (its train
    case 4415 at 20 humans was still drawing after 15 minutes, over 10 billion draws). Every val and test case
    up to 20 humans places well within it (`benchmarks/placement_draws.py`)."""
    randomize_attributes: bool = False
    """Draw each human's v_pref ~ U(0.5, 1.5) and radius ~ U(0.3, 0.5)."""
    human_radius: float = 0.3
    """Human radius (m) when attributes are not randomized."""
    human_v_pref: float = 1.0
    """Human preferred speed (m/s) when attributes are not randomized."""
    human_policy: str = "orca"
    """How humans move: orca, social_force, linear, mixed (ORCA seeing the robot, ORCA ignoring it and social
    force in one crowd) or a registered model (replay scenarios replay the recording)."""
    orca_backend: str = "numba"
    """ORCA implementation: `numba` (compiled, all envs in one call) or `rvo2` (the RVO2 library via pyrvo)."""
    robot_radius: float = 0.3
    """Robot radius (m)."""
    robot_v_pref: float = 1.0
    """Robot preferred (and maximum) speed (m/s)."""
    robot_visible: bool = False
    """Whether humans see the robot (it is one more agent in their ORCA)."""
    kinematics: str = "holonomic"
    """Robot kinematics: holonomic or unicycle."""
    speed_samples: int = 5
    """Speeds of the discrete action space."""
    rotation_samples: int = 16
    """Headings (holonomic) or rotations (unicycle) of the discrete action space."""
    recording: str | None = None
    """Replay scenario: a shipped recording name (eth_univ, ucy_zara01) or a path to an obsmat.txt."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """Reward configuration."""

    def __post_init__(self) -> None:
        if self.scenario not in SCENARIOS:
            raise unknown_name("scenario", self.scenario, SCENARIOS)
        if self.train_scenario not in SCENARIOS:
            raise unknown_name("train scenario", self.train_scenario, SCENARIOS)
        from aemcarl.sim.humans.base import HUMAN_MODELS

        HUMAN_MODELS.check(self.human_policy, human_policies())
        if self.orca_backend not in ORCA_BACKENDS:
            raise unknown_name("ORCA backend", self.orca_backend, ORCA_BACKENDS)
        if self.kinematics not in KINEMATICS:
            raise unknown_name("kinematics", self.kinematics, KINEMATICS)
        if self.outcome_order not in OUTCOME_ORDERS:
            raise unknown_name("outcome order", self.outcome_order, OUTCOME_ORDERS)
        if not isinstance(self.human_num, int) or isinstance(self.human_num, bool) or self.human_num < 0:
            raise ConfigError(f"human_num must be an integer >= 0, got {self.human_num!r}")
        if self.human_num_min is not None and not (
                isinstance(self.human_num_min, int) and 0 <= self.human_num_min <= self.human_num):
            raise ConfigError(f"human_num_min must be an integer in [0, human_num={self.human_num}], "
                              f"got {self.human_num_min!r}")
        for name in ("time_step", "time_limit", "human_radius", "human_v_pref", "robot_radius",
                     "robot_v_pref", "circle_radius", "square_width"):
            value = getattr(self, name)
            if not value > 0:
                raise ConfigError(f"{name} must be > 0, got {value!r}")
        if self.time_limit <= 1:
            raise ConfigError(f"time_limit must be > 1 s (episodes end at time_limit - 1), got {self.time_limit!r}")
        if not isinstance(self.placement_draws, int) or self.placement_draws < 1:
            raise ConfigError(f"placement_draws must be an integer >= 1, got {self.placement_draws!r}")
        if self.speed_samples < 1 or self.rotation_samples < 1:
            raise ConfigError("speed_samples and rotation_samples must be >= 1")
        if self.scenario == "replay" and self.recording is None:
            raise ConfigError("scenario 'replay' needs a recording: a shipped name (eth_univ, ucy_zara01) or a path")

    @classmethod
    def from_dict(cls, data: dict) -> SimConfig:
        """The config a manifest's `sim` section (``dataclasses.asdict``) describes; unknown keys raise."""
        fields = dict(data)
        reward = fields.pop("reward", None) or {}
        return make_config("crowdnav", reward=reward, **fields)

    @property
    def episode_time_limit(self) -> float:
        """The limit (s) episodes of this config end at: `time_limit`, stretched where a circle is widened.

        Scaled by R / circle_radius where a circle crossing's circle R is widened for the config's largest
        crowd (`human_num` > 20).
        The robot then keeps CrowdNav's time per metre of crossing: 30 humans widen the 4 m circle to
        7.5 m, so the paper preset's 20 s becomes 37.5 s, where 20 s would leave 5 s over the straight
        15 m walk and turn the row into a speed test. It applies where every episode the config draws is
        played on that circle (`scenario` and `train_scenario` both `circle_crossing`, or both `lively`,
        whose people and robot share it), for all of them: a mixed-size crowd of 5-30 humans gets it for
        every episode. Up to 20 humans the ratio is exactly 1, so CrowdNav's episodes and every earlier
        result are unchanged.
        """
        if not (self.scenario == self.train_scenario and self.scenario in WIDENED_SCENARIOS):
            return self.time_limit
        from aemcarl.sim.scenarios import crossing_radius

        radius = crossing_radius(self, self.human_num)
        return self.time_limit if radius == self.circle_radius else self.time_limit * radius / self.circle_radius

    @property
    def max_steps(self) -> int:
        """Upper bound on steps per episode (the timeout step included)."""
        return int(self.episode_time_limit / self.time_step) + 2


WIDENED_SCENARIOS = ("circle_crossing", "lively")
"""Scenarios played on the crossing circle, which widens above 20 humans (robot start and goal with it)."""


def human_policies() -> tuple[str, ...]:
    """Valid `human_policy` values: every registered human model but `replay` (the replay scenario's)."""
    from aemcarl.sim.humans.base import HUMAN_MODELS

    return tuple(name for name in HUMAN_MODELS.names() if name != "replay")


PRESETS: dict[str, SimConfig] = {
    "crowdnav": SimConfig(),
    "paper": SimConfig(time_step=0.2, time_limit=20.0, outcome_order="collision_first"),
}


def make_config(preset: str = "crowdnav", reward: dict | None = None, **overrides: object) -> SimConfig:
    """Return a preset with fields overridden; unknown presets or fields raise a one-line ConfigError."""
    if preset not in PRESETS:
        raise unknown_name("preset", preset, PRESETS)
    base = PRESETS[preset]
    names = {f.name for f in dataclasses.fields(SimConfig)}
    for key in overrides:
        if key not in names:
            raise unknown_name("config key", key, names)
    if reward:
        reward_names = {f.name for f in dataclasses.fields(RewardConfig)}
        for key in reward:
            if key not in reward_names:
                raise unknown_name("reward config key", key, reward_names)
        overrides["reward"] = dataclasses.replace(base.reward, **reward)
    return dataclasses.replace(base, **overrides)
