#!/bin/bash
# obstacle-aware training, seed 0: SARL now, AEMCARL once the AEMCARL teacher run is done
cd /work/main && source .venv/bin/activate
export OMP_NUM_THREADS=1
COMMON="--preset paper --scenario obstacle_mix --humans 5-20 --seeds 0 --il-epochs 10 --episodes 3000 --train-batches 10 --val-interval 1000 --validation obstacles --val-cases 30 --test-cases 0 --no-progress"
aemcarl train --policy sarl_obstacles --out runs/obstacles/sarl $COMMON > logs/obst_sarl.log 2>&1
while kill -0 18115 2>/dev/null; do sleep 20; done
aemcarl train --policy aemcarl_obstacles --out runs/obstacles/aemcarl $COMMON > logs/obst_aemcarl.log 2>&1
