"""Files aemcarl writes and reads: atomic writes, JSON, checkpoints with their manifests.

Every layer above the simulator saves through here, so a kill never leaves half a file. A
shipped checkpoint is `<name>.pt` (tensors only: `torch.load(weights_only=True)` works) plus
`<name>.json`, its manifest: policy, simulator config, training config, command, commit,
train_seconds, machine, test_metrics.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from aemcarl.errors import CheckpointMismatch, ConfigError

if TYPE_CHECKING:  # torch is imported where it is used: JSON helpers need no torch
    import torch
    from torch import nn


def atomic_write(path: Path, write: Callable[[str], object]) -> None:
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
    import torch

    atomic_write(path, lambda tmp: torch.save(obj, tmp))


def save_json(obj: object, path: Path) -> None:
    """JSON with indentation, atomically."""
    def write(tmp: str) -> None:
        with open(tmp, "w") as handle:
            json.dump(obj, handle, indent=2, default=float)
            handle.write("\n")

    atomic_write(path, write)


def rewrite_section(path: Path, begin: str, end: str, body: str) -> None:
    """Replace the text between the marker lines `begin` and `end` of a text file (generated tables in docs)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{str(path)!r}: no such page (a section is rewritten in place, between its markers)")
    text = path.read_text()
    if begin not in text or end not in text:
        raise ConfigError(f"{str(path)!r} lacks the markers {begin!r} ... {end!r}")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)

    def write(tmp: str) -> None:
        Path(tmp).write_text(f"{head}{begin}\n{body}\n{end}{tail}")

    atomic_write(path, write)


def git_commit() -> str:
    """The current git commit of the source tree, with `-dirty` when it has uncommitted changes."""
    root = Path(__file__).resolve().parents[2]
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
    import torch

    system = f"{platform.system()} {platform.release()}"
    return f"{platform.machine()} {os.cpu_count()} cores, {system}, torch {torch.__version__}"


def save_weights(model: nn.Module, path: Path, manifest: dict) -> None:
    """Ship a model: tensors in `path`, its manifest beside it (same stem, `.json`)."""
    save_torch({"policy": manifest["policy"], "state_dict": model.state_dict()}, Path(path))
    save_json(manifest, Path(path).with_suffix(".json"))


def read_manifest(checkpoint: Path) -> dict:
    """The manifest beside `checkpoint` (same stem, `.json`), or {} when it has none."""
    manifest_path = Path(checkpoint).with_suffix(".json")
    if not manifest_path.is_file():
        return {}
    try:
        manifest = json.loads(manifest_path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        kind = exc.__class__.__name__
        raise CheckpointMismatch(f"manifest {str(manifest_path)!r} is not valid JSON ({kind})") from None
    if not isinstance(manifest, dict):
        raise CheckpointMismatch(f"manifest {str(manifest_path)!r} is not a JSON object")
    return manifest


def load_weights(model: nn.Module, path: Path, policy: str, twin: str | None = None) -> None:
    """Load `path` into `model` after checking it was trained for `policy`.

    `twin`: the open-plane policy an obstacle-aware one may start from (`LearnedPolicySpec.open_plane_twin`):
    its weights load with each input layer one column wider, the obstacle-token flag's column zero, so the
    widened network computes exactly what the twin computed while every token is a person.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"checkpoint {str(path)!r} not found")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # any unreadable file (junk, truncated, pickled code) is the same user error
        reason = str(exc).splitlines()[0][:120] if str(exc) else exc.__class__.__name__
        raise CheckpointMismatch(f"checkpoint {str(path)!r} is not a readable aemcarl checkpoint (torch.load: "
                                 f"{reason}); pass a best.pt or checkpoint of `aemcarl train`") from None
    if not isinstance(blob, dict) or "state_dict" not in blob:
        raise CheckpointMismatch(f"checkpoint {str(path)!r} is not an aemcarl checkpoint (no state_dict)")
    widen = twin is not None and blob.get("policy") == twin
    if blob.get("policy") != policy and not widen:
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
    if widen:
        theirs = {key: _widened(value, own[key].shape) for key, value in theirs.items()}
    for key, tensor in own.items():
        if tensor.shape != theirs[key].shape:
            raise CheckpointMismatch(
                f"checkpoint {str(path)!r}: {key} has shape {tuple(theirs[key].shape)}, "
                f"the model expects {tuple(tensor.shape)}"
            )
    for key, tensor in theirs.items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise CheckpointMismatch(f"checkpoint {str(path)!r}: {key} holds non-finite weights (NaN or inf); "
                                     "the run that wrote it diverged: use an earlier checkpoint")
    model.load_state_dict(theirs)


def _widened(tensor: torch.Tensor, shape: torch.Size) -> torch.Tensor:
    """A (out, in) weight as (out, in + 1) with a zero last column; any other tensor as it is."""
    import torch

    if tensor.dim() == 2 and tuple(shape) == (tensor.shape[0], tensor.shape[1] + 1):
        return torch.cat([tensor, torch.zeros(tensor.shape[0], 1, dtype=tensor.dtype)], dim=1)
    return tensor
