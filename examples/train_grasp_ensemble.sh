#!/usr/bin/env bash
# Train the grasp recipe once per seed, then export the runs as one ensemble policy file that
# acts with the mean of its members' actions (docs/RESULTS.md: seeds disagree, and their mean grasps better
# than any one of them). Each member is one run of examples/grasp_tools.yaml (40 iterations of DAgger),
# about 21-25 minutes on 2 CPU cores, two at a time. The shipped pretrained:grasp is this script's default: seeds 0-5.
#
#   bash examples/train_grasp_ensemble.sh OUT.pt [SEED ...]        (default seeds: 0 1 2 3 4 5)
#   .venv/bin/skillforge eval OUT.pt task.objects=tools trials=100
#
# Extra keys for every member go in SKILLFORGE_OVERRIDES, e.g. SKILLFORGE_OVERRIDES="run.root=/data/runs";
# SKILLFORGE_JOBS members train at once (default 2). The ensemble is deployed with the task keys in
# SKILLFORGE_DEPLOY (default "actions.grasp_height=0.0155", as pretrained:grasp is: the members train at 18 mm and
# close at 15.5, docs/RESULTS.md; SKILLFORGE_DEPLOY= keeps the training values).
set -euo pipefail

if [[ $# -lt 1 || "$1" != *.pt ]]; then
  echo "usage: bash examples/train_grasp_ensemble.sh OUT.pt [SEED ...]  (OUT.pt: the ensemble file to write)" >&2
  exit 2
fi
target="$1"
shift
seeds=("$@")
[[ ${#seeds[@]} -gt 0 ]] || seeds=(0 1 2 3 4 5)
if [[ $(printf '%s\n' "${seeds[@]}" | sort | uniq -d) ]]; then
  echo "seeds ${seeds[*]}: each seed once (two runs of one seed are the same member)" >&2
  exit 2
fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${SKILLFORGE_BIN:-$here/.venv/bin}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"

# Two members at a time by default: one member's learner fits on one core while its env workers wait, so a
# second member fills the idle core (two 40-iteration members took ~31 min side by side, ~29 alone).
jobs_at_once="${SKILLFORGE_JOBS:-2}"
outputs="$(mktemp -d)"
trap 'rm -rf "$outputs"; kill $(jobs -rp) 2>/dev/null || true' EXIT

member() {  # one recipe run; its stdout (the run directory is the last line) goes to $outputs/SEED
  # shellcheck disable=SC2086  # the overrides are words on purpose
  "$bin/skillforge" run config="$here/examples/grasp_tools.yaml" seed="$1" ${SKILLFORGE_OVERRIDES:-} > "$outputs/$1"
}

for seed in "${seeds[@]}"; do
  while (( $(jobs -rp | wc -l) >= jobs_at_once )); do
    wait -n || { echo "a member failed; stopping the others" >&2; exit 1; }
  done
  echo "== member seed=$seed" >&2
  member "$seed" &
done
while (( $(jobs -rp | wc -l) > 0 )); do
  wait -n || { echo "a member failed; stopping the others" >&2; exit 1; }
done

runs=()
for seed in "${seeds[@]}"; do
  run_dir="$(tail -n 1 "$outputs/$seed")"
  [[ -d "$run_dir" ]] || { echo "member seed=$seed wrote no run directory (last line: $run_dir)" >&2; exit 1; }
  runs+=("$run_dir")
done
deploy=()
for pair in ${SKILLFORGE_DEPLOY-actions.grasp_height=0.0155}; do deploy+=(--task "$pair"); done
"$bin/python" -m skillforge.plugins.learners.policies.export "${runs[@]}" "$target" "${deploy[@]}"
