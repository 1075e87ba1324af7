#!/bin/bash
# the shipped evaluations before (results/, last session) and after the obstacle work, episode by episode
cd /work/main && source .venv/bin/activate
export OMP_NUM_THREADS=1
aemcarl evaluate --policy sarl_paper --preset paper --humans 15 --cases 500 --workers 1 --no-progress --out results/after/sarl_paper_paper_15.json > results/after/sarl_paper_paper_15.txt 2>&1
aemcarl evaluate --policy search_cv --preset paper --humans 10 --cases 500 --workers 1 --no-progress --out results/after/search_cv_paper_10.json > results/after/search_cv_paper_10.txt 2>&1
