#!/usr/bin/env bash
# Daylight on an SDR display (docs/model.md §13): every still of the project's test data whose plain exposure spans at
# least 100:1 (p99 over p1 of its luminance), scaled to a log-average of LEVEL cd/m² (default 5000), mapped with the
# default display stage; prints the share of pixels whose display luminance lies above the shoulder's knee (0.6 of
# the peak) and the darkest percent's code. Not part of CI. `bash bench/daylight.sh [LEVEL] [extra map options]`.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
DATA=${DATA:-$ROOT/../shared/data}
WORK=${WORK:-/tmp/eyeadapt-daylight}
LEVEL=${1:-5000}
shift || true
VENV=$ROOT/target/bench-venv
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -c "import numpy, scipy, PIL" 2>/dev/null ||
    "$VENV/bin/pip" install -q --disable-pip-version-check numpy scipy pillow
cargo build --release -q --bin eyeadapt
cargo build --release -q -p eyeadapt-io --example scene_pfm
BIN=$ROOT/target/release/eyeadapt
mkdir -p "$WORK"
echo "| still | above the knee at $LEVEL cd/m² | darkest 1% code |"
echo "|---|---|---|"
for f in "$DATA"/stills/exr/*.exr "$DATA"/stills/rgbe/*.hdr "$DATA"/stills/exr_codecs/office_comp_none.exr; do
    n=$(basename "$f"); n=${n%.*}
    "$ROOT/target/release/examples/scene_pfm" "$f" "$WORK/$n.pfm" 2>/dev/null || continue
    "$BIN" map "$f" -o "$WORK/$n.day.png" --overwrite --scene-luminance "$LEVEL" "$@"
    "$VENV/bin/python" - "$WORK/$n.pfm" "$WORK/$n.day.png" "$n" <<'PY'
import sys
import numpy as np
sys.path.insert(0, "bench")
import tmqi
scene, png, name = tmqi.read_pfm(sys.argv[1]), sys.argv[2], sys.argv[3]
y = scene[..., 0] * 0.2126 + scene[..., 1] * 0.7152 + scene[..., 2] * 0.0722
lo, hi = np.percentile(y, [1, 99])
if hi < 100 * lo:
    sys.exit(0)
ldr = tmqi.read_ldr(png).astype(np.float64) / 255.0
lin = np.where(ldr <= 0.04045, ldr / 12.92, ((ldr + 0.055) / 1.055) ** 2.4)
shown = lin[..., 0] * 0.2126 + lin[..., 1] * 0.7152 + lin[..., 2] * 0.0722
grey = ldr.mean(axis=2) * 255
print(f"| {name} | {100 * np.mean(shown > 0.6):.1f}% | {np.percentile(grey, 1):.0f} |")
PY
done
