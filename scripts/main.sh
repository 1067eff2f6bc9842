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

# The implicit representation: each hand-written example spectrum (scenes/examples) reported,
# converted to the compact binary form, and its finest level tessellated to a GLB.
echo "== Example spectra: $ROOT/scenes/examples"
mkdir -p "$OUT/examples"
for spec in "$ROOT"/scenes/examples/*.json; do
  name="$(basename "$spec" .json)"
  "$BIN" convert "$spec" -o "$OUT/examples/$name.coab"
  "$BIN" info "$OUT/examples/$name.coab"
  "$BIN" export "$OUT/examples/$name.coab" --level last --format glb -o "$OUT/examples/$name.glb"
done
echo "== Wrote $OUT/examples/*.coab and *.glb"

# The abstraction spectrum of each model of the default collection (paper section 3): a .coab
# file, a JSON report (the last line of --json) and a PNG contact sheet of every level.
echo "== Spectra of the default collection"
mkdir -p "$OUT/spectra"
for mesh in "$ROOT"/scenes/default/*.{obj,glb,gltf,ply,off,stl}; do
  [[ -f "$mesh" ]] || continue
  name="$(basename "${mesh%.*}")"
  "$BIN" spectrum "$mesh" -o "$OUT/spectra/$name.coab" --sheet "$OUT/spectra/$name.png" --json \
    | tail -n 1 > "$OUT/spectra/$name.json"
done
echo "== Wrote $OUT/spectra/*.coab, *.json (per-level report) and *.png (contact sheets)"
