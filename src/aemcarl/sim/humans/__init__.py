"""Human motion models by name: `orca`, `social_force`, `linear`, `mixed`, and `replay` for recordings."""

from aemcarl.sim.humans.base import HUMAN_MODELS, HumanModel, HumanStep, TrackedHumanModel, make_human_model

__all__ = ["HUMAN_MODELS", "HumanModel", "HumanStep", "TrackedHumanModel", "make_human_model"]
