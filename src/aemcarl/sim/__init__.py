"""The crowd simulator: CrowdNav's semantics as plain batched numpy (no gym, torch or drawing)."""

from aemcarl.sim.config import PRESETS, RewardConfig, SimConfig, make_config
from aemcarl.sim.dynamics import Event
from aemcarl.sim.scenarios import Case, case_seed, sample_case
from aemcarl.sim.simulator import CrowdSim, Lookahead, StepResult, sample_episode, sample_seeded
from aemcarl.sim.state import CrowdState

__all__ = [
    "PRESETS", "Case", "CrowdSim", "CrowdState", "Event", "Lookahead", "RewardConfig", "SimConfig",
    "StepResult", "case_seed", "make_config", "sample_case", "sample_episode", "sample_seeded",
]
