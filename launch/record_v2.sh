#!/usr/bin/env bash
# Record v2 (issue 31): every DisCor configuration of the tabular record re-run with the paper's
# temperature rule (App. H.2), the replication on this CPU, the eta sensitivity and the
# latch-off ordering, as named steps run in the order given (default: all, in this order).
# Run from the repository root on a clean checkout; each sweep writes its runs under
# results/runs/<preset>/ (analysis/record.py copies them into results/).
#   bash launch/record_v2.sh discor bound tree replication true_error eta replay_base latch dirty
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python}
run() { echo "== $(date -u +%H:%M:%S) $*"; "$PY" -m discor_platform "$@" hydra/launcher=local_parallel; }
[ $# -gt 0 ] || set -- discor bound tree replication true_error eta replay_base latch dirty
for step in "$@"; do
  case $step in
    # rows 1, 2, 5, 7: DisCor and the oracle, 8 MDPs x 2 entropies x 4 seeds (128 runs)
    discor) run experiment=tabular_exact 'algo/weighting=discor,discor_oracle' ;;
    # rows 1, 2, 7: Delta_0 from the reward bound (64)
    bound) run experiment=tabular_exact algo/weighting=discor algo.weighting.delta_init=reward_bound ;;
    # row 6: the tree (48)
    tree) run experiment=tabular_tree 'algo/weighting=discor,discor_oracle' ;;
    # the replication table: record runs re-run on this machine's CPU (3 MDPs x 3 distributions, 36)
    replication) run experiment=tabular_exact env=grid16randomobs,grid16randomsparse,cliffwalk \
                   'algo/weighting=uniform,replay,onpolicy' algo.alpha=0.01 ;;
    # the variants of rows 1, 2 (3 MDPs, entropy 0.01; DisCor and the oracle are the discor step's runs,
    # fixed tau does not use the rule): Delta_0 = |Q_0 - Q*| (12)
    true_error) run experiment=tabular_discor_variants algo/weighting=discor algo.weighting.delta_init=true_error ;;
    # the sensitivity row at entropy 0.01 on the replication's 3 MDPs: eta per FQI iteration 0.05
    # (0.005 per Adam step of an ~11-step fit) and 0.5, beside the default 0.005 (24)
    eta) run experiment=tabular_exact env=grid16randomobs,grid16randomsparse,cliffwalk algo/weighting=discor \
           'algo.weighting.tau_rate=0.05,0.5' algo.alpha=0.01 ;;
    # DisCor on the replay base at entropy 0.01 (32)
    replay_base) run experiment=tabular_exact algo/weighting=discor algo.weighting.exact_base=replay algo.alpha=0.01 ;;
    # row 1's ordering without the rtol latch (up to 300 Adam steps every fit): uniform, DisCor and the
    # oracle on 3 MDPs at entropy 0.01 (36; a run takes ~150-270 s here against ~25 s latched, so entropy
    # 0.1 and the other three distributions, another ~3 h on 2 cores, are left out)
    latch) run experiment=tabular_exact env=grid16randomobs,grid16randomsparse,cliffwalk \
             'algo/weighting=uniform,discor,discor_oracle' algo.alpha=0.01 algo.legacy_rtol_latch=false ;;
    # the runs recorded from a dirty tree, re-run from a clean one: the tree's depth-6 on-policy and
    # replay (7 of their 8 runs were dirty) and the quickstart (1 of 9)
    dirty) run experiment=tabular_tree env.depth=6 'algo/weighting=onpolicy,replay' threads=1
           run experiment=quickstart ;;
    *) echo "record_v2.sh: unknown step '$step'; valid: discor bound tree replication true_error eta replay_base latch dirty" >&2; exit 2 ;;
  esac
done
