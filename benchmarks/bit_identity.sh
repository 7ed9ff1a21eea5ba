#!/usr/bin/env bash
# Are two commits' results the same bytes? Runs the quickstart (9 runs), a seeds=2 DisCor-SAC run,
# a tabular exact-mode DisCor run, the three sampled-mode tabular distributions (onpolicy,
# uniform_sa, discor_oracle), a Pong DisCor-DQN smoke run, DisCor-SAC with a shared next action and
# double DisCor-DQN on CartPole (the paths where the agent reuses its proposal) at each commit (a git worktree
# each, one after the other; one torch thread each, as the thread governor would pick another count
# on a loaded machine and change the last bits of a sum), then compares every eval.csv by path.
#   bash benchmarks/bit_identity.sh <old-commit> [<new-commit>, default HEAD]
# WORK=<dir of an earlier call> reuses the outputs of a commit that finished there (its out-<commit>/.done).
set -euo pipefail
export LC_ALL=C
cd "$(dirname "$0")/.."
PY=${PYTHON:-$PWD/.venv/bin/python}
old=$1 new=${2:-HEAD}
work=${WORK:-$(mktemp -d)}
for c in "$old" "$new"; do
  tree="$work/tree-$c" out="$work/out-$c"
  [ -f "$out/.done" ] && continue
  rm -rf "$out"
  git worktree add -f --detach "$tree" "$c" >/dev/null
  mkdir -p "$out"
  (cd "$out" && export PYTHONPATH="$tree" &&
   "$PY" -m discor_platform experiment=quickstart trainer.progress_bar=false threads=1 >/dev/null &&
   "$PY" -m discor_platform env=pendulum algo=discor_sac seeds=2 trainer.total_steps=2000 trainer.warmup_steps=500 \
     trainer.eval_every=1000 trainer.progress_bar=false threads=1 hydra.run.dir="$out/fused" >/dev/null &&
   "$PY" -m discor_platform env=grid16randomobs algo=fqi trainer=exact algo/weighting=discor trainer.total_steps=30 \
     trainer.progress_bar=false threads=1 hydra.run.dir="$out/exact" >/dev/null &&
   for w in onpolicy uniform_sa discor_oracle; do
     "$PY" -m discor_platform env=grid16randomobs algo=dqn algo/weighting=$w trainer.total_steps=640 \
       trainer.progress_bar=false threads=1 hydra.run.dir="$out/sampled_$w" >/dev/null || exit 1
   done &&
   "$PY" -m discor_platform experiment=smoke env=pong algo=discor_dqn trainer.progress_bar=false threads=1 \
     hydra.run.dir="$out/pong" >/dev/null &&
   "$PY" -m discor_platform env=pendulum algo=discor_sac algo.weighting.next_actions=shared trainer.total_steps=1500 \
     trainer.warmup_steps=500 trainer.eval_every=750 trainer.progress_bar=false threads=1 \
     hydra.run.dir="$out/shared" >/dev/null &&
   "$PY" -m discor_platform experiment=smoke env=cartpole algo=discor_dqn algo.double=true trainer.progress_bar=false \
     threads=1 hydra.run.dir="$out/double" >/dev/null)
  touch "$out/.done"
  git worktree remove --force "$tree"
done
# run folders by path, less the config hash in their names (a renamed key changes it, not the run)
list() { (cd "$1" && find . -name eval.csv | sed -E 's/-[0-9a-f]{8}(\/|$)/\1/' | paste - <(find . -name eval.csv) | sort); }
same=0 differ=0
while IFS=$'\t' read -r key a b; do
  if cmp -s "$work/out-$old/$a" "$work/out-$new/$b"; then same=$((same + 1)); else differ=$((differ + 1)); echo "differs: $key"; fi
done < <(join -t $'\t' <(list "$work/out-$old") <(list "$work/out-$new"))
[ "$same" -gt 0 ] || { echo "no eval.csv in common"; exit 1; }
echo "eval.csv files: $same identical, $differ different ($old vs $new; outputs in $work)"
[ "$differ" -eq 0 ]
