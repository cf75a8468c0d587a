#!/usr/bin/env bash
# Byte-for-byte comparison of every shipped scene's run outputs (signals.csv and
# events.jsonl) between the work tree and a base commit (default: the parent commit, HEAD^).
# A refactoring must not change what a run computes: this is its check.
#
#   scripts/compare-outputs.sh [BASE]
#
# Builds `dexphase` at BASE in a scratch worktree (build/compare/base-src, its own build
# folder; ccache is used when installed) and in the work tree's build/ (the default
# preset), runs each scene under scenes/ that `dexphase check` accepts (suite files are
# not scenes) with both, and compares; a scene the base does not accept (it is new, or
# uses what the base lacks) is listed as new and not compared. Prints one line per scene;
# exit 0 when all are identical, 1 when any differs (the first differing line is shown),
# 2 on a usage or build error.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root="$PWD"

base="${1:-HEAD^}"
if ! base_commit="$(git rev-parse --verify --quiet "$base^{commit}")"; then
  echo "compare-outputs.sh: error: $base is not a commit" >&2
  exit 2
fi
work="$root/build/compare"
src="$work/base-src"
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
jobs="${DEXPHASE_JOBS:-2}"

echo "compare-outputs.sh: base $(git log -1 --format='%h %s' "$base_commit")"
mkdir -p "$work"
if [[ -d "$src" ]]; then
  git -C "$src" checkout --quiet --detach "$base_commit"
else
  git worktree add --quiet --detach "$src" "$base_commit"
fi
cmake -S "$src" -B "$work/base-build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEXPHASE_BUILD_TESTS=OFF -DDEXPHASE_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
cmake --build "$work/base-build" -j"$jobs" --target dexphase >/dev/null
cmake --preset default "${launcher[@]}" >/dev/null
cmake --build build -j"$jobs" --target dexphase >/dev/null
base_bin="$work/base-build/bin/dexphase"
head_bin="$root/build/bin/dexphase"

status=0
count=0
while IFS= read -r scene; do
  case "$scene" in *.suite.yaml) continue ;; esac
  "$head_bin" check "$scene" >/dev/null 2>&1 || continue
  if ! "$base_bin" check "$scene" >/dev/null 2>&1; then
    echo "new        $scene (the base does not accept it: nothing to compare)"
    continue
  fi
  name="${scene#scenes/}"
  name="${name%.yaml}"
  name="${name//\//_}"
  for side in base head; do
    bin="$base_bin"
    [[ $side == head ]] && bin="$head_bin"
    rm -rf "$work/$side/$name"
    rc=0
    "$bin" run "$scene" --out "$work/$side/$name" >"$work/$side-$name.log" 2>&1 || rc=$?
    if [[ $rc -gt 1 ]]; then
      echo "compare-outputs.sh: error: $side run of $scene exited $rc (see $work/$side-$name.log)" >&2
      exit 2
    fi
  done
  count=$((count + 1))
  for file in signals.csv events.jsonl; do
    a="$work/base/$name/$file" b="$work/head/$name/$file"
    if cmp -s "$a" "$b"; then
      echo "identical  $scene  $file ($(wc -l <"$b") lines)"
    else
      status=1
      line="$(cmp "$a" "$b" 2>&1 | sed -n 's/.* line \([0-9]*\).*/\1/p' | head -1 || true)"
      echo "DIFFERENT  $scene  $file (first at line ${line:-?})"
      [[ -n "$line" ]] && diff <(sed -n "${line}p" "$a") <(sed -n "${line}p" "$b") | sed 's/^/    /' || true
    fi
  done
done < <(find scenes -name '*.yaml' | sort)
echo "compare-outputs.sh: $count scene(s); $([[ $status == 0 ]] && echo 'all identical' || echo 'differences found')"
exit "$status"
