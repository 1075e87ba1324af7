"""On a robot: `Navigator` (tracked people in, velocity out), ONNX export, the ROS 2 bridge."""

from aemcarl.deploy.navigator import Navigator, RobotState

__all__ = ["Navigator", "RobotState"]
