#!/usr/bin/env bash
# The README's and docs' comparison pictures: the bundled desk by day (its own calibration) and at night
# (--scene-luminance 0.05): a plain exposure, --display paper, the default, and Luminance HDR's mantiuk06 (which
# knows no absolute luminance, so its night is its day). Writes docs/desk-eyeadapt.png and docs/display-stage.png.
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${WORK:-/tmp/eyeadapt-pictures}
export QT_QPA_PLATFORM=offscreen
command -v luminance-hdr-cli >/dev/null 2>&1 && command -v convert >/dev/null 2>&1 || {
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq luminance-hdr imagemagick >/dev/null
}
cargo build --release -q --bin eyeadapt
cargo build --release -q -p eyeadapt-io --example linear
BIN="target/release/eyeadapt --overwrite"
mkdir -p "$WORK"
$BIN map examples/desk.exr -o docs/desk-eyeadapt.png
target/release/examples/linear examples/desk.exr 0.18 "$WORK/plain.png"
luminance-hdr-cli -l examples/desk.exr --tmo mantiuk06 -o "$WORK/mantiuk06.png" >/dev/null 2>&1
for when in day night; do
    extra=(); [ "$when" = night ] && extra=(--scene-luminance 0.05)
    $BIN map examples/desk.exr -o "$WORK/$when-paper.png" --display paper "${extra[@]}"
    $BIN map examples/desk.exr -o "$WORK/$when-adapted.png" "${extra[@]}"
done
label() { convert "$1" -resize 320x -gravity south -background white -splice 0x26 -pointsize 18 -annotate +0+4 "$2" "$3"; }
label "$WORK/plain.png" "plain exposure" "$WORK/a.png"
label "$WORK/day-paper.png" "--display paper" "$WORK/b.png"
label "$WORK/day-adapted.png" "default" "$WORK/c.png"
label "$WORK/mantiuk06.png" "mantiuk06" "$WORK/d.png"
label "$WORK/plain.png" "plain exposure" "$WORK/e.png"
label "$WORK/night-paper.png" "--display paper, 0.05 cd/m²" "$WORK/f.png"
label "$WORK/night-adapted.png" "default, 0.05 cd/m²" "$WORK/g.png"
label "$WORK/mantiuk06.png" "mantiuk06" "$WORK/h.png"
convert \( "$WORK"/a.png "$WORK"/b.png "$WORK"/c.png "$WORK"/d.png +append \) \
    \( "$WORK"/e.png "$WORK"/f.png "$WORK"/g.png "$WORK"/h.png +append \) -append docs/display-stage.png
echo "wrote docs/desk-eyeadapt.png docs/display-stage.png"
