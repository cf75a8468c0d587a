#!/usr/bin/env bash
# The main job: install what is missing, build, check the example task and draw its
# phase/event diagram (build/<scene>.svg), then run the grasp scene in the Bullet world
# (outputs in runs/grasp_cube/: summary.json, events.jsonl, signals.csv).
#
#   scripts/main-job.sh [SCENE]     SCENE defaults to scenes/examples/two_finger_grasp.yaml
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scene="${1:-scenes/examples/two_finger_grasp.yaml}"
if [[ ! -f "$scene" ]]; then
  echo "main-job.sh: no scene file $scene" >&2
  exit 2
fi
svg="build/$(basename "${scene%.*}").svg"

scripts/setup.sh
cmake --preset default
cmake --build --preset default
build/bin/dexphase check "$scene"
build/bin/dexphase graph "$scene" -o "$svg"
echo "main-job.sh: wrote $svg"
build/bin/dexphase run scenes/grasp_cube.yaml --out runs/grasp_cube
