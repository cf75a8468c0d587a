#!/usr/bin/env bash
# The main job: install what is missing, build, check the example task and draw its
# phase/event diagram (build/two_finger_task.svg).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scene=scenes/examples/two_finger_task.yaml
scripts/setup.sh
cmake --preset default
cmake --build --preset default
build/bin/dexphase check "$scene"
build/bin/dexphase graph "$scene" -o build/two_finger_task.svg
echo "main-job.sh: wrote build/two_finger_task.svg"
