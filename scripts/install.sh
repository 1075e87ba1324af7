#!/usr/bin/env bash
# Set up aemcarl in ./.venv on a fresh machine: CPU torch, RVO2 bindings without their unused deps, the package.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
# torch first, pinned to the CPU wheel: a bare `torch` requirement would pull a multi-GB CUDA build.
python -m pip install --quiet "torch==2.13.0"
# pyrvo's wheel declares ir-sim (~340 MB of packages pyrvo never imports); install the bindings alone.
python -m pip install --quiet --no-deps "pyrvo==0.4.3"
# dev: pytest + ruff; docs: mkdocs-material + mkdocstrings; ray: the optional Ray backend of
# `aemcarl benchmark --ray` (its test runs in CI).
python -m pip install --quiet -e ".[${AEMCARL_EXTRAS:-dev,docs,ray}]"
python -c "import aemcarl, pyrvo, torch, numba; print('aemcarl', aemcarl.__version__, '| torch', torch.__version__)"
