#!/usr/bin/env bash
# Regenerates the renderer's golden images (tests/data/golden/*.png, checked by
# tests/render/test_golden.cpp): builds coab_render_tests in build/release if needed, runs its
# Golden* tests with COAB_UPDATE_GOLDEN=1 (each writes its rendering over its golden PNG instead of
# comparing) and lists the golden files that changed.
#   scripts/update_golden.sh [--build-dir DIR]
# Review every changed image (open it, compare it with `git show HEAD:<file>`) before committing:
# an update accepts whatever the renderer draws now, mistakes included.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="$ROOT/build/release"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) BUILD_DIR="$2"; shift 2 ;;
    *) echo "update_golden.sh: unknown option $1" >&2; exit 2 ;;
  esac
done

if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOAB_WERROR=ON
fi
cmake --build "$BUILD_DIR" --target coab_render_tests

COAB_UPDATE_GOLDEN=1 "$BUILD_DIR/tests/coab_render_tests" --gtest_filter='Golden*'

echo "== Changed golden images (review them before committing):"
changed="$(git -C "$ROOT" status --short --untracked-files=all -- tests/data/golden)"
if [[ -n "$changed" ]]; then echo "$changed"; else echo "(none)"; fi
