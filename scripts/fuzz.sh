#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each mesh reader's fuzzer and the
# spectrum-file loader's (coab) for a while,
# seeded with the committed good samples and bad corpus. Prints the number of runs per target.
#   scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [TARGET...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_PER="${1:-60}"; shift || true
TARGETS=("$@"); [[ ${#TARGETS[@]} -eq 0 ]] && TARGETS=(obj gltf glb ply off stl coab)
BUILD="$ROOT/build/fuzz"
command -v clang++ >/dev/null || { echo "fuzz.sh: needs clang (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
CC=clang CXX=clang++ cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCOAB_BUILD_FUZZERS=ON -DCOAB_SANITIZE=ON -DCOAB_BUILD_TESTS=OFF >/dev/null
ninja -C "$BUILD" $(printf 'fuzz_%s ' "${TARGETS[@]}") >"$BUILD/build.log" 2>&1 ||
  { tail -30 "$BUILD/build.log"; echo "fuzz.sh: build failed" >&2; exit 1; }
for t in "${TARGETS[@]}"; do
  corpus="$BUILD/corpus/$t"; mkdir -p "$corpus"
  seeds=()
  case "$t" in glb|gltf) dirs=(gltf) ;; *) dirs=("$t") ;; esac
  for d in "${dirs[@]}"; do
    for s in "$ROOT/tests/data/good/$d" "$ROOT/tests/data/bad/$d"; do [[ -d "$s" ]] && seeds+=("$s"); done
  done
  [[ "$t" == coab ]] && seeds+=("$ROOT/scenes/examples")
  log="$BUILD/fuzz_$t.log"
  "$BUILD/tests/fuzz/fuzz_$t" -max_total_time="$SECONDS_PER" -rss_limit_mb=2048 -timeout=10 \
      -max_len=262144 "$corpus" "${seeds[@]}" >"$log" 2>&1 || { echo "fuzz_$t: FAILED, see $log"; tail -30 "$log"; exit 1; }
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  [[ -z "$runs" ]] && runs=$(grep -oE '#[0-9]+' "$log" | tail -1 | tr -d '#')
  echo "fuzz_$t: $runs runs in ${SECONDS_PER}s, no failure"
done
