#!/bin/bash
# after the teacher evaluations: the recordings with every shipped policy (at-fault collisions), resumable
cd /work/main && source .venv/bin/activate
export OMP_NUM_THREADS=1
while kill -0 21260 2>/dev/null; do sleep 30; done
aemcarl benchmark --suite realcrowd --out results/realcrowd --no-render > logs/realcrowd.log 2>&1
