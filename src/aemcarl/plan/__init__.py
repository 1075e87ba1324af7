"""Planning with the people's future: the clairvoyant ceiling of a case, and search planners a robot can run."""

from aemcarl.plan.clairvoyant import CaseCeiling, CrowdFuture, Plan, ceiling_of, roll_out, solve, verify

__all__ = ["CaseCeiling", "CrowdFuture", "Plan", "ceiling_of", "roll_out", "solve", "verify"]
