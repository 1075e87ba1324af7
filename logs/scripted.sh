#!/bin/bash
cd /work/main && source .venv/bin/activate
export OMP_NUM_THREADS=1
for p in orca linear rvo; do for n in 5 10 15 20; do
  aemcarl evaluate --policy $p --preset paper --humans $n --cases 500 --workers 1 --no-progress --out results/${p}_paper_$n.json > results/${p}_paper_$n.txt 2>&1
done; done
