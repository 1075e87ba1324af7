"""Evaluation: metrics with confidence intervals and the seeded episode runner."""

from aemcarl.evaluate.metrics import EpisodeRecord, summarize
from aemcarl.evaluate.runner import run_episodes

__all__ = ["EpisodeRecord", "run_episodes", "summarize"]
