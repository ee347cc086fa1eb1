#!/usr/bin/env bash
# Issue 21's long job (docs/skills.md, "To be run"), every step resumable: restore the
# committed datasets from data/ into $W2S_DATA, record the banded demonstrations,
# train the skill, (grasp) sweep its gripper offset on validation and choose it,
# measure its start domain, then the test evaluations (bands all, horizontal, open).
# After each step what it finished is copied back into data/
# (scripts/tools/job_data.py), to be committed before the session ends. Rerun it as
# it is to go on where it stopped.
#
#   W2S_DATA=~/w2s_data WORKERS=2 scripts/tools/skills_bands_job.sh [grasp|place]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
D=${W2S_DATA:-$HOME/w2s_data}
W2S=${W2S:-w2s}
PY=${PYTHON:-python}
TASK=${1:-grasp}
FN=w2s_drake.oracles.oracle_episode:run_unvalidated_oracle_episode
BANDS=top=1,oblique=1,horizontal=1
RAY=(--backend ray --workers "${WORKERS:-2}")
mkdir -p "$D" "$ROOT/data/demos"

"$PY" "$ROOT/scripts/tools/job_data.py" restore "$ROOT/data/demos" --to "$D"
# Checkpoints and evaluations resume from their own files: copied back as they are
# where this machine has none.
for kind in skills eval; do
  mkdir -p "$ROOT/data/$kind" "$D/$kind"
  for dir in "$ROOT/data/$kind"/*/; do
    [ -d "$dir" ] && [ ! -e "$D/$kind/$(basename "$dir")" ] && cp -r "$dir" "$D/$kind/"
  done
done

demos() {  # episodes split seed name
  "$W2S" demos --task "$TASK" --episodes "$1" --split "$2" --seed "$3" \
    --episode-fn "$FN" --approach-bands "$BANDS" --out "$D/$4" "${RAY[@]}" \
    --json --no-progress
  "$PY" "$ROOT/scripts/tools/job_data.py" save "$D/$4" --to "$ROOT/data/demos"
}
demos 200 val 4 "oracle_val_${TASK}_bands_v2"
demos 1000 train 3 "${TASK}_train_bands_v2"

SKILL="$D/skills/${TASK}_cpu_bands_v2"
"$W2S" train-skill --task "$TASK" --data "$D/${TASK}_train_bands_v2" \
  --val-data "$D/oracle_val_${TASK}_bands_v2" --out "$SKILL" --preset cpu \
  --epochs 12 --seed 0 --threads 2 --resume --no-progress --json
mkdir -p "$ROOT/data/skills/${TASK}_cpu_bands_v2"
cp -r "$SKILL/." "$ROOT/data/skills/${TASK}_cpu_bands_v2/"

if [ "$TASK" = grasp ]; then
  for x in 0 0.5 1 1.5 2; do
    "$W2S" eval-skill --task grasp --checkpoint "$SKILL" --episodes 50 --split val \
      --seed 1 --no-oracle --approach-band all --gripper-logit-offset "$x" \
      --out "$D/eval/grasp_bands_v2_val_off$x" "${RAY[@]}" --json
    cp -r "$D/eval/grasp_bands_v2_val_off$x" "$ROOT/data/eval/"
  done
  # The offset by its fixed rule (the script's docstring), on validation only.
  "$PY" "$ROOT/scripts/tools/choose_gripper_offset.py" --checkpoint "$SKILL" \
    "$D"/eval/grasp_bands_v2_val_off{0,0.5,1,1.5,2}
  cp "$SKILL/gripper.json" "$ROOT/data/skills/${TASK}_cpu_bands_v2/"
fi
# Where the skill starts from (skills/start_sampler.py), from its own demos.
"$PY" "$ROOT/scripts/tools/start_domain.py" --data "$D/${TASK}_train_bands_v2" --out "$SKILL"
cp "$SKILL/start_domain.json" "$ROOT/data/skills/${TASK}_cpu_bands_v2/"

# The test evaluations (docs/skills.md, "To be run", step 3): every band in equal
# shares, horizontal approaches alone, then the open episodes' own choice.
for band in all horizontal ""; do
  name="${TASK}_bands_v2_test_${band:-open}"
  "$W2S" eval-skill --task "$TASK" --checkpoint "$SKILL" --episodes 200 --split test \
    --seed 0 ${band:+--approach-band $band} --out "$D/eval/$name" "${RAY[@]}" \
    --json --no-progress
  cp -r "$D/eval/$name" "$ROOT/data/eval/"
done
