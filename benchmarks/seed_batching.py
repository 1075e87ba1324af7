"""Would training several seeds in one process, as one batched network, pay on this machine? One thread.

    python benchmarks/seed_batching.py --policy sarl aemcarl --humans 5 [--seeds 3] [--json]

Training S seeds together only pays if the work of S seeds, done at once, costs less than S times one
seed's. A run's time goes to two loops working side by side (a run manifest's `timers`): the learner's
gradient steps and the explorer's value forward over every candidate of `num_envs` envs. Per policy,
timed in alternation in one run (so a drift of the machine's speed hits both alike):

- `step xS`: one gradient step (Adam) over S x 100 rows, against one over 100 rows: the best a seed axis
  can do, since S networks' steps have S times the FLOPs; and, where `torch.func.vmap` traces the network
  (SARL; AEMCARL's adaptive halting branches on its data), one vmapped step of S stacked copies
  (`torch.func.stack_module_state`), each on its own 100 rows;
- `forward xS`: the exploration forward over S x num_envs x 81 candidates, against num_envs x 81;
- `chunked forward`: the same num_envs x 81 candidates in forwards of 4 envs (324 rows, as every value
  planner does, `FORWARD_ROWS`), against one forward: the other side of the same effect;
- `whole-run gain`: S / the larger of the two ratios, the throughput of S seeds in one process against S
  single runs when the learner and the explorer stay balanced (the simulation and lookahead, which are
  per episode, would not shrink at all). Target (the engine's): >= 2x for 3 seeds.
"""

from __future__ import annotations

import argparse
import copy

import torch
from torch import nn
from torch.func import functional_call, grad, stack_module_state, vmap

from aemcarl.policies.registry import build_value_policy
from aemcarl.policies.value_planner import FORWARD_ROWS
from aemcarl.sim import CrowdSim, make_config, sample_episode
from table import print_rows
from train_step import _paired_ms


def _vmapped_step(policy_name: str, cfg, seeds: int, rows: torch.Tensor, mask: torch.Tensor):
    """One Adam step of `seeds` stacked copies of the network, each on its own rows; None if vmap cannot trace it."""
    models = [build_value_policy(policy_name, cfg).model.train() for _ in range(seeds)]
    params, buffers = stack_module_state(models)
    skeleton = copy.deepcopy(models[0]).to("meta")
    optimizer = torch.optim.Adam(params.values(), lr=1e-3, fused=True)
    per_seed = rows.reshape(seeds, -1, *rows.shape[1:]), mask.reshape(seeds, -1, *mask.shape[1:])
    values = torch.zeros(seeds, per_seed[0].shape[1])

    def loss(p, b, r, m, v):
        return nn.functional.mse_loss(functional_call(skeleton, (p, b), (r, m)), v)

    gradients = vmap(grad(loss), randomness="different")

    def step() -> None:
        for name, g in gradients(params, buffers, *per_seed, values).items():
            params[name].grad = g
        optimizer.step()

    try:
        step()
    except RuntimeError:  # data-dependent control flow (AEMCARL's halting) is not traceable by vmap
        return None
    return step


def measure(policy_name: str, humans: int, seeds: int, batch: int, num_envs: int, repeats: int) -> dict:
    """Cost ratios of S seeds' work done at once against one seed's, for one policy and crowd size."""
    cfg = make_config("paper", human_num=humans)
    policy = build_value_policy(policy_name, cfg)
    model, actions = policy.model, len(policy.actions)  # candidates per env and step
    count = seeds * num_envs * actions
    sim = CrowdSim(cfg, batch_size=count)
    sim.reset([sample_episode(cfg, "train", case % 500)[1] for case in range(count)])
    rows, mask = policy.state_rows(sim.state)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3, fused=True)

    def step(size: int) -> None:
        loss = nn.functional.mse_loss(model(rows[:size], mask[:size]), torch.zeros(size))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    def forward(size: int, chunk: int | None = None) -> None:
        width = chunk or size
        with torch.no_grad():
            for start in range(0, size, width):
                end = min(start + width, size)
                model(rows[start:end], mask[start:end])

    model.train()
    one_ms, many_ms = _paired_ms(lambda: step(batch), lambda: step(seeds * batch), repeats)
    vmapped = _vmapped_step(policy_name, cfg, seeds, rows[: seeds * batch], mask[: seeds * batch])
    vmap_ms = _paired_ms(lambda: step(batch), vmapped, repeats)[1] if vmapped is not None else None
    model.eval()
    envs = num_envs * actions
    fwd_one, fwd_many = _paired_ms(lambda: forward(envs), lambda: forward(seeds * envs), max(repeats // 3, 5))
    fwd_plain, fwd_chunked = _paired_ms(lambda: forward(envs), lambda: forward(envs, FORWARD_ROWS),
                                        max(repeats // 3, 5))
    step_ratio = many_ms / one_ms
    forward_ratio = fwd_many / fwd_one
    return {"policy": policy_name, "humans": humans, "seeds": seeds, "step_ms": one_ms, "step_ratio": step_ratio,
            "vmap_ratio": vmap_ms / one_ms if vmap_ms is not None else None,
            "forward_ms": fwd_one, "forward_ratio": forward_ratio, "chunked_ratio": fwd_chunked / fwd_plain,
            "whole_run_gain": seeds / max(step_ratio, forward_ratio)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", nargs="+", default=["sarl", "aemcarl"])
    parser.add_argument("--humans", type=int, nargs="+", default=[5])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--batch", type=int, default=100)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.seeds < 2:
        parser.error(f"--seeds {args.seeds}: at least 2 seeds are batched")
    torch.set_num_threads(1)
    rows = [measure(p, h, args.seeds, args.batch, args.num_envs, args.repeats)
            for p in args.policy for h in args.humans]
    for row in rows:
        row["vmap"] = "not traceable" if row["vmap_ratio"] is None else f"{row['vmap_ratio']:.2f}x"
    print_rows(rows, [("policy", "{policy}"), ("humans", "{humans}"), ("seeds", "{seeds}"),
                      (f"step ms (batch {args.batch})", "{step_ms:.2f}"), ("step xS", "{step_ratio:.2f}x"),
                      ("vmapped step xS", "{vmap}"), (f"forward ms ({args.num_envs} envs)", "{forward_ms:.1f}"),
                      ("forward xS", "{forward_ratio:.2f}x"), ("chunked forward", "{chunked_ratio:.2f}x"),
                      ("whole-run gain", "{whole_run_gain:.2f}x")],
               args.json)


if __name__ == "__main__":
    main()
