#!/usr/bin/env bash
# The test suite: install what is missing, configure and build the default preset, run
# every test; then build the `tsan` preset (ThreadSanitizer) and run the threaded parts
# under it: the tests labelled hil, bridge and suite. Exits non-zero on any failure.
#
# DEXPHASE_TSAN=0 skips the ThreadSanitizer pass (e.g. for a quick local run).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

scripts/setup.sh
cmake --preset default
cmake --build --preset default -j2
ctest --preset default --output-on-failure -j2

if [[ "${DEXPHASE_TSAN:-1}" != "0" ]]; then
  echo "== ThreadSanitizer: the hil, bridge and suite tests (build-tsan/)"
  cmake --preset tsan
  cmake --build --preset tsan -j2
  ctest --preset tsan --output-on-failure -j2
fi
