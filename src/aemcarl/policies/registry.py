"""Policy names, as the CLI knows them, and how to build each one."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from torch import nn

from aemcarl.errors import unknown_name
from aemcarl.models.crowdnav import CADRL, LSTMRL, SARL
from aemcarl.policies.transform import JOINT_DIM
from aemcarl.policies.value_planner import FeatureSpec, ValuePolicy
from aemcarl.sim.config import SimConfig

LOCAL_MAP_DIM = 4 * 4 * 3


@dataclass(frozen=True)
class LearnedPolicySpec:
    """A learned policy: its network, its rows, how it looks ahead and how it trains."""

    name: str
    model: Callable[[], nn.Module]
    features: FeatureSpec = FeatureSpec()
    lookahead: str = "ground_truth"
    multiagent_training: bool = True
    """False: trained and validated with one human (CADRL), tested with any crowd."""


LEARNED: dict[str, LearnedPolicySpec] = {
    "cadrl": LearnedPolicySpec("cadrl", CADRL, multiagent_training=False),
    "lstm_rl": LearnedPolicySpec("lstm_rl", LSTMRL, FeatureSpec(sort_by_distance=True)),
    "sarl": LearnedPolicySpec("sarl", SARL),
    "lm_sarl": LearnedPolicySpec(
        "lm_sarl", lambda: SARL(input_dim=JOINT_DIM + LOCAL_MAP_DIM), FeatureSpec(local_map=True)
    ),
}
SCRIPTED = ("orca", "linear")
POLICY_NAMES = (*SCRIPTED, *LEARNED)


def learned_spec(name: str) -> LearnedPolicySpec:
    """The spec of learned policy `name`."""
    if name not in LEARNED:
        raise unknown_name("learned policy", name, LEARNED)
    return LEARNED[name]


def build_value_policy(name: str, cfg: SimConfig, device: str = "cpu", gamma: float = 0.9) -> ValuePolicy:
    """A fresh (untrained) value policy `name` for `cfg`."""
    spec = learned_spec(name)
    model = spec.model().to(device)
    return ValuePolicy(name, model, cfg, spec.features, spec.lookahead, gamma=gamma, device=device)
