#!/usr/bin/env bash
# Builds the spectrum of every model of the development collections with one configuration and
# prints a Markdown table of the results (the evaluation in docs/SPECTRA.md).
#   scripts/evaluate_spectra.sh NAME [coabstract spectrum options...]
# Collections: $COAB_EVAL_COLLECTIONS (default "chairs cars buildings bottles_vases") from the data
# cache ($COAB_DATA_DIR or ~/.cache/coabstract/data; scripts/fetch_data.sh fills it). Outputs go
# to out/eval/NAME/<collection>/<model>.{coab,png,json}; the table to out/eval/NAME/summary.md.
# Needs python3 for the table (a development tool, not part of the engine).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
NAME="${1:?usage: evaluate_spectra.sh NAME [spectrum options...]}"
shift
BIN="$ROOT/build/release/host/coabstract"
DATA="${COAB_DATA_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/coabstract/data}"
OUT="$ROOT/out/eval/$NAME"
mkdir -p "$OUT"
for collection in ${COAB_EVAL_COLLECTIONS:-chairs cars buildings bottles_vases}; do
  mkdir -p "$OUT/$collection"
  for mesh in "$DATA/$collection"/*.{obj,glb,gltf,ply,off,stl}; do
    [[ -f "$mesh" ]] || continue
    model="$(basename "${mesh%.*}")"
    if "$BIN" spectrum "$mesh" -o "$OUT/$collection/$model.coab" \
         --sheet "$OUT/$collection/$model.png" --json --quiet "$@" \
         | tail -n 1 > "$OUT/$collection/$model.json"; then
      echo "$collection/$model: ok" >&2
    else
      echo "$collection/$model: FAILED" >&2
      rm -f "$OUT/$collection/$model.json"
    fi
  done
done
python3 - "$OUT" <<'PY' | tee "$OUT/summary.md"
import json, pathlib, statistics, sys
out = pathlib.Path(sys.argv[1])
print("| collection | models | levels (min / median / max) | finest Chamfer (median / max) | "
      "level-1 Chamfer (median) | seconds (median / max) | stop reasons |")
print("|---|---|---|---|---|---|---|")
for coll in sorted(p for p in out.iterdir() if p.is_dir()):
    rows = [json.loads(f.read_text()) for f in sorted(coll.glob("*.json")) if f.stat().st_size]
    if not rows:
        continue
    levels = [r["levels"] for r in rows]
    finest = [r["per_level"][-1]["chamfer"] or 0.0 for r in rows]
    first = [r["per_level"][0]["chamfer"] or 0.0 for r in rows]
    secs = [r["seconds"] for r in rows]
    reasons = {}
    for r in rows:
        key = r["stop_reason"].split(" (")[0]
        reasons[key] = reasons.get(key, 0) + 1
    print(f"| {coll.name} | {len(rows)} | {min(levels)} / {statistics.median(levels):g} / "
          f"{max(levels)} | {statistics.median(finest):.4f} / {max(finest):.4f} | "
          f"{statistics.median(first):.4f} | {statistics.median(secs):.1f} / {max(secs):.1f} | "
          + "; ".join(f"{k}: {v}" for k, v in sorted(reasons.items())) + " |")
PY
