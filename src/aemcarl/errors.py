"""One exception hierarchy for every mistake a user can make.

The CLI prints these as one line on stderr and exits with code 2; anything else is a bug.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class AemcarlError(Exception):
    """Base class of the errors aemcarl raises for bad input."""


class ConfigError(AemcarlError, ValueError):
    """A config field, preset, policy or flag with a value that is not allowed."""


class ScenarioError(AemcarlError, ValueError):
    """A scenario that cannot be built: unknown name, bad recording file."""


class CheckpointMismatch(AemcarlError):
    """A checkpoint written for another model or config."""


class DependencyNotInstalled(AemcarlError, ImportError):
    """An optional dependency needed for the requested feature is missing."""


def unknown_name(kind: str, value: object, allowed: Iterable[str], where: str | None = None) -> ConfigError:
    """Build the error for a name outside a fixed set, with a "did you mean" hint (`where`: e.g. "suite 'x'")."""
    allowed = sorted(allowed)
    hint = difflib.get_close_matches(str(value), allowed, n=1)
    suggestion = f"; did you mean {hint[0]!r}?" if hint else ""
    prefix = f"{where}: " if where else ""
    return ConfigError(f"{prefix}unknown {kind} {value!r}: expected one of {', '.join(allowed)}{suggestion}")
