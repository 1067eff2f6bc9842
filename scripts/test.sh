#!/usr/bin/env bash
# All tests: set up, fetch the development collections (cached), build Release and run the whole
# suite on lavapipe with Vulkan validation on, then build with AddressSanitizer +
# UndefinedBehaviorSanitizer and run the suite again.
#   scripts/test.sh [--no-sanitize]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SANITIZE=1
[[ "${1:-}" == "--no-sanitize" ]] && SANITIZE=0

export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/coabstract-xdg-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
# The suite must prove the GPU path and the real meshes: missing either fails instead of skipping.
export COAB_REQUIRE_GPU=1 COAB_REQUIRE_DATA=1
JOBS="$(nproc)"

"$ROOT/scripts/setup.sh" --build-dir "$ROOT/build/release"
"$ROOT/scripts/fetch_data.sh"

echo "== Release build: tests"
ctest --test-dir "$ROOT/build/release" --output-on-failure -j "$JOBS"

if [[ $SANITIZE -eq 1 ]]; then
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer build: tests"
  "$ROOT/scripts/setup.sh" --build-dir "$ROOT/build/asan" --type RelWithDebInfo --sanitize
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  ctest --test-dir "$ROOT/build/asan" --output-on-failure -j "$JOBS"
fi
