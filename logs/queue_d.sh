#!/bin/bash
# the mixed teacher for SARL, seed 0, once the AEMCARL teacher run is done
cd /work/main && source .venv/bin/activate
export OMP_NUM_THREADS=1
while kill -0 18115 2>/dev/null; do sleep 20; done
aemcarl train --policy sarl --preset paper --seeds 0 --out runs/teacher/sarl_ceiling_orca --il-epochs 10 --episodes 3000 --train-batches 10 --val-interval 1000 --validation crowds --val-cases 50 --test-cases 0 --il-policy ceiling_orca --no-progress > logs/teacher_sarl_mixed.log 2>&1
