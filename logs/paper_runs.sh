#!/bin/bash
# issue 28 4a: AEMCARL and SARL, one seed each, at the full aemcarl_paper schedule; resumed where a run exists
cd /work/main && source .venv/bin/activate
export OMP_NUM_THREADS=1
run() {  # policy folder
  local args="--policy $1 --preset paper --schedule aemcarl_paper --validation crowds --val-cases 50 --val-interval 300 --seeds 0 --test-cases 500 --out runs/paper/$2 --no-progress"
  if [ -f runs/paper/$2/seed0/config.json ]; then args="$args --resume"; fi
  aemcarl train $args >> logs/paper_$2.log 2>&1
}
run aemcarl aemcarl &
run sarl_paper sarl &
wait
