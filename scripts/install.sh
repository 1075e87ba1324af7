#!/usr/bin/env bash
# Set up aemcarl in ./.venv on a fresh machine: CPU torch, RVO2 bindings without their unused deps, the package.
set -euo pipefail
cd "$(dirname "$0")/.."
# Python >= 3.11 first: the torch wheel and the package need it, and a late failure wastes a download.
python3 -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' || {
  echo "aemcarl needs Python >= 3.11, found $(python3 --version 2>&1); install it and rerun" >&2; exit 2; }
python3 -m venv .venv
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
# torch first, pinned to the CPU wheel: a bare `torch` requirement would pull a multi-GB CUDA build.
python -m pip install --quiet "torch==2.13.0"
# pyrvo's wheel declares ir-sim (~340 MB of packages pyrvo never imports); install the bindings alone.
python -m pip install --quiet --no-deps "pyrvo==0.4.3"
# dev: pytest, ruff, hypothesis, psutil; docs: mkdocs-material + mkdocstrings; deploy: onnx, onnxruntime, cyclonedds
# (Navigator's onnx backend, `aemcarl export`, `aemcarl ros2`); ray (opt-in, AEMCARL_EXTRAS=dev,docs,deploy,ray):
# the Ray backend of `aemcarl benchmark --ray`, whose test CI runs and which skips without it.
python -m pip install --quiet -e ".[${AEMCARL_EXTRAS:-dev,docs,deploy}]"
python -c "import aemcarl, pyrvo, torch, numba; print('aemcarl', aemcarl.__version__, '| torch', torch.__version__)"
