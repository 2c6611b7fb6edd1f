#!/usr/bin/env bash
# Train the grasp recipe once per seed, then export the runs as one ensemble policy file that
# acts with the mean of its members' actions (docs/RESULTS.md: seeds disagree, and their mean grasps better
# than any one of them). Each member is one run of examples/grasp_tools.yaml (40 iterations of DAgger),
# about 14 minutes on 2 CPU cores; the shipped pretrained:grasp is this script's file for seeds 0-4.
#
#   bash examples/train_grasp_ensemble.sh OUT.pt [SEED ...]        (default seeds: 0 1 2 3 4)
#   .venv/bin/skillforge eval OUT.pt task.objects=tools trials=100
#
# Extra keys for every member go in SKILLFORGE_OVERRIDES, e.g. SKILLFORGE_OVERRIDES="run.root=/data/runs".
set -euo pipefail

if [[ $# -lt 1 || "$1" != *.pt ]]; then
  echo "usage: bash examples/train_grasp_ensemble.sh OUT.pt [SEED ...]  (OUT.pt: the ensemble file to write)" >&2
  exit 2
fi
target="$1"
shift
seeds=("$@")
[[ ${#seeds[@]} -gt 0 ]] || seeds=(0 1 2 3 4)
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${SKILLFORGE_BIN:-$here/.venv/bin}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"

runs=()
for seed in "${seeds[@]}"; do
  echo "== member seed=$seed" >&2
  # shellcheck disable=SC2086  # the overrides are words on purpose
  run_dir="$("$bin/skillforge" run config="$here/examples/grasp_tools.yaml" seed="$seed" ${SKILLFORGE_OVERRIDES:-} \
    | tail -n 1)"
  [[ -d "$run_dir" ]] || { echo "member seed=$seed wrote no run directory (last line: $run_dir)" >&2; exit 1; }
  runs+=("$run_dir")
done
"$bin/python" -m skillforge.plugins.learners.ppo.export "${runs[@]}" "$target"
