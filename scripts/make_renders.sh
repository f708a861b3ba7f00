#!/usr/bin/env bash
# Example renders of the shared models for docs/render.md: each model is
# subdivided and packed for the view it is rendered from, then drawn by
# `uts render --method paper` (method.md §6, §7).
#
# Usage: UTS_TEST_DATA=/path/to/shared/data scripts/make_renders.sh [W H]
#   W H: image size in pixels [default: 480 360]
#
# Per model (bunny, spot, fandisk, teapot):
#   1. the camera looks at the centre of the original mesh's box from the
#      model's direction DIR below, at the distance D where the box's bounding
#      sphere fills the vertical field of view of 40 deg: uts's own default
#      camera (read from `uts render MODEL --json`, direction (0.25, 0.2, 1))
#      turned to DIR at the same distance; it is reused for every step;
#   2. Dmin = D (1 - sin(fov/2)): no point of the object is nearer the eye;
#   3. `uts subdivide MODEL --width W --height H --fov-deg 40 --dmin-m Dmin`
#      (Lmax by formula (1) of that view), `uts pack` with the same view;
#   4. `uts render PACKED --method paper` with that camera, to
#      docs/renders/NAME.png (plus a depth and a normals image for the bunny),
#      with --against-reference --json; the reports are kept in
#      docs/renders/renders.json.
# Intermediate files go to a temporary folder that is removed at the end.
# Uses $UTS_BIN, else $CARGO_TARGET_DIR/release/uts, else target/release/uts.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
UTS="${UTS_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/uts}"
W="${1:-480}"
H="${2:-360}"
FOV=40
DATA="${UTS_TEST_DATA:?set UTS_TEST_DATA to the folder with the shared meshes}"
OUT="$ROOT/docs/renders"
PY="${PYTHON:-python3}"
[ -x "$UTS" ] || { echo "make_renders: uts binary not found at $UTS" >&2; exit 2; }
mkdir -p "$OUT"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

field() { # field JSON-FILE EXPR: prints a value of the JSON object
  "$PY" -c 'import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"
}

REPORTS=()
for name in bunny spot fandisk teapot; do
  case "$name" in # DIR: the side the model is seen from (its front)
    bunny) src="$DATA/stanford-bunny.obj"; dir=0.25,0.2,1 ;;
    spot) src="$DATA/spot.obj"; dir=-1,0.3,-0.4 ;;
    fandisk) src="$DATA/fandisk.obj"; dir=1,0.8,-0.6 ;;
    teapot) src="$DATA/teapot.obj"; dir=0.25,0.2,1 ;;
  esac
  [ -f "$src" ] || { echo "make_renders: $src missing" >&2; exit 2; }
  "$UTS" render "$src" -o "$TMP/probe.png" --width "$W" --height "$H" --fov "$FOV" \
    --json > "$TMP/probe.json"
  read -r eye look dmin < <("$PY" - "$TMP/probe.json" "$dir" "$FOV" <<'CAM'
import json, math, sys
c = json.load(open(sys.argv[1]))["camera"]
look, dist_m = c["look_at_m"], math.dist(c["eye_m"], c["look_at_m"])
v = [float(x) for x in sys.argv[2].split(",")]
n = math.sqrt(sum(x * x for x in v))
eye = [look[i] + v[i] / n * dist_m for i in range(3)]
dmin_m = dist_m * (1 - math.sin(math.radians(float(sys.argv[3]) / 2)))
print(",".join(map(repr, eye)), ",".join(map(repr, look)), repr(dmin_m))
CAM
)
  view=(--width "$W" --height "$H" --fov-deg "$FOV" --dmin-m "$dmin")
  "$UTS" subdivide "$src" -o "$TMP/$name.ply" "${view[@]}" --json > "$TMP/$name.subdivide.json"
  "$UTS" pack "$TMP/$name.ply" -o "$TMP/$name.uts" "${view[@]}" --json > "$TMP/$name.pack.json"
  extra=()
  if [ "$name" = bunny ]; then
    extra=(--depth "$OUT/${name}_depth.png" --normals "$OUT/${name}_normals.png")
  fi
  "$UTS" render "$TMP/$name.uts" -o "$OUT/$name.png" --method paper --width "$W" --height "$H" \
    --fov "$FOV" --eye="$eye" --look-at="$look" --against-reference --json "${extra[@]}" \
    > "$TMP/$name.render.json"
  echo "$name: $(field "$TMP/$name.render.json" \
    '"%d triangles, holes %.4f%%, spills %.4f%%, depth error median %.2e" % (d["triangles_streamed"], 100*d["accuracy"]["hole_share"], 100*d["accuracy"]["spill_share"], d["accuracy"]["depth_rel_median"])')"
  REPORTS+=("$name")
done

# One JSON with, per model, the view, the subdivision, the pack and the render report.
"$PY" - "$TMP" "$OUT/renders.json" "$W" "$H" "$FOV" "${REPORTS[@]}" <<'EOF'
import json, sys
tmp, out, w, h, fov, names = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5]), sys.argv[6:]
rep = {"width_px": w, "height_px": h, "fov_deg": fov, "models": {}}
for n in names:
    load = lambda s: json.load(open(f"{tmp}/{n}.{s}.json"))
    r = load("render")
    for k in ("output", "input"):
        r.pop(k, None)
    rep["models"][n] = {"subdivide": load("subdivide"), "pack": load("pack"), "render": r}
json.dump(rep, open(out, "w"), indent=1)
print(f"wrote {out}")
EOF
