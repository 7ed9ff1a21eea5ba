#!/usr/bin/env bash
# Regenerates every report of this record from its runs' small files, then the numbers of
# README.md (tables.md, verdicts.md) and the paper figures (figures/). Run from the repository
# root: bash results/regenerate.sh [experiment ...]
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python}
exps=("$@")
[ ${#exps[@]} -gt 0 ] || exps=(quickstart gym gym_noisy tabular_motivation tabular_tree tabular_sampled tabular_discor_variants tabular_exact tabular_latch_off replication)
for e in "${exps[@]}"; do
  "$PY" -m discor_platform.report "results/$e/runs" --out "results/$e" --compress
  if [ "$e" = tabular_tree ]; then
    "$PY" -m discor_platform.analysis.solve results/tabular_tree/runs --by env.depth \
      --criterion 'value_error<=0.01' --criterion 'normalized_return>=0.9' --out results/tabular_tree
  fi
done
"$PY" results/tables.py > results/tables.md
"$PY" results/verdicts.py > results/verdicts.md
"$PY" results/paper_figures.py
