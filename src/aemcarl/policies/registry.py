"""Policy names, as the CLI knows them, and how to build each one."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from torch import nn

from aemcarl.errors import unknown_name
from aemcarl.models.aemcarl import AEMCARLValue, FixedSteps
from aemcarl.models.angular import AngularGridValue
from aemcarl.models.crowdnav import CADRL, LSTMRL, SARL
from aemcarl.models.graph import GCNValue, ModelPredictive, ModelPredictiveRGL, RGLValue
from aemcarl.models.rows import JOINT_DIM, LOCAL_MAP_DIM, WORLD_HUMAN_DIM, WORLD_ROBOT_DIM
from aemcarl.policies.value_planner import FeatureSpec, ValuePolicy
from aemcarl.sim.config import RewardConfig, SimConfig
from aemcarl.sim.obstacles import OBSTACLE_TOKENS


@dataclass(frozen=True)
class LearnedPolicySpec:
    """A learned policy: its network, its rows, how it looks ahead and how it trains."""

    name: str
    model: Callable[[], nn.Module]
    features: FeatureSpec = FeatureSpec()
    lookahead: str = "ground_truth"
    multiagent_training: bool = True
    """False: trained and validated with one human (CADRL), tested with any crowd."""
    reward: str = "vanilla"
    """Reward of the planner's lookahead and of training (AEMCARL: its adaptive reward)."""
    planning_depth: int | None = None
    """Model-predictive planning depth with the network's own predictor (MP-RGL); None: one-step lookahead."""
    planning_width: int = 2
    open_plane_twin: str | None = None
    """The pre-obstacle policy with the same network whose weights `aemcarl train --init-from` may start this
    obstacle-aware one from (`aemcarl.io.load_weights`: the obstacle flag's input column starts at zero)."""
    compile_pays: bool = False
    """Whether `torch.compile` speeds its training step up (AEMCARL's: 1.34-1.45x measured,
    benchmarks/train_step.py --compile); `aemcarl train --compile auto` compiles exactly these."""


LEARNED: dict[str, LearnedPolicySpec] = {
    "cadrl": LearnedPolicySpec("cadrl", CADRL, multiagent_training=False),
    "lstm_rl": LearnedPolicySpec("lstm_rl", LSTMRL, FeatureSpec(sort_by_distance=True)),
    # LSTM-RL trained by AEMCARL's own command on the paper preset (as sarl_paper for SARL): the reproduction's pair.
    "lstm_rl_paper": LearnedPolicySpec("lstm_rl_paper", LSTMRL, FeatureSpec(sort_by_distance=True)),
    "sarl": LearnedPolicySpec("sarl", SARL),
    # SARL trained by AEMCARL's own command (paper preset, same schedule, validation and seeds): the fair pair.
    "sarl_paper": LearnedPolicySpec("sarl_paper", SARL),
    # AEMCARL and SARL at the paper's budget (`--schedule aemcarl_paper`: 1,000,000 gradient steps).
    "sarl_full": LearnedPolicySpec("sarl_full", SARL),
    "aemcarl_full": LearnedPolicySpec("aemcarl_full", AEMCARLValue, reward="adaptive", compile_pays=True),
    "lm_sarl": LearnedPolicySpec(
        "lm_sarl", lambda: SARL(input_dim=JOINT_DIM + LOCAL_MAP_DIM), FeatureSpec(local_map=True)
    ),
    "lm_sarl_linear": LearnedPolicySpec(
        "lm_sarl_linear", lambda: SARL(input_dim=JOINT_DIM + LOCAL_MAP_DIM), FeatureSpec(local_map=True),
        lookahead="constant_velocity",
    ),
    "rgl_linear": LearnedPolicySpec("rgl_linear", RGLValue, lookahead="constant_velocity"),
    "rgl_linear_world": LearnedPolicySpec(  # RGL's world-frame input, to compare with the robot-centric rows
        "rgl_linear_world", lambda: RGLValue(robot_dim=WORLD_ROBOT_DIM, human_dim=WORLD_HUMAN_DIM),
        FeatureSpec(frame="world"), lookahead="constant_velocity",
    ),
    "mp_rgl_onestep": LearnedPolicySpec("mp_rgl_onestep", ModelPredictiveRGL, lookahead="learned", planning_depth=1),
    "mp_rgl_multistep": LearnedPolicySpec(
        "mp_rgl_multistep", ModelPredictiveRGL, lookahead="learned", planning_depth=2, planning_width=2,
    ),
    "g_gcnrl": LearnedPolicySpec("g_gcnrl", GCNValue),
    "sodarl": LearnedPolicySpec("sodarl", AngularGridValue),
    "aemcarl": LearnedPolicySpec("aemcarl", AEMCARLValue, reward="adaptive", compile_pays=True),
    "aemcarl_vanilla": LearnedPolicySpec("aemcarl_vanilla", AEMCARLValue, compile_pays=True),
    # Trained on mixed crowd sizes (and scenes), for the robust suite; the network is AEMCARL's.
    "aemcarl_robust": LearnedPolicySpec("aemcarl_robust", AEMCARLValue, reward="adaptive", compile_pays=True),
    "sarl_robust": LearnedPolicySpec("sarl_robust", SARL),  # SARL fine-tuned the same way, to compare with it
    # Deployable: AEMCARL planning with its own learned human predictor (trained with it, as MP-RGL).
    "aemcarl_mp": LearnedPolicySpec(
        "aemcarl_mp", lambda: ModelPredictive(AEMCARLValue()), reward="adaptive", lookahead="learned",
        planning_depth=1,
    ),
    # Deployable: plans with constant-velocity humans, as a robot without the simulator's oracle must.
    "aemcarl_linear": LearnedPolicySpec(
        "aemcarl_linear", AEMCARLValue, reward="adaptive", lookahead="constant_velocity", compile_pays=True
    ),
    **{
        f"aemcarl_gru{k}": LearnedPolicySpec(
            f"aemcarl_gru{k}", lambda k=k: AEMCARLValue(FixedSteps(k)), reward="adaptive", compile_pays=True
        )
        for k in (1, 2, 3)
    },
}
OBSTACLE_FEATURES = FeatureSpec(obstacle_tokens=OBSTACLE_TOKENS, route=True)
"""Rows of the obstacle-aware policies: people, then the nearest obstacle points, a kind flag on every row."""
LEARNED.update({
    # Obstacle-aware: static obstacles as extra tokens (`FeatureSpec.obstacle_tokens`), trained among walls.
    "aemcarl_obstacles": LearnedPolicySpec(
        "aemcarl_obstacles", lambda: AEMCARLValue(input_dim=JOINT_DIM + 1), OBSTACLE_FEATURES, reward="adaptive",
        open_plane_twin="aemcarl", compile_pays=True),
    "sarl_obstacles": LearnedPolicySpec("sarl_obstacles", lambda: SARL(input_dim=JOINT_DIM + 1), OBSTACLE_FEATURES,
                                        open_plane_twin="sarl_paper"),
})
SCRIPTED = ("orca", "linear", "rvo", "search_cv", "ceiling")
POLICY_NAMES = (*SCRIPTED, *LEARNED)


def learned_spec(name: str) -> LearnedPolicySpec:
    """The spec of learned policy `name`."""
    if name not in LEARNED:
        raise unknown_name("learned policy", name, LEARNED)
    return LEARNED[name]


def planning_config(name: str, cfg: SimConfig, reward: RewardConfig | None = None) -> SimConfig:
    """`cfg` with the reward policy `name` plans (and trains) with: `reward`, else its kind's defaults."""
    kind = learned_spec(name).reward
    if reward is None:
        reward = cfg.reward if cfg.reward.kind == kind else RewardConfig(kind=kind)
    return dataclasses.replace(cfg, reward=reward)


def build_value_policy(
    name: str, cfg: SimConfig, device: str = "cpu", gamma: float = 0.9, reward: RewardConfig | None = None,
) -> ValuePolicy:
    """A fresh (untrained) value policy `name` acting in `cfg`, planning with its own reward."""
    spec = learned_spec(name)
    model = spec.model().to(device)
    if spec.planning_depth is not None:
        from aemcarl.policies.model_predictive import ModelPredictivePolicy

        return ModelPredictivePolicy(name, model, planning_config(name, cfg, reward), spec.features,
                                     gamma=gamma, device=device, depth=spec.planning_depth, width=spec.planning_width)
    return ValuePolicy(name, model, planning_config(name, cfg, reward), spec.features, spec.lookahead,
                       gamma=gamma, device=device)
