#!/usr/bin/env bash
# The test suite: install what is missing, configure and build the default preset, run
# every test. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scripts/setup.sh
cmake --preset default
cmake --build --preset default -j2
ctest --preset default --output-on-failure -j2
