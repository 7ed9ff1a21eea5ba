#!/usr/bin/env bash
# Record v2 (issue 31): every DisCor configuration of the tabular record re-run with the paper's
# temperature rule (App. H.2), then the eta sensitivity, the replication on this CPU and the
# latch-off ordering. Run from the repository root on a clean checkout; each sweep writes its
# runs under results/runs/<preset>/ (analysis/record.py copies them into results/).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python}
run() { echo "== $(date -u +%H:%M:%S) $*"; "$PY" -m discor_platform "$@" hydra/launcher=local_parallel; }
step=${1:-all}
if [[ $step == all || $step == discor ]]; then
  # rows 1, 2, 5, 7: DisCor and the oracle, 8 MDPs x 2 entropies x 4 seeds
  run experiment=tabular_exact 'algo/weighting=discor,discor_oracle'
  run experiment=tabular_exact algo/weighting=discor algo.weighting.delta_init=reward_bound
  run experiment=tabular_exact algo/weighting=discor algo.weighting.exact_base=replay algo.alpha=0.01
  # the variants of rows 1, 2 (3 MDPs, entropy 0.01); fixed tau does not use the rule
  run experiment=tabular_discor_variants 'algo/weighting=discor,discor_oracle'
  run experiment=tabular_discor_variants algo/weighting=discor algo.weighting.delta_init=true_error
  # row 6: the tree
  run experiment=tabular_tree 'algo/weighting=discor,discor_oracle'
fi
if [[ $step == all || $step == replication ]]; then
  # the replication table: record runs re-run on this machine's CPU (3 MDPs x 3 distributions)
  run experiment=tabular_exact env=grid16randomobs,grid16randomsparse,cliffwalk \
    'algo/weighting=uniform,replay,onpolicy' algo.alpha=0.01
fi
if [[ $step == all || $step == eta ]]; then
  # the sensitivity row: eta per FQI iteration 0.05 (0.005 per Adam step of an ~11-step fit) and 0.5
  run experiment=tabular_exact algo/weighting=discor 'algo.weighting.tau_rate=0.05,0.5'
fi
if [[ $step == all || $step == latch ]]; then
  # row 1's ordering without the rtol latch (up to 300 Adam steps every fit), 3 MDPs x 2 entropies
  run experiment=tabular_exact env=grid16randomobs,grid16randomsparse,cliffwalk algo.legacy_rtol_latch=false
fi
