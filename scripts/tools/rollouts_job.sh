#!/usr/bin/env bash
# Issue 14's long job (docs/affordance.md, "State"): the affordance rollouts of the
# shipped skill, every step resumable. Restores the committed rollout datasets from
# data/rollouts into $W2S_DATA, records the validation and test scenes ($EVAL_SCENES
# each, 100 by default: 2,000 simulated rollouts at 20 starts a scene, issue 14), then the
# training scenes in chunks of $CHUNK (so that data/ gains a commit-sized step every
# chunk), and after each step copies what it finished back into data/rollouts
# (scripts/tools/job_data.py), to be committed before the session ends. Rerun it as
# it is to go on where it stopped; TRAIN_SCENES may grow between runs.
#
#   W2S_DATA=~/w2s_data WORKERS=2 scripts/tools/rollouts_job.sh [grasp|place]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
D=${W2S_DATA:-$HOME/w2s_data}
W2S=${W2S:-w2s}
PY=${PYTHON:-python}
TASK=${1:-grasp}
# Repo-relative, as the rollouts record it (the job runs from the repo root).
SKILL=${SKILL:-models/skills/${TASK}_cpu}
NAME=${NAME:-rollouts_${TASK}_bands_v2}
CHUNK=${CHUNK:-50}
TRAIN_SCENES=${TRAIN_SCENES:-1000}
cd "$ROOT"
mkdir -p "$D" data/rollouts
"$PY" scripts/tools/job_data.py restore data/rollouts --to "$D"

rollouts() {  # split seed scenes
  "$W2S" rollouts --task "$TASK" --skill "$SKILL" --env-types 1-6 --split "$1" \
    --seed "$2" --scenes "$3" --out "$D/${NAME}_$1" \
    --backend ray --workers "${WORKERS:-2}" --json --no-progress
  "$PY" scripts/tools/job_data.py save "$D/${NAME}_$1" --to data/rollouts
}
rollouts val 1 "${EVAL_SCENES:-100}"
rollouts test 2 "${EVAL_SCENES:-100}"
for ((n = CHUNK; n < TRAIN_SCENES + CHUNK; n += CHUNK)); do
  rollouts train 0 $((n < TRAIN_SCENES ? n : TRAIN_SCENES))
done
