#!/usr/bin/env bash
# Co-abstracts every development collection with each combination of the relative term
# (--relative paper|anchored) and the term normalization (--normalize collection|fixed), and
# prints Markdown tables of the quality metrics (the evaluation in docs/COABSTRACTION.md).
#   scripts/evaluate_coabstraction.sh NAME [coabstract collection options...]
# Collections: $COAB_EVAL_COLLECTIONS (default "chairs cars buildings bottles_vases mixed") from
# the data cache ($COAB_DATA_DIR or ~/.cache/coabstract/data; scripts/fetch_data.sh fills it).
# Spectra come from the default spectrum cache, so only the first run builds them. Outputs go to
# out/eval-coab/NAME/<relative>-<normalize>/<collection>.{coabscene,json,png}; the tables to
# out/eval-coab/NAME/summary.md. Needs python3 for the tables (a development tool).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
NAME="${1:?usage: evaluate_coabstraction.sh NAME [collection options...]}"
shift
BIN="$ROOT/build/release/host/coabstract"
DATA="${COAB_DATA_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/coabstract/data}"
OUT="$ROOT/out/eval-coab/$NAME"
mkdir -p "$OUT"
for collection in ${COAB_EVAL_COLLECTIONS:-chairs cars buildings bottles_vases mixed}; do
  for relative in paper anchored; do
    for normalize in collection fixed; do
      dir="$OUT/$relative-$normalize"
      mkdir -p "$dir"
      if "$BIN" collection "$DATA/$collection" -o "$dir/$collection.coabscene" \
           --sheet "$dir/$collection.png" --relative "$relative" --normalize "$normalize" \
           --json --quiet "$@" | tail -n 1 > "$dir/$collection.json"; then
        echo "$relative-$normalize/$collection: ok" >&2
      else
        echo "$relative-$normalize/$collection: FAILED" >&2
        rm -f "$dir/$collection.json"
      fi
    done
  done
done
python3 - "$OUT" <<'PY' | tee "$OUT/summary.md"
import json, pathlib, statistics, sys
out = pathlib.Path(sys.argv[1])
combos = sorted(p for p in out.iterdir() if p.is_dir())
runs = {}
for c in combos:
    for f in sorted(c.glob("*.json")):
        if f.stat().st_size:
            runs[(c.name, f.stem)] = json.loads(f.read_text())
collections = sorted({k[1] for k in runs})
print("| collection | relative-normalize | models | identity co-abs. / full | "
      "consistency co-abs. / full (nats) | chosen / levels (mean) | mean Chamfer chosen | "
      "scene / meshes (KB) | total entropy |")
print("|---|---|---|---|---|---|---|---|---|")
for coll in collections:
    for c in combos:
        r = runs.get((c.name, coll))
        if not r:
            continue
        ms = r["models"]
        chosen = statistics.mean(m["chosen"] for m in ms)
        levels = statistics.mean(m["levels"] for m in ms)
        print(f"| {coll} | {c.name} | {len(ms)} | {r['identity_accuracy_coabstraction']:.2f} / "
              f"{r['identity_accuracy_full_abstraction']:.2f} | {r['consistency']:.2f} / "
              f"{r['consistency_full_abstraction']:.2f} | {chosen:.1f} / {levels:.1f} | "
              f"{r['mean_chamfer']:.4f} | {r['bytes_scene']/1024:.1f} / "
              f"{r['bytes_meshes']/1024:.0f} | {r['total_entropy']:.3f} |")
# Paper figure 14: a model co-abstracted with similar models keeps more detail than with
# dissimilar ones. Models that appear in the mixed collection and in a similar one.
print()
print("| model | relative-normalize | similar collection: chosen / levels | mixed: chosen / levels |")
print("|---|---|---|---|")
for c in combos:
    mixed = runs.get((c.name, "mixed"))
    if not mixed:
        continue
    for m in mixed["models"]:
        name = pathlib.Path(m["file"]).name
        for coll in collections:
            if coll == "mixed":
                continue
            r = runs.get((c.name, coll))
            if not r:
                continue
            for s in r["models"]:
                if pathlib.Path(s["file"]).name == name:
                    print(f"| {name} ({coll}) | {c.name} | {s['chosen']} / {s['levels']} | "
                          f"{m['chosen']} / {m['levels']} |")
PY
