"""Runtime variants of an exported value network, paired decision by decision in one process, one thread.

    python benchmarks/onnx_variants.py [--policy aemcarl] [--people 20] [--decisions 300] [--json]

The shipped runtime (`Navigator(..., backend="onnx")`'s session) against two settings a robot builder
would try next for latency: flushing denormal floats to zero (`session.set_denormal_as_zero`) and int8
dynamic quantization of the weights (`onnxruntime.quantization.quantize_dynamic`, which changes the
values). The variants take turns on every decision's inputs (the lookahead of a scene as in
`navigator_latency.py`), so a busy machine slows them alike; the table gives p50 / p99, the ratio of
p50 to the shipped session's, the largest value difference from it and the share of decisions whose
planner takes another action than with the shipped session.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from aemcarl.deploy.export import onnx_bytes
from aemcarl.deploy.navigator import _session, human_rows, load_value_policy, provenance, robot_row
from aemcarl.policies.base import planned_values, state_from_observation
from aemcarl.sim.simulator import lookahead
from navigator_latency import scene
from table import print_rows


def quantized(model: bytes) -> bytes:
    """The model with int8 dynamically quantized weights."""
    from onnxruntime.quantization import QuantType, quantize_dynamic

    with tempfile.TemporaryDirectory() as folder:
        source, target = Path(folder) / "fp32.onnx", Path(folder) / "int8.onnx"
        source.write_bytes(model)
        quantize_dynamic(source, target, weight_type=QuantType.QInt8)
        return target.read_bytes()


def denormals_as_zero(model: bytes) -> object:
    """The shipped session's settings plus denormals flushed to zero."""
    import onnxruntime

    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    options.add_session_config_entry("session.set_denormal_as_zero", "1")
    return onnxruntime.InferenceSession(model, options, providers=["CPUExecutionProvider"],
                                        disabled_optimizers=["SkipLayerNormFusion"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="aemcarl")
    parser.add_argument("--people", type=int, default=20)
    parser.add_argument("--decisions", type=int, default=300)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    policy, manifest, _ = load_value_policy(args.policy)
    model = onnx_bytes(policy, provenance(policy.name, "constant_velocity", "onnx", manifest))
    sessions = {"shipped": _session(model, threads=1), "denormals as zero": denormals_as_zero(model),
                "int8 weights": _session(quantized(model), threads=1)}
    rng = np.random.default_rng(args.people)
    feeds, plans = [], []
    for _ in range(args.decisions + 20):
        robot, humans = scene(rng, args.people)
        state = state_from_observation({"robot": robot_row(robot), "humans": human_rows(humans)})
        look = lookahead(state, policy.actions, policy.cfg, policy.reward_fn)
        feeds.append({"robot": look.robot[0].astype(np.float32), "humans": look.human_rows[0].astype(np.float32),
                      "mask": look.humans.mask[0]})
        plans.append((look.reward[:1], state.robot_v_pref))

    def chosen(i: int, out: np.ndarray) -> int:
        """The action the planner takes from these candidate values (r + gamma^(dt v_pref) V)."""
        reward, v_pref = plans[i]
        return int(planned_values(reward, out[None].astype(np.float64), policy.gamma, policy.cfg.time_step,
                                  v_pref)[0].argmax())

    times: dict[str, list[float]] = {name: [] for name in sessions}
    values: dict[str, list[np.ndarray]] = {name: [] for name in sessions}
    actions: dict[str, list[int]] = {name: [] for name in sessions}
    for i, feed in enumerate(feeds):
        for name, session in sessions.items():  # in turn: the same load on every variant
            start = time.perf_counter()
            out = session.run(None, feed)[0]
            if i >= 20:  # the first decisions warm the sessions up
                times[name].append(time.perf_counter() - start)
                values[name].append(out)
                actions[name].append(chosen(i, out))
    reference = values["shipped"]
    base = float(np.percentile(times["shipped"], 50))
    rows = [{"variant": name, "people": args.people, "p50_ms": 1e3 * float(np.percentile(t, 50)),
             "p99_ms": 1e3 * float(np.percentile(t, 99)), "p50_ratio": float(np.percentile(t, 50)) / base,
             "max_value_difference": max(float(np.abs(v - r).max()) for v, r in zip(values[name], reference,
                                                                                     strict=True)),
             "other_action_share": float(np.mean(np.array(actions[name]) != np.array(actions["shipped"])))}
            for name, t in times.items()]
    print_rows(rows, [("variant", "{variant}"), ("people", "{people}"), ("p50 ms", "{p50_ms:.2f}"),
                      ("p99 ms", "{p99_ms:.2f}"), ("p50 / shipped", "{p50_ratio:.3f}"),
                      ("max value difference", "{max_value_difference:.2g}"),
                      ("other action", "{other_action_share:.1%}")], args.json, align="---")


if __name__ == "__main__":
    main()
