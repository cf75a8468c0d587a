#!/usr/bin/env bash
# The main job: install what is missing, build, check the paper's Acquire / Lift / Replace /
# Retract task and draw its phase/event diagram (build/<scene>.svg), run it in the Bullet
# world (phase/event sequence with times, and the outcome, on the terminal; outputs in
# runs/<scene>/), run it again with the Replace phase's alert action disabled, print the
# Figure 5 metrics of both runs side by side, and draw both runs' figures
# (runs/<scene>*/confidence.png, transition.png).
#
#   scripts/main-job.sh [SCENE]     SCENE defaults to scenes/acquire_lift_replace.yaml
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scene="${1:-scenes/acquire_lift_replace.yaml}"
if [[ ! -f "$scene" ]]; then
  echo "main-job.sh: no scene file $scene" >&2
  exit 2
fi
name="$(basename "${scene%.*}")"
svg="build/$name.svg"

scripts/setup.sh
cmake --preset default
cmake --build --preset default --target dexphase
dexphase=build/bin/dexphase
"$dexphase" check "$scene"
"$dexphase" graph "$scene" -o "$svg"
echo "main-job.sh: wrote $svg"

status=0
echo "== $name"
"$dexphase" run "$scene" --out "runs/$name" || status=$?
"$dexphase" plot "runs/$name"
if grep -q "^  *- name: Lower" "$scene"; then
  echo "== $name without the alert action (task.phases.Lower.alerts={})"
  "$dexphase" run "$scene" --set 'task.phases.Lower.alerts={}' --out "runs/$name-no-alert" >/dev/null || status=$?
  "$dexphase" plot "runs/$name-no-alert"
  python3 scripts/figure5_table.py "runs/$name" "runs/$name-no-alert"
fi
exit "$status"
