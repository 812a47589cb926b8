#!/usr/bin/env bash
# The wrinkle-visibility benchmark (docs/benchmarks.md#wrinkle-visibility): how far the wrinkles move a
# render's pixels, over its own Monte Carlo noise, per face region. Not a timed test.
#
# Fits the James and Lee Perry-Smith scans into ICT-FaceKit (furrow fit, as the README), gives each
# procedural creases (make-expression-maps) for seven expressions at each severity and builds their
# wrinkle maps (build-maps: calibrated strength), then runs `furrow eval wrinkles` at each size:
# frontal, `studio`, --spp 64 with the render's other defaults, the raise, frown, squint, blink and
# smile cases at weights 1 and 0.5. Writes one report JSON per (identity, severity, size) and
# SUMMARY.md, the tables docs/benchmarks.md quotes.
#
# Usage: bench/wrinkle_visibility.sh [OUT]        (default build/wrinkle-visibility)
# Environment: FURROW (the binary), FURROW_DATA (../shared/data), SIZES ("256 512"),
#              SEVERITIES ("0 0.5 1"), IDENTITIES ("james lps"), EVAL_FLAGS (more flags for
#              `furrow eval wrinkles`, e.g. "--no-bump" or "--subdivision 3"; "" by default).
set -euo pipefail
cd "$(dirname "$0")/.."
F=${FURROW:-build/apps/furrow/furrow}
D=${FURROW_DATA:-../shared/data}
OUT=${1:-build/wrinkle-visibility}
SIZES=${SIZES:-"256 512"}
SEVERITIES=${SEVERITIES:-"0 0.5 1"}
IDENTITIES=${IDENTITIES:-"james lps"}
read -r -a EVAL_EXTRA <<< "${EVAL_FLAGS:-}"
ICT=$D/ict-facekit/FaceXModel
[[ -x $F ]] || { echo "error: $F is not built (scripts/build.sh)" >&2; exit 1; }
[[ -d $ICT ]] || { echo "error: $ICT does not exist (give FURROW_DATA)" >&2; exit 1; }
mkdir -p "$OUT"
source scripts/real_scans.sh

fit() {
  local id=$1
  [[ -f $OUT/$id/identity.json ]] && return
  fit_real_scan "$id" "$OUT/$id"
}

for id in $IDENTITIES; do
  fit "$id"
  for sev in $SEVERITIES; do
    "$F" make-expression-maps --identity "$OUT/$id" --model "$ICT" --expressions "${REAL_SCAN_EXPRESSIONS[@]}" \
      --severity "$sev" --quiet --force -o "$OUT/$id-creases-s$sev"
    "$F" build-maps --neutral "$OUT/$id" --expressions "$OUT/$id-creases-s$sev/expressions.json" --quiet --force \
      -o "$OUT/$id-s$sev"
    for size in $SIZES; do
      echo "== $id, severity $sev, $size px" >&2
      "$F" eval wrinkles --identity "$OUT/$id-s$sev" --model "$ICT" --size "$size" --spp 64 --env studio \
        --groups forehead glabella crows_feet eyelids nasolabial "${EVAL_EXTRA[@]}" --quiet --force \
        -o "$OUT/$id-s$sev-$size.json" > "$OUT/$id-s$sev-$size.txt"
      cat "$OUT/$id-s$sev-$size.txt"
    done
  done
done

/usr/bin/python3 - "$OUT" <<'PY'
import glob, json, os, sys
out = sys.argv[1]
lines = ["# Wrinkle visibility (bench/wrinkle_visibility.sh)", "",
         "plain / high-passed visibility: RMS(full - none) / RMS(none seed 0 - none seed 1), 8-bit sRGB, skin pixels of each region", ""]
targets = {"raise": "forehead", "frown": "glabella", "squint": "crows_feet", "blink": "eyelids", "smile": "forehead"}
for path in sorted(glob.glob(os.path.join(out, "*-s*-*.json"))):
    j = json.load(open(path))
    name = os.path.basename(path)[:-5]
    t = j["tension"]["settings"]
    lines += [f"## {name} (strength {t['strength']:.1f}, level {j['render']['subdivision_level']})", "",
              "| case | target region | " + " | ".join(j["cases"][0]["groups"].keys()) + " |",
              "|---|---|" + "---|" * len(j["cases"][0]["groups"])]
    for c in j["cases"]:
        base = c["case"].split("_w")[0]
        cells = [f"{g['plain']:.2f} / {g['highpassed']:.2f}" for g in c["groups"].values()]
        lines.append(f"| {c['case']} | {targets.get(base, '')} | " + " | ".join(cells) + " |")
    lines.append("")
open(os.path.join(out, "SUMMARY.md"), "w").write("\n".join(lines) + "\n")
print("wrote", os.path.join(out, "SUMMARY.md"))
PY
