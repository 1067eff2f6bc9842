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

# The co-abstraction of the default collection (paper section 4): one level per chair chosen by
# the entropy objective, written as an implicit scene; the scene as one glTF file; a contact sheet
# of the originals, the full abstraction (level 1 of each) and the co-abstraction; the metrics
# (identity matching, consistency, fidelity, bytes) as the last line of --json. Spectra are cached
# in $OUT/cache, so a second run only re-optimizes.
echo "== Co-abstraction of the default collection"
"$BIN" collection "$ROOT/scenes/default" -o "$OUT/default.coabscene" --cache "$OUT/cache" \
  --sheet "$OUT/coabstraction.png" --json | tail -n 1 > "$OUT/coabstraction.json"
"$BIN" info "$OUT/default.coabscene"
"$BIN" export "$OUT/default.coabscene" --level chosen --format glb -o "$OUT/default.glb"
echo "== Wrote $OUT/default.coabscene, $OUT/default.glb, $OUT/coabstraction.png and"
echo "   $OUT/coabstraction.json (chosen levels and metrics)"

# Rendering of the co-abstracted default collection by ray marching the implicit scene (no
# tessellation; on the GPU when there is one, lavapipe included), shaded and in pen and ink.
echo "== Rendering the co-abstraction"
"$BIN" render "$OUT/default.coabscene" -o "$OUT/render_shaded.png" --style shaded --json | tail -n 1
"$BIN" render "$OUT/default.coabscene" -o "$OUT/render_pen.png" --style pen --json | tail -n 1
echo "== Wrote $OUT/render_shaded.png and $OUT/render_pen.png"

# The interactive viewer, driven by a script on a virtual display (Xvfb): the window's first
# frame, then one orbited, a level finer and in pen and ink; each screenshot is the swapchain
# image read back. On a desktop, `coabstract view out/default/default.coabscene` opens it.
echo "== The viewer on a virtual display"
"$ROOT/scripts/with_xvfb.sh" "$BIN" view "$OUT/default.coabscene" --width 640 --height 360 \
  --quiet --script "screenshot $OUT/view_first.png; orbit 60 10; level +1; style pen;
                    screenshot $OUT/view_moved.png; quit"
echo "== Wrote $OUT/view_first.png and $OUT/view_moved.png"
