"""Checkpoints: written atomically, loaded with a clear error when they belong to another model.

A shipped checkpoint is `<name>.pt` (tensors only: `torch.load(weights_only=True)` works) plus
`<name>.json`, its manifest: policy, simulator config, training config, command, commit,
train_seconds, machine, test_metrics.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import tempfile
from pathlib import Path

import torch
from torch import nn

from aemcarl.errors import CheckpointMismatch, ConfigError


def atomic_write(path: Path, write) -> None:  # noqa: ANN001
    """Write via a temporary file in the same folder and rename: a kill never leaves half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes files private; checkpoints are meant to be shared
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def save_torch(obj: object, path: Path) -> None:
    """torch.save, atomically."""
    atomic_write(path, lambda tmp: torch.save(obj, tmp))


def save_json(obj: object, path: Path) -> None:
    """JSON with indentation, atomically."""
    def write(tmp: str) -> None:
        with open(tmp, "w") as handle:
            json.dump(obj, handle, indent=2, default=float)
            handle.write("\n")

    atomic_write(path, write)


def git_commit() -> str:
    """The current git commit of the source tree, with `-dirty` when it has uncommitted changes."""
    root = Path(__file__).resolve().parents[3]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
        return commit + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine() -> str:
    """A one-line description of this machine."""
    system = f"{platform.system()} {platform.release()}"
    return f"{platform.machine()} {os.cpu_count()} cores, {system}, torch {torch.__version__}"


def save_weights(model: nn.Module, path: Path, manifest: dict) -> None:
    """Ship a model: tensors in `path`, its manifest beside it (same stem, `.json`)."""
    save_torch({"policy": manifest["policy"], "state_dict": model.state_dict()}, Path(path))
    save_json(manifest, Path(path).with_suffix(".json"))


def load_weights(model: nn.Module, path: Path, policy: str) -> dict:
    """Load `path` into `model` after checking it was trained for `policy`; returns its manifest."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"checkpoint {str(path)!r} not found")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user error
        kind = exc.__class__.__name__
        raise CheckpointMismatch(f"checkpoint {str(path)!r} is not an aemcarl checkpoint ({kind})") from None
    if not isinstance(blob, dict) or "state_dict" not in blob:
        raise CheckpointMismatch(f"checkpoint {str(path)!r} is not an aemcarl checkpoint (no state_dict)")
    if blob.get("policy") != policy:
        raise CheckpointMismatch(
            f"checkpoint {str(path)!r} holds a {blob.get('policy')!r} model, not {policy!r}: "
            f"use --policy {blob.get('policy')} or another checkpoint"
        )
    own, theirs = model.state_dict(), blob["state_dict"]
    missing = sorted(set(own) - set(theirs))
    extra = sorted(set(theirs) - set(own))
    if missing or extra:
        raise CheckpointMismatch(
            f"checkpoint {str(path)!r} does not fit {policy!r}: missing {missing[:3]}, unexpected {extra[:3]}"
        )
    for key, tensor in own.items():
        if tensor.shape != theirs[key].shape:
            raise CheckpointMismatch(
                f"checkpoint {str(path)!r}: {key} has shape {tuple(theirs[key].shape)}, "
                f"the model expects {tuple(tensor.shape)}"
            )
    model.load_state_dict(theirs)
    manifest_path = path.with_suffix(".json")
    return json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
