#!/usr/bin/env bash
# The main job: set up, build (Release), and run coabstract on the bundled default collection
# (scenes/default). Outputs go to out/default/ (override with COAB_OUT).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" --build-dir "$ROOT/build/release"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/coabstract-xdg-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
BIN="$ROOT/build/release/host/coabstract"
OUT="${COAB_OUT:-$ROOT/out/default}"
mkdir -p "$OUT"

echo "== Vulkan devices"
"$BIN" devices || true
echo "== Default collection: $ROOT/scenes/default"
"$BIN" info "$ROOT/scenes/default"
"$BIN" info --json "$ROOT/scenes/default" > "$OUT/collection_info.jsonl"
echo "== Wrote $OUT/collection_info.jsonl"
