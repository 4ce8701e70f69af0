#!/usr/bin/env bash
# TMQI (bench/tmqi.py, Yeganeh and Wang 2013) of eyeadapt's pictures and of the common operators', on every still of
# the project's test data that is at least 176 px on each side (TMQI's five scales), one file per OpenEXR codec
# sample. Not part of CI. Prints a Markdown table; `bash bench/tmqi.sh > /tmp/tmqi.md`.
#   eyeadapt: the default (--display adapted) and --display paper; Luminance HDR (Debian's luminance-hdr-cli, default
#   settings): mantiuk06, drago, durand, fattal, reinhard02. A tool that fails on a file is shown as "fails".
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
DATA=${DATA:-$ROOT/../shared/data}
WORK=${WORK:-/tmp/eyeadapt-tmqi}
export QT_QPA_PLATFORM=offscreen
command -v luminance-hdr-cli >/dev/null 2>&1 || {
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq luminance-hdr >/dev/null
}
VENV=$ROOT/target/bench-venv
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -c "import numpy, scipy, PIL" 2>/dev/null ||
    "$VENV/bin/pip" install -q --disable-pip-version-check numpy scipy pillow
"$VENV/bin/python" bench/tmqi.py --self-test >&2
cargo build --release -q --bin eyeadapt
cargo build --release -q -p eyeadapt-io --example scene_pfm
BIN=$ROOT/target/release/eyeadapt
mkdir -p "$WORK"
TMOS="mantiuk06 drago durand fattal reinhard02"
echo "| still | default | --display paper | $(echo $TMOS | sed 's/ / | /g') |"
echo "|---|---|---|$(for _ in $TMOS; do printf -- '---|'; done)"
for f in "$DATA"/stills/exr/*.exr "$DATA"/stills/rgbe/*.hdr "$DATA"/stills/exr_codecs/office_comp_none.exr; do
    n=$(basename "$f"); n=${n%.*}
    "$ROOT/target/release/examples/scene_pfm" "$f" "$WORK/$n.pfm" 2>/dev/null || continue
    "$BIN" map "$f" -o "$WORK/$n.default.png" --overwrite
    "$BIN" map "$f" -o "$WORK/$n.paper.png" --display paper --overwrite
    pngs=("$WORK/$n.default.png" "$WORK/$n.paper.png")
    for t in $TMOS; do
        rm -f "$WORK/$n.$t.png"
        timeout 300 luminance-hdr-cli -l "$f" --tmo "$t" -o "$WORK/$n.$t.png" >/dev/null 2>&1 || rm -f "$WORK/$n.$t.png"
        pngs+=("$WORK/$n.$t.png")
    done
    "$VENV/bin/python" - "$WORK/$n.pfm" "$n" "${pngs[@]}" <<'PY'
import os, sys
sys.path.insert(0, "bench")
import tmqi
scene = tmqi.read_pfm(sys.argv[1])
if min(scene.shape[:2]) < 176:
    sys.exit(0)
cells = []
for png in sys.argv[3:]:
    try:
        ldr = tmqi.read_ldr(png)
    except Exception:  # no file, or not a picture: the tool failed on this still
        cells.append("fails")
        continue
    cells.append("size differs" if ldr.shape[:2] != scene.shape[:2] else f"{tmqi.tmqi(scene, ldr)[0]:.3f}")
print(f"| {sys.argv[2]} | " + " | ".join(cells) + " |")
PY
done
