"""Build any policy by name, learned ones with their shipped (or given) checkpoint."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from importlib import resources
from importlib.metadata import entry_points
from pathlib import Path

from aemcarl.errors import ConfigError, unknown_name
from aemcarl.io import load_weights, read_manifest
from aemcarl.policies.base import Policy
from aemcarl.policies.orca import LinearPolicy, OrcaPolicy
from aemcarl.policies.registry import LEARNED, POLICY_NAMES, build_value_policy
from aemcarl.sim.config import RewardConfig, SimConfig

ENSEMBLE = "ensemble"
"""`NAME@ensemble`: plan with the mean value of every shipped seed of NAME (`models.ensemble.SeedEnsemble`)."""


def ensemble_base(name: str) -> str | None:
    """`aemcarl@ensemble` -> "aemcarl"; any other name -> None."""
    base, at, tag = name.partition("@")
    return base if at and tag == ENSEMBLE and base else None


def split_seed(name: str) -> tuple[str, int | None]:
    """`aemcarl@1` -> ("aemcarl", 1); a name without `@` -> (name, None)."""
    base, at, seed = name.partition("@")
    if not at:
        return name, None
    if not seed.isdigit() or not base:
        raise ConfigError(f"policy {name!r}: expected NAME@SEED with a seed like 0, 1, 2 (e.g. aemcarl@1), "
                          f"or NAME@{ENSEMBLE}")
    return base, int(seed)


def base_policy(name: str) -> str:
    """The registered policy a name plays: NAME of NAME, NAME@SEED and NAME@ensemble."""
    return ensemble_base(name) or split_seed(name)[0]


def shipped_root() -> Path:
    """The package's checkpoints folder: NAME/NAME.pt and NAME/seeds/NAME@SEED.pt, each with its manifest."""
    return Path(str(resources.files("aemcarl") / "checkpoints"))


def shipped_checkpoint(name: str) -> Path:
    """Where the package keeps the pretrained weights of `name`: NAME (the seed validation chose) or NAME@SEED."""
    if ensemble_base(name):
        raise ConfigError(f"policy {name!r} plays every shipped seed: its weights are `checkpoint_files`")
    base, seed = split_seed(name)
    folder = shipped_root() / base
    return folder / f"{base}.pt" if seed is None else folder / "seeds" / f"{base}@{seed}.pt"


def ensemble_record(name: str, root: Path | None = None) -> Path:
    """Where `NAME@ensemble`'s recorded evaluations live (`evaluate --record`): NAME/ensemble/NAME@ensemble.json.

    A manifest without weights (the members are the shipped seeds), apart from the seeds' folder so that it
    is never taken for a seed or a checkpoint. `root` is the checkpoints folder (the package's by default).
    """
    base = ensemble_base(name)
    if base is None:
        raise ConfigError(f"policy {name!r} is not a seed ensemble (NAME@ensemble)")
    return (root or shipped_root()) / base / ENSEMBLE / f"{base}@{ENSEMBLE}.json"


def checkpoint_files(name: str) -> list[Path]:
    """The shipped weight files `name` plays with: one, or each seed's for `NAME@ensemble`."""
    base = ensemble_base(name)
    if base is None:
        return [shipped_checkpoint(name)]
    return [shipped_checkpoint(f"{base}@{seed}") for seed in shipped_seeds(base)]


def shipped_seeds(name: str) -> list[int]:
    """The seeds of `name` the package ships (`NAME@SEED`), in order; [] when it ships none."""
    folder = shipped_checkpoint(f"{split_seed(name)[0]}@0").parent
    seeds = [split_seed(path.stem)[1] for path in folder.glob("*@*.pt")] if folder.is_dir() else []
    return sorted(seed for seed in seeds if seed is not None)


ENTRY_POINT_GROUP = "aemcarl.policies"
"""Installed packages name their policies here: `[project.entry-points."aemcarl.policies"] mine = "pkg.mod:Mine"`."""


def plugin_factory(name: str) -> Callable[..., Policy] | None:
    """The factory of a user policy: `module:Attribute`, or an entry point of `ENTRY_POINT_GROUP`; else None."""
    if ":" not in name:
        found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
        return found[0].load() if found else None
    module, _, attribute = name.partition(":")
    try:
        factory = getattr(importlib.import_module(module), attribute)
    except ImportError as exc:
        raise ConfigError(f"policy {name!r}: cannot import module {module!r} ({exc})") from None
    except AttributeError:
        raise ConfigError(f"policy {name!r}: module {module!r} has no {attribute!r}") from None
    if not callable(factory):
        raise ConfigError(f"policy {name!r}: {attribute!r} is not a class or function")
    return factory


def load_policy(
    name: str, cfg: SimConfig, checkpoint: str | Path | None = None, safety_space: float = 0.0, device: str = "cpu",
    lookahead: str | None = None,
) -> tuple[Policy, dict]:
    """The policy `name` for `cfg` and the manifest of its weights ({} for scripted policies).

    `lookahead` overrides how a value policy predicts the people for planning (ground_truth,
    constant_velocity, learned); None keeps the one it was trained with. `NAME@SEED` loads the shipped
    checkpoint of that training seed, `NAME@ensemble` every shipped seed (their mean value plans).
    """
    if (members_of := ensemble_base(name)) is not None:
        return load_ensemble(members_of, cfg, checkpoint, safety_space, device, lookahead)
    base, seed = split_seed(name)
    if seed is not None:
        if base not in LEARNED:
            raise ConfigError(f"policy {name!r}: only learned policies have seeds, and {base!r} is not one")
        path = shipped_checkpoint(name) if checkpoint is None else Path(checkpoint)
        if not path.is_file():
            known = ", ".join(f"{base}@{s}" for s in shipped_seeds(base)) or "none"
            raise ConfigError(f"policy {name!r}: no shipped checkpoint of seed {seed} (shipped seeds: {known})")
        return load_policy(base, cfg, path, safety_space, device, lookahead)
    if lookahead is not None and name not in LEARNED:
        raise ConfigError(f"--lookahead applies to learned value policies, not {name!r}")
    if name == "orca":
        return OrcaPolicy(cfg.time_step, safety_space, cfg.kinematics, cfg.orca_backend), {}
    if name == "linear":
        return LinearPolicy(cfg.kinematics), {}
    if name == "ceiling":
        from aemcarl.policies.clairvoyant import ClairvoyantPolicy

        return ClairvoyantPolicy(cfg), {}
    if name == "search_cv":
        from aemcarl.policies.search import SearchPolicy

        return SearchPolicy(cfg), {}
    if name == "rvo":
        from aemcarl.policies.rvo import RVOPolicy

        return RVOPolicy(cfg.time_step, safety_space=safety_space, kinematics=cfg.kinematics), {}
    if name not in LEARNED:
        factory = plugin_factory(name)
        if factory is None:
            raise unknown_name("policy", name, POLICY_NAMES)
        # a user policy: built from the simulator config (and its checkpoint, when one is given)
        policy = factory(cfg) if checkpoint is None else factory(cfg, checkpoint=str(checkpoint))
        for method in ("act_batch", "act"):
            if not callable(getattr(policy, method, None)):
                raise ConfigError(f"policy {name!r} does not implement the Policy protocol: no {method}()")
        return policy, {}
    path = Path(checkpoint) if checkpoint is not None else shipped_checkpoint(name)
    if checkpoint is None and not path.is_file():
        raise ConfigError(
            f"no shipped checkpoint for {name!r}: train one (aemcarl train --policy {name}) and pass --checkpoint"
        )
    manifest = read_manifest(path)
    trained_reward = manifest.get("sim", {}).get("reward")
    reward = RewardConfig(**trained_reward) if trained_reward else None
    policy = build_value_policy(name, cfg, device=device, reward=reward)
    load_weights(policy.model, path, name)
    policy.model.eval()  # no dropout or batch statistics at test time
    if lookahead is not None:
        policy.use_lookahead(lookahead)
    return policy, manifest


def load_ensemble(base: str, cfg: SimConfig, checkpoint: str | Path | None = None, safety_space: float = 0.0,
                  device: str = "cpu", lookahead: str | None = None) -> tuple[Policy, dict]:
    """`BASE@ensemble`: the value policy of BASE planning with the mean value of its shipped seeds.

    The manifest is the first seed's, with `ensemble_of` naming every member; the planner, its lookahead
    and its reward are BASE's (the seeds share them: one training command).
    """
    from aemcarl.models.ensemble import SeedEnsemble
    from aemcarl.policies.value_planner import ValuePolicy

    name = f"{base}@{ENSEMBLE}"
    if checkpoint is not None:
        raise ConfigError(f"policy {name!r} plays the shipped seeds: drop --checkpoint")
    if base not in LEARNED:
        raise ConfigError(f"policy {name!r}: only learned policies have seeds, and {base!r} is not one")
    seeds = shipped_seeds(base)
    if len(seeds) < 2:
        raise ConfigError(f"policy {name!r}: an ensemble needs at least 2 shipped seeds of {base!r}, it ships "
                          f"{', '.join(f'{base}@{s}' for s in seeds) or 'none'}")
    members = [load_policy(f"{base}@{seed}", cfg, None, safety_space, device, lookahead) for seed in seeds]
    policy, manifest = members[0]
    if type(policy) is not ValuePolicy:  # a planner with a second network (a predictor) of its own
        raise ConfigError(f"policy {name!r}: ensembles plan with value networks alone; {base!r} also predicts "
                          "the people with its own network")
    policy.model = SeedEnsemble([member.model for member, _ in members]).eval()
    policy.name = name
    return policy, {**manifest, "ensemble_of": [f"{base}@{seed}" for seed in seeds]}
