#!/usr/bin/env bash
# Ceiling-tile installation from demonstration videos, the whole chain in one run:
#   1. demos       `skillforge demos` films DEMOS_N demonstrations (DEMOS_VALIDATION of them held out of fitting)
#   2. translator  `learner=context_translation` fits the seed paper's context-translation model on them
#   3. policy      examples/tile_install.yaml: rsl-rl PPO from the reward learned from video (reward=lfd, eqs. 8-10)
#                  with that translator; the env's success flag is logged, never fed to the learner
#   4. eval        `skillforge eval` of the policy in fresh contexts (EVAL_SEED), the random policy beside it
# Every stage's run directory, and eval.json, go under OUT_DIR; nothing is overwritten (each run gets its own).
#
#   bash examples/tile_chain.sh OUT_DIR
#
# Every stage sees the grid open beyond the target (task.grid.open_beyond=true, the example's scene), so the
# translator's judge finds the target cell from the simulator (learner.judge.cell=known: several cells are empty).
# Knobs (environment variables; the defaults are the recipe of pretrained:tile-translator-open and
# pretrained:tile-install, docs/RESULTS.md):
#   SKILLFORGE_TASK     more task keys every stage gets (default: none)
#   DEMOS_N=220 DEMOS_VALIDATION=20 DEMOS_SEED=0    the demonstrations (200 to fit; the paper's count is 55)
#   TRANSLATOR_STEPS=3000                           the translator's optimisation steps
#   TRANSLATOR_KEYS="learner.validate_every=1000"   more learner.* keys for the translator run
#   POLICY_KEYS                                     more keys for the PPO run (learner.max_wall_time_s=..., seed=...)
#   EVAL_TRIALS=100 EVAL_SEED=777001                the evaluation (another seed: another fresh set of contexts)
set -euo pipefail

if [[ $# -ne 1 ]]; then
  echo "usage: bash examples/tile_chain.sh OUT_DIR  (OUT_DIR: where the four stages' runs are written)" >&2
  exit 2
fi
out="$1"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${SKILLFORGE_BIN:-$here/.venv/bin}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
# shellcheck disable=SC2206  # the keys are words on purpose
task=(task.grid.open_beyond=true ${SKILLFORGE_TASK:-})
# shellcheck disable=SC2206
translator_keys=(${TRANSLATOR_KEYS:-learner.validate_every=1000})
# shellcheck disable=SC2206
policy_keys=(${POLICY_KEYS:-})

last_line() {  # a command's last line of stdout: the path it wrote
  tail -n 1 "$1"
}

echo "== 1/4 demos" >&2
"$bin/skillforge" demos task=tile n="${DEMOS_N:-220}" validation="${DEMOS_VALIDATION:-20}" seed="${DEMOS_SEED:-0}" \
  views=iso,bottom "${task[@]}" run.root="$out" > "$out/demos.out"
demos="$(last_line "$out/demos.out")"
[[ -d "$demos" ]] || { echo "demos wrote no dataset (last line: $demos)" >&2; exit 1; }

echo "== 2/4 translator on $demos" >&2
"$bin/skillforge" run task=tile learner=context_translation learner.demos="$demos" \
  learner.train.steps="${TRANSLATOR_STEPS:-3000}" learner.judge.cell=known "${task[@]}" \
  "${translator_keys[@]}" run.root="$out" \
  > "$out/translator.out"
translator="$(last_line "$out/translator.out")/checkpoints/translator.pt"
[[ -f "$translator" ]] || { echo "the translator run wrote no $translator" >&2; exit 1; }

echo "== 3/4 policy: PPO from reward=lfd with $translator" >&2
"$bin/skillforge" run config="$here/examples/tile_install.yaml" reward.translator="$translator" "${task[@]}" \
  "${policy_keys[@]}" run.root="$out" > "$out/policy.out"
policy="$(last_line "$out/policy.out")"
[[ -d "$policy" ]] || { echo "the policy run wrote no run directory (last line: $policy)" >&2; exit 1; }

echo "== 4/4 eval of $policy" >&2
"$bin/skillforge" eval "$policy" trials="${EVAL_TRIALS:-100}" seed="${EVAL_SEED:-777001}" record=0 --json \
  > "$out/eval.json"
cat "$out/eval.json"
