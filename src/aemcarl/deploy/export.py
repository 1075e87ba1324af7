"""Export a value policy's network to ONNX, with the robot-centric transform inside the graph.

The exported graph maps what the planner's lookahead produces to candidate values:

    robot  (K, 9)  float32  next full state of each candidate (px, py, vx, vy, radius, gx, gy, v_pref, theta)
    humans (N, 5)  float32  people's next rows (px, py, vx, vy, radius)
    mask   (N,)    bool     True = padding slot
    values (K,)    float32  V(s'_a)

A model-predictive policy (a learned human predictor, planning depth 1: `aemcarl_mp`,
`mp_rgl_onestep`) exports its predictor in the same graph, which then reads the people as observed now:

    humans   (N, 5)  float32  people now (px, py, vx, vy, radius)
    observer (9,)    float32  the robot's full state now

and moves them one step with the predictor before valuing the candidates among them (in the
lookahead the predicted people only enter the network's rows; the collision sweep and the reward
use their current velocities, as in torch).

An obstacle-aware network (`FeatureSpec.obstacle_tokens` T > 0) reads two more inputs, computed by the
runtime with `aemcarl.sim.obstacles.nearest_points` from each candidate's position:

    obstacles     (K, T, 2)  float32  the closest points of the T nearest obstacle edges
    obstacle_mask (K, T)     bool     True where there is no such edge

K and N are dynamic. The rows the network reads (robot-centric, local maps, distance order) are
built in the graph by the same torch code the simulator path uses, so a robot runtime needs the
lookahead (numpy) and onnxruntime only. AEMCARL's adaptive halting is exported in its dense form
(every GRU step computed, halted tokens masked), which equals the sparse one it runs in torch.
AEMCARL's HEM and encoder layers trace their `_exported` forms: the same computation in the
operations onnxruntime runs fastest (no column-split copies, 2-D products with fused biases).
The model's metadata (`aemcarl`) holds the planning config, gamma and the checkpoint's provenance.
"""

from __future__ import annotations

import dataclasses
import io
import json
import logging
import warnings
from collections.abc import Iterator
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import torch
from torch import nn

from aemcarl.deploy.navigator import ONNX_METADATA_KEY, OnnxPlanner
from aemcarl.errors import ConfigError
from aemcarl.io import atomic_write
from aemcarl.models.transform import from_robot_frame
from aemcarl.policies.base import planned_values
from aemcarl.policies.value_planner import FeatureSpec, ValuePolicy, features
from aemcarl.sim.dynamics import is_terminal
from aemcarl.sim.simulator import CrowdSim, lookahead, sample_episode

OPSET = 18


class CandidateValues(nn.Module):
    """A value network with its row features: V of K candidate robot states among the same N people.

    Shape:
        robot (K, 9), humans (N, 5), mask (N,) -> values (K,)
    """

    def __init__(self, model: nn.Module, spec: FeatureSpec, unicycle: bool) -> None:
        super().__init__()
        self.model, self.spec, self.unicycle = model, spec, unicycle

    def forward(self, robot: torch.Tensor, humans: torch.Tensor, mask: torch.Tensor,  # noqa: D102
                obstacles: torch.Tensor | None = None, obstacle_mask: torch.Tensor | None = None) -> torch.Tensor:
        k = robot.shape[0]
        tokens = (obstacles, obstacle_mask) if self.spec.obstacle_tokens else None
        rows, row_mask = features(robot, humans[None].expand(k, *humans.shape), mask[None].expand(k, mask.shape[0]),
                                  self.spec, self.unicycle, tokens)
        return self.model(rows, row_mask)


class PredictedCandidateValues(nn.Module):
    """A model-predictive network end to end: predicted people, then candidate values.

    Its predictor moves the observed people one step; the value network scores the K candidates
    among the predicted people.

    Shape:
        robot (K, 9), humans (N, 5) now, mask (N,), observer (9,) the robot now -> values (K,)
    """

    def __init__(self, model: nn.Module, spec: FeatureSpec, unicycle: bool, time_step: float) -> None:
        super().__init__()
        self.values = CandidateValues(model, spec, unicycle)
        self.time_step = time_step

    def forward(self, robot: torch.Tensor, humans: torch.Tensor, mask: torch.Tensor,  # noqa: D102
                observer: torch.Tensor) -> torch.Tensor:
        values = self.values
        rows, row_mask = features(observer[None], humans[None], mask[None], values.spec, values.unicycle)
        local = values.model.predict(rows, row_mask, self.time_step)
        world = from_robot_frame(observer[None], local)[0]
        world = torch.where(mask[:, None], humans[:, :4], world)  # padding slots stay as they are
        return values(robot, torch.cat([world, humans[:, 4:5]], dim=-1), mask)


def _exported_module(policy: ValuePolicy) -> tuple[nn.Module, str]:
    """The module to export for `policy` and the lookahead it carries."""
    if policy.lookahead_model != "learned":
        return CandidateValues(policy.model, policy.spec, policy.unicycle).eval(), "constant_velocity"
    depth = getattr(policy, "depth", 1)
    if depth != 1:
        raise ConfigError(f"{policy.name!r} searches {depth} steps deep with its predictor, which one graph "
                          "cannot hold: export a depth-1 policy (aemcarl_mp, mp_rgl_onestep) or plan with torch")
    return PredictedCandidateValues(policy.model, policy.spec, policy.unicycle, policy.cfg.time_step).eval(), "learned"


@contextmanager
def _quiet_logs() -> Iterator[None]:
    loggers = [logging.getLogger(name) for name in ("torch.onnx", "onnxscript", "torch.export", "torch._export")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def onnx_bytes(policy: ValuePolicy, provenance: dict) -> bytes:
    """The serialized ONNX model of `policy`'s network (see the module docstring), metadata included."""
    import onnx

    module, lookahead_model = _exported_module(policy)
    candidates, people = torch.export.Dim("candidates", min=1), torch.export.Dim("people", min=1)
    example = (torch.zeros(len(policy.actions), 9), torch.zeros(3, 5), torch.zeros(3, dtype=torch.bool))
    example[0][:, 4] = example[1][:, 4] = 0.3
    example[0][:, 7] = 1.0
    example[1][:, 0] = torch.tensor([1.0, -1.0, 0.5])
    names = ["robot", "humans", "mask"]
    shapes: dict = {"robot": {0: candidates}, "humans": {0: people}, "mask": {0: people}}
    inputs = {"robot": "(K, 9) float32", "humans": "(N, 5) float32", "mask": "(N,) bool"}
    tokens = policy.spec.obstacle_tokens
    if tokens:
        if lookahead_model == "learned":
            raise ConfigError("an obstacle-aware network with a learned predictor has no export yet")
        points = torch.zeros(len(policy.actions), tokens, 2)
        points[:, :, 0] = 2.0
        example = (*example, points, torch.zeros(len(policy.actions), tokens, dtype=torch.bool))
        names = [*names, "obstacles", "obstacle_mask"]
        shapes.update(obstacles={0: candidates}, obstacle_mask={0: candidates})
        inputs.update(obstacles=f"(K, {tokens}, 2) float32, each candidate's nearest obstacle points",
                      obstacle_mask=f"(K, {tokens}) bool, True where there is none")
    if lookahead_model == "learned":
        observer = torch.tensor([0.0, -4.0, 0.0, 0.0, 0.3, 0.0, 4.0, 1.0, 0.0])
        example, names, shapes["observer"] = (*example, observer), [*names, "observer"], None
        inputs.update(humans="(N, 5) float32, the people now", observer="(9,) float32, the robot now")
    notes = io.StringIO()  # the exporter's notes on axis naming, constant folding and torchvision
    with warnings.catch_warnings(), redirect_stdout(notes), redirect_stderr(notes), _quiet_logs(), torch.no_grad():
        warnings.simplefilter("ignore")
        program = torch.onnx.export(
            module, example, dynamo=True, opset_version=OPSET, verbose=False,
            input_names=names, output_names=["values"], dynamic_shapes=shapes,
        )
    proto = program.model_proto
    meta = {"sim": dataclasses.asdict(policy.cfg), "gamma": policy.gamma, "provenance": provenance,
            "lookahead": lookahead_model, "inputs": inputs, "obstacle_tokens": tokens,
            "route": policy.spec.route}
    entry = proto.metadata_props.add()
    entry.key, entry.value = ONNX_METADATA_KEY, json.dumps(meta)
    return onnx.shape_inference.infer_shapes(proto).SerializeToString()


def export_onnx(policy: ValuePolicy, path: str | Path, provenance: dict) -> Path:
    """Write `policy`'s ONNX model to `path` atomically; returns the path."""
    path = Path(path)
    model = onnx_bytes(policy, provenance)
    atomic_write(path, lambda tmp: Path(tmp).write_bytes(model))
    return path


def parity(policy: ValuePolicy, model: bytes, states: int = 1000, crowds: tuple[int, ...] = (5, 10, 20)) -> dict:
    """Torch against onnxruntime on `states` states the policy itself meets (test cases, several crowd sizes).

    Each state's 81 candidates are looked ahead (constant velocity, or the policy's learned predictor),
    valued by both, and planned:
    returns the max |value difference| and in how many states both choose the same action.
    """
    planner = OnnxPlanner(model)
    predicts = planner.lookahead_model == "learned"
    worst, same, seen = 0.0, 0, 0
    batch = 8
    for i, humans in enumerate(crowds):
        cfg = dataclasses.replace(policy.cfg, human_num=humans)
        goal = states * (i + 1) // len(crowds)
        sim = CrowdSim(cfg, batch)
        sim.reset([sample_episode(cfg, "test", case)[1] for case in range(batch)])
        next_case = batch
        while seen < goal:
            state = sim.state
            look = policy.observed_lookahead(state) if predicts else lookahead(state, policy.actions, cfg,
                                                                                policy.reward_fn)
            v_torch = policy.candidate_values(look)
            q_torch = planned_values(look.reward, v_torch, policy.gamma, cfg.time_step, state.robot_v_pref,
                                     look.outcome.event)
            for b in range(min(batch, goal - seen)):
                values = planner.candidate_values(state, look, b).astype(np.float64)
                q_onnx = planned_values(look.reward[b : b + 1], values[None], policy.gamma, cfg.time_step,
                                        state.robot_v_pref[b : b + 1], look.outcome.event[b : b + 1])[0]
                worst = max(worst, float(np.abs(values - v_torch[b]).max()))
                same += int(q_onnx.argmax() == q_torch[b].argmax())
                seen += 1
            result = sim.step(policy.actions[q_torch.argmax(axis=1)])
            done = np.flatnonzero(is_terminal(result.event))
            if len(done):
                sim.reset([sample_episode(cfg, "test", next_case + j)[1] for j in range(len(done))], done)
                next_case += len(done)
    return {"states": seen, "max_value_difference": worst, "same_action": same}
