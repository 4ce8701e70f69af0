#!/usr/bin/env bash
# The README's and docs' comparison pictures: the bundled desk at its own calibration (a log-average of 47 cd/m²), in
# daylight (--scene-luminance 5000) and at night (0.05): a plain exposure, --display paper, the default, and Luminance
# HDR's mantiuk06 (which knows no absolute luminance: the same picture at every level); in daylight --display anchored
# where the plain exposure (the same at every level) would be. Writes docs/desk-eyeadapt.png
# and docs/display-stage.png.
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
for when in day daylight night; do
    extra=()
    [ "$when" = daylight ] && extra=(--scene-luminance 5000)
    [ "$when" = night ] && extra=(--scene-luminance 0.05)
    $BIN map examples/desk.exr -o "$WORK/$when-paper.png" --display paper "${extra[@]}"
    $BIN map examples/desk.exr -o "$WORK/$when-adapted.png" "${extra[@]}"
done
$BIN map examples/desk.exr -o "$WORK/daylight-anchored.png" --display anchored --scene-luminance 5000
label() { convert "$1" -resize 320x -gravity south -background white -splice 0x26 -pointsize 18 -annotate +0+4 "$2" "$3"; }
label "$WORK/plain.png" "plain exposure" "$WORK/a.png"
label "$WORK/day-paper.png" "--display paper" "$WORK/b.png"
label "$WORK/day-adapted.png" "default" "$WORK/c.png"
label "$WORK/mantiuk06.png" "mantiuk06" "$WORK/d.png"
label "$WORK/daylight-anchored.png" "--display anchored, 5000 cd/m²" "$WORK/i.png"
label "$WORK/daylight-paper.png" "--display paper, 5000 cd/m²" "$WORK/j.png"
label "$WORK/daylight-adapted.png" "default, 5000 cd/m²" "$WORK/k.png"
label "$WORK/mantiuk06.png" "mantiuk06" "$WORK/l.png"
label "$WORK/plain.png" "plain exposure" "$WORK/e.png"
label "$WORK/night-paper.png" "--display paper, 0.05 cd/m²" "$WORK/f.png"
label "$WORK/night-adapted.png" "default, 0.05 cd/m²" "$WORK/g.png"
label "$WORK/mantiuk06.png" "mantiuk06" "$WORK/h.png"
convert \( "$WORK"/a.png "$WORK"/b.png "$WORK"/c.png "$WORK"/d.png +append \) \
    \( "$WORK"/i.png "$WORK"/j.png "$WORK"/k.png "$WORK"/l.png +append \) \
    \( "$WORK"/e.png "$WORK"/f.png "$WORK"/g.png "$WORK"/h.png +append \) -append docs/display-stage.png
echo "wrote docs/desk-eyeadapt.png docs/display-stage.png"
