"""Typed training configuration and its presets: CrowdNav's schedule, changes listed in `aemcarl.train.trainer`."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from aemcarl.errors import ConfigError, unknown_name

OPTIMIZERS = ("sgd", "adam")
TEACHERS = ("orca", "ceiling", "ceiling_orca")
"""Who demonstrates in imitation: CrowdNav's ORCA robot, the clairvoyant planner (non-reactive settings), or
both (`ceiling_orca`: even demonstrations the planner's, odd ones ORCA's, collisions included)."""
DEVICES = ("cpu", "cuda")


@dataclass(frozen=True)
class ImitationConfig:
    """Imitation learning from ORCA demonstrations (CrowdNav: 3000 episodes, 50 epochs, SGD lr 0.01)."""

    episodes: int = 3000
    """Demonstration episodes (only successes and collisions are kept, as in CrowdNav)."""
    epochs: int = 50
    """Passes over the demonstrations."""
    learning_rate: float = 0.01
    """SGD (momentum 0.9) learning rate of the imitation phase."""
    safety_space: float = 0.15
    """Extra radius (m) of the demonstrating ORCA robot (CrowdNav: 0.15 when the robot is invisible); for the
    `ceiling` teacher the clearance its plans keep at every step."""
    teacher: str = "orca"
    """`orca` (CrowdNav), `ceiling`: the clairvoyant planner's earliest collision-free arrivals, verified
    (ORCA's own demonstrations collide in about half of the 5-human cases), or `ceiling_orca`: the two
    alternating, so the value also sees collisions (the planner's demonstrations hold none)."""

    def __post_init__(self) -> None:
        if self.teacher not in TEACHERS:
            raise unknown_name("imitation teacher", self.teacher, TEACHERS)


@dataclass(frozen=True)
class RLConfig:
    """Value-based RL with CrowdNav's schedule."""

    episodes: int = 10000
    """Training episodes."""
    epsilon_start: float = 0.5
    """Exploration rate at episode 0."""
    epsilon_end: float = 0.1
    """Exploration rate after `epsilon_decay` episodes."""
    epsilon_decay: int = 4000
    """Episodes of the linear epsilon decay."""
    train_batches: int = 25
    """Gradient steps per finished episode (CrowdNav: 100; 25 keeps a run within the hour here)."""
    batch_size: int = 100
    """Minibatch size."""
    capacity: int = 100000
    """Replay memory size (transitions)."""
    target_update: int = 50
    """Episodes between target-network copies."""
    val_interval: int = 1000
    """Episodes between validations on the val cases."""
    val_cases: int = 100
    """Validation cases (seeds 0..99), per part of the validation set."""
    val_humans: int | None = None
    """Humans in the validation cases (default: the training crowd; CADRL trains with 1 human)."""
    validation: str = "training_crowd"
    """Named validation set choosing the kept checkpoint (`VALIDATION_SETS`): `training_crowd` (CrowdNav's
    rule: `val_cases` at the training crowd), `crowds` (`val_cases` val cases at each of 5, 10, 15, 20
    humans), `mix` (crowds plus 10 humans square crossing and 10 social-force humans) or `real` (crowds
    plus 15 humans standing, idling and walking in groups, of mixed human models, and validation crossings
    of each shipped recording: other moments and lines than the test crossings) or `dense` (10, 20 and 30
    humans, the circle widened at 30, and the same crossings of each shipped recording: for a fine-tune on
    dense crowds, where 5 humans no longer tell checkpoints apart)."""
    num_envs: int = 16
    """Episodes explored at once on the batched simulator (CrowdNav: 1)."""
    checkpoint_interval: int = 250
    """Episodes between resumable checkpoints."""
    sync_interval: int = 50
    """Episodes per exploration round. An explorer plays a whole round with one set of weights; the learner
    then stores the round's episodes in order, each followed by its `train_batches` gradient steps."""
    staleness: int = 1
    """Rounds by which the acting weights lag the learner: round r is played with the weights learned up to
    the end of round r - 1 - staleness. With 1, the explorers play the next round while the learner learns
    this one (both cores busy) and an episode is acted on by weights 1 to 2 rounds old; with 0 explorer and
    learner take turns. The run is a function of the config and seed only, whatever the number of
    explorers or where they run."""

    def epsilon_at(self, episode: int) -> float:
        """Exploration rate of RL episode `episode`: linear from epsilon_start to epsilon_end over epsilon_decay."""
        if episode >= self.epsilon_decay:
            return self.epsilon_end
        return self.epsilon_start + (self.epsilon_end - self.epsilon_start) / self.epsilon_decay * episode


@dataclass(frozen=True)
class ValidationPart:
    """Some validation cases in one setting (always the val seeds: case k is CrowdNav's val case k)."""

    cases: int | None = None
    """Cases 0..cases-1 (None: `rl.val_cases`)."""
    human_num: int | None = None
    """Crowd size (None: `rl.val_humans`, else the training crowd)."""
    sim_overrides: tuple[tuple[str, object], ...] = ()
    """Simulator fields changed for this part, e.g. (("human_policy", "social_force"),)."""

    @property
    def label(self) -> str:
        """Short name of the setting, for the manifest."""
        parts = [f"{self.human_num if self.human_num is not None else 'train'}h"]
        parts += [f"{key}={value}" for key, value in self.sim_overrides]
        return " ".join(parts)


_CROWDS = tuple(ValidationPart(None, n) for n in (5, 10, 15, 20))
_REPLAYS = tuple(ValidationPart(None, None, (("scenario", "replay"), ("train_scenario", "replay"), ("recording", name)))
                 for name in ("eth_univ", "ucy_zara01"))
VALIDATION_SETS: dict[str, tuple[ValidationPart, ...]] = {
    "training_crowd": (ValidationPart(),),
    "crowds": _CROWDS,
    "mix": (*_CROWDS, ValidationPart(None, 10, (("train_scenario", "square_crossing"),)),
            ValidationPart(None, 10, (("human_policy", "social_force"),))),
    "real": (*_CROWDS, ValidationPart(None, 15, (("train_scenario", "lively"), ("human_policy", "mixed"))),
             *_REPLAYS),
    "dense": (*(ValidationPart(None, n) for n in (10, 20, 30)), *_REPLAYS),
    # every scene with obstacles at 10 humans, and the two narrowest at 20
    "obstacles": (*(ValidationPart(None, 10, (("train_scenario", scene),))
                    for scene in ("corridor", "doorway", "pillars", "circle_obstacles", "room")),
                  *(ValidationPart(None, 20, (("train_scenario", scene),)) for scene in ("corridor", "doorway"))),
}
"""Validation sets by name. The kept checkpoint maximises (success rate, discounted return) over all
of a set's episodes, each case weighing the same; validation never plays test seeds."""


@dataclass(frozen=True)
class OptimConfig:
    """Optimizer of the RL phase."""

    name: str = "adam"
    """`adam` (the AEMCARL paper, RGL) or `sgd` (momentum 0.9, CrowdNav)."""
    learning_rate: float = 0.001
    """RL learning rate."""
    momentum: float = 0.9
    """SGD momentum."""
    betas: tuple[float, float] = (0.9, 0.999)
    """Adam's moment decay rates (torch's defaults; the AEMCARL README runs (0.9, 0.99))."""
    eps: float = 1e-8
    """Adam's epsilon (torch's default; the AEMCARL README runs 1e-3)."""

    def __post_init__(self) -> None:
        if self.name not in OPTIMIZERS:
            raise unknown_name("optimizer", self.name, OPTIMIZERS)
        object.__setattr__(self, "betas", tuple(float(b) for b in self.betas))  # a JSON list comes back a tuple


COMPILE_MODES = ("auto", "on", "off")


@dataclass(frozen=True)
class TrainConfig:
    """A whole training run: which policy, in which simulator, with which schedule."""

    policy: str = "sarl"
    """Learned policy name: any key of `aemcarl.policies.registry.LEARNED` (sarl, aemcarl, rgl_linear, ...)."""
    sim_preset: str = "crowdnav"
    """Simulator preset; see `aemcarl.sim.config.PRESETS`."""
    sim_overrides: dict = field(default_factory=dict)
    """Simulator fields changed from the preset (e.g. {"human_num": 5})."""
    gamma: float = 0.9
    """Discount per second at v_pref."""
    seed: int = 0
    """Torch / exploration seed (episode seeds follow CrowdNav's train offsets)."""
    device: str = "cpu"
    """`cpu` or `cuda`."""
    schedule: str = "default"
    """The named schedule (`SCHEDULES`) the imitation, RL and optimizer values came from (flags may change some)."""
    compile: str = "auto"
    """`torch.compile` the loss of every gradient step: `auto` where it pays (`LearnedPolicySpec.compile_pays`:
    AEMCARL's networks), `on`, `off`. A compiled run is reproducible bit for bit (same machine, same torch)
    and resumes to the same run, but its bits differ from the eager run's (Inductor orders the arithmetic
    its own way)."""
    init_from: str | None = None
    """Weights that start the run: a shipped policy name or a `.pt` of the same policy (fine-tuning, e.g. a
    curriculum from the 5-human circle to denser crowds); with `il.episodes = 0` imitation is skipped."""
    il: ImitationConfig = field(default_factory=ImitationConfig)
    rl: RLConfig = field(default_factory=RLConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)

    def __post_init__(self) -> None:
        from aemcarl.policies.registry import learned_spec

        learned_spec(self.policy)
        if not 0 < self.gamma <= 1:
            raise ConfigError(f"gamma must be in (0, 1], got {self.gamma!r}")
        for name, value in (("il.episodes", self.il.episodes), ("rl.episodes", self.rl.episodes)):
            if value < 0:
                raise ConfigError(f"{name} must be >= 0, got {value!r}")
        if self.device not in DEVICES:
            raise unknown_name("device", self.device, DEVICES)
        if self.compile not in COMPILE_MODES:
            raise unknown_name("compile mode", self.compile, COMPILE_MODES)
        from aemcarl.sim.scenarios import case_seed

        case_seed("val", self.rl.val_cases - 1)  # validation cases exist: checked before hours of training
        if self.rl.validation not in VALIDATION_SETS:
            raise unknown_name("validation set", self.rl.validation, VALIDATION_SETS)
        for name in ("val_interval", "checkpoint_interval", "target_update", "val_cases", "sync_interval"):
            if getattr(self.rl, name) < 1:
                raise ConfigError(f"rl.{name} must be >= 1, got {getattr(self.rl, name)!r}")
        if self.rl.staleness < 0:
            raise ConfigError(f"rl.staleness must be >= 0, got {self.rl.staleness!r}")
        if self.rl.num_envs < 1 or self.rl.batch_size < 1:
            raise ConfigError("rl.num_envs and rl.batch_size must be >= 1")

    def to_dict(self) -> dict:
        """Plain nested dict (JSON-ready)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> TrainConfig:
        """Inverse of `to_dict`; unknown keys are a ConfigError naming them."""
        data = dict(data)
        nested = {"il": ImitationConfig, "rl": RLConfig, "optim": OptimConfig}
        top = {f.name for f in dataclasses.fields(cls)}
        for key in data:
            if key not in top:
                raise unknown_name("train config key", key, top)
        for key, kind in nested.items():
            if key in data:
                names = {f.name for f in dataclasses.fields(kind)}
                for sub in data[key]:
                    if sub not in names:
                        raise unknown_name(f"train config key {key}.", sub, names)
                data[key] = kind(**data[key])
        return cls(**data)


TRAIN_PRESETS = {
    "crowdnav": TrainConfig(),
    "paper": TrainConfig(sim_preset="paper"),
}


SCHEDULES: dict[str, tuple[ImitationConfig, RLConfig, OptimConfig]] = {
    "default": (ImitationConfig(), RLConfig(), OptimConfig()),
    # The official AEMCARL configuration (its env/policy/train configs and the settings its README runs).
    "aemcarl_paper": (ImitationConfig(episodes=200, epochs=50, learning_rate=0.01),
                      RLConfig(episodes=10000, train_batches=100, batch_size=100, target_update=50,
                               epsilon_start=0.5, epsilon_end=0.1, epsilon_decay=4000, capacity=100000),
                      OptimConfig("adam", 0.001, betas=(0.9, 0.99), eps=1e-3)),
    # CrowdNav's SARL configuration (train.config: SGD with momentum 0.9 in both phases).
    "crowdnav": (ImitationConfig(episodes=3000, epochs=50, learning_rate=0.01),
                 RLConfig(episodes=10000, train_batches=100, batch_size=100, target_update=50,
                          epsilon_start=0.5, epsilon_end=0.1, epsilon_decay=4000, capacity=100000),
                 OptimConfig("sgd", 0.001)),
}
"""Named training schedules: imitation, RL and optimizer values, by name (`aemcarl train --schedule`)."""


def with_schedule(config: TrainConfig, name: str) -> TrainConfig:
    """`config` with the imitation, RL and optimizer values of schedule `name` (its other fields kept)."""
    if name not in SCHEDULES:
        raise unknown_name("schedule", name, SCHEDULES)
    il, rl, optim = SCHEDULES[name]
    return dataclasses.replace(config, il=il, rl=rl, optim=optim, schedule=name)


def gradient_steps(config: TrainConfig) -> int:
    """Gradient steps of a whole run: imitation epochs over the demonstrations' batches are not counted."""
    return config.rl.episodes * config.rl.train_batches

