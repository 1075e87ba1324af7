"""On a robot: `Navigator` (tracked people in, velocity out), ONNX export, the ROS 2 bridge."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from aemcarl.deploy.navigator import Navigator, RobotState

__all__ = ["Navigator", "RobotState"]


def __getattr__(name: str) -> object:
    """Import the Navigator (and torch with it) on first use, so `aemcarl.deploy.contract` stays light."""
    if name in __all__:
        from aemcarl.deploy import navigator

        return getattr(navigator, name)
    raise AttributeError(f"module 'aemcarl.deploy' has no attribute {name!r}")
