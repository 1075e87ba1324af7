#!/usr/bin/env bash
# Ship a run's best checkpoint in the package and record its test metrics (500 cases) in its manifest.
#   scripts/ship_checkpoint.sh RUN_DIR POLICY PRESET [HUMANS...]     e.g. runs/sarl sarl crowdnav 5
# A POLICY of the form NAME@SEED ships one training seed (checkpoints/NAME/seeds/NAME@SEED.pt). A POLICY
# other than the one trained (e.g. sarl_robust from a sarl run) must be a registry name of the same network.
# WORKERS=N plays the evaluations on N processes (default: one per core; results do not depend on it).
set -euo pipefail
cd "$(dirname "$0")/.."
run=$1 name=$2 preset=$3
shift 3
dest=src/aemcarl/checkpoints/$name
if [[ $name == *@* ]]; then dest=src/aemcarl/checkpoints/${name%@*}/seeds; fi
mkdir -p "$dest"
cp "$run/best.pt" "$dest/$name.pt"
cp "$run/best.json" "$dest/$name.json"
# the commit and command are those the run started from (its config.json), whatever HEAD is now
# a run shipped under another registry name of the same network (sarl -> sarl_robust) says so
.venv/bin/python - "$run/config.json" "$dest/$name.json" "${name%@*}" <<'PY'
import json, sys
started, manifest = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
manifest["commit"], manifest["command"] = started["commit"], started["command"]
if manifest["policy"] != sys.argv[3]:
    manifest["provenance_note"] = (f"trained as --policy {manifest['policy']} (the same network) and shipped as "
                                   f"{sys.argv[3]}")
    manifest["policy"] = sys.argv[3]
    import torch
    weights = sys.argv[2][: -len(".json")] + ".pt"
    blob = torch.load(weights, map_location="cpu", weights_only=True)
    blob["policy"] = sys.argv[3]
    torch.save(blob, weights)
json.dump(manifest, open(sys.argv[2], "w"), indent=2)
PY
# each evaluation's per-case episodes stay in runs/shipped/ (out of git), for paired tests without a replay
mkdir -p runs/shipped
for humans in "${@:-5}"; do
  .venv/bin/aemcarl evaluate --policy "$name" --preset "$preset" --humans "$humans" --phase test --cases 500 --record \
    ${WORKERS:+--workers "$WORKERS"} --out "runs/shipped/$name-${humans}h.json"
done
rm -f "$dest"/*.lock
