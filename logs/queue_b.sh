#!/bin/bash
# core B: after SARL's teacher run, the teacher experiment's evaluations
cd /work/main && source .venv/bin/activate
while kill -0 18118 2>/dev/null; do sleep 20; done
export OMP_NUM_THREADS=1
aemcarl benchmark --suite benchmarks/teacher/orca_taught.toml --out results/teacher_orca --no-render
aemcarl benchmark --suite benchmarks/teacher/ceiling_taught.toml --out results/teacher_ceiling --no-render
