"""The row layout every value network reads; the robot-centric transform (`aemcarl.models.transform`) writes it.

Robot-centric frame: origin at the robot, x-axis from the robot to its goal. Each human gives a
13-dim row [d_goal, v_pref, theta, radius, vx, vy | px1, py1, vx1, vy1, radius1, d_robot_human,
radius_sum]; the first `ROBOT_DIM` describe the robot (theta is 0 for holonomic robots), the
next `HUMAN_DIM` the human. World-frame rows (RGL's own input) are the robot's full state (9)
followed by the human's observable state (5).
"""

ROBOT_DIM = 6
HUMAN_DIM = 7
JOINT_DIM = ROBOT_DIM + HUMAN_DIM
DISTANCE_COLUMN = 11
"""Column of d_robot_human in a robot-centric row."""
WORLD_ROBOT_DIM = 9
WORLD_HUMAN_DIM = 5
LOCAL_MAP_DIM = 4 * 4 * 3
"""LM-SARL's per-human local map: 4 x 4 cells x (occupancy, mean vx, mean vy)."""
HUMAN_TARGET_DIM = 4
"""What a learned human predictor outputs per human: next (px, py, vx, vy) in the robot frame."""
