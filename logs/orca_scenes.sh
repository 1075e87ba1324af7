#!/bin/bash
cd /work/main && source .venv/bin/activate
export OMP_NUM_THREADS=1
mkdir -p results/scenes
for s in corridor doorway pillars circle_obstacles room; do for n in 10 20; do
  aemcarl evaluate --policy orca --preset paper --scenario $s --humans $n --cases 200 --workers 1 --no-progress --out results/scenes/orca_${s}_$n.json > results/scenes/orca_${s}_$n.txt 2>&1
done; done
