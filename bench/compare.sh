#!/usr/bin/env bash
# Side-by-side benchmark of eyeadapt and the tools people use today (Debian's pfstools/pfstmo and luminance-hdr),
# on the same inputs and output format, on this machine. Not part of CI. Writes bench/RESULTS.md.
#   bash bench/compare.sh            (WORK=/tmp/eyeadapt-bench by default; best of RUNS=3 runs, commands of more
#                                     than 20 s once)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
DATA=${DATA:-$ROOT/../shared/data}
WORK=${WORK:-/tmp/eyeadapt-bench}
RUNS=${RUNS:-3}
export QT_QPA_PLATFORM=offscreen

missing=0
for c in pfsin pfssize pfstmo_durand02 pfstmo_pattanaik00 luminance-hdr-cli ffmpeg; do
    command -v "$c" >/dev/null 2>&1 || missing=1
done
[ -x /usr/bin/time ] || missing=1
if [ "$missing" = 1 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq pfstools pfstmo luminance-hdr ffmpeg time >/dev/null
fi
cargo build --release -q --bin eyeadapt
cargo build --release -q -p eyeadapt-model --example bandwidth
BIN="$ROOT/target/release/eyeadapt --overwrite"
mkdir -p "$WORK/frames"

# Inputs: a real 1 MP photograph (StillLife.exr, 1240x846, ~21 stops), its 4x upscale (16.8 MP), and 1080p frames.
SRC=$DATA/stills/exr/StillLife.exr
[ -f "$WORK/in1.exr" ] || pfsin "$SRC" | pfsout "$WORK/in1.exr"
[ -f "$WORK/in16.exr" ] || pfsin "$SRC" | pfssize --ratio 4 | pfsout "$WORK/in16.exr"
[ -f "$WORK/in64.exr" ] || pfsin "$SRC" | pfssize --ratio 8 | pfsout "$WORK/in64.exr"
[ -f "$WORK/f1080.exr" ] || pfsin "$SRC" | pfssize -x 1920 -y 1080 | pfsout "$WORK/f1080.exr"
FRAMES=${FRAMES:-48}
for i in $(seq -f %04g 1 "$FRAMES"); do [ -f "$WORK/frames/f.$i.exr" ] || cp "$WORK/f1080.exr" "$WORK/frames/f.$i.exr"; done

# best wall time (s) and its peak RSS (MB) of RUNS runs of a shell command
measure() {
    local best="" rss=""
    for _ in $(seq "$RUNS"); do
        /usr/bin/time -f "%e %M" -o "$WORK/time.txt" bash -o pipefail -c "$1" >/dev/null 2>"$WORK/err.txt" || { cat "$WORK/err.txt" >&2; echo "FAILED: $1" >&2; return 1; }
        read -r t m <"$WORK/time.txt"
        if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; rss=$((m / 1024)); fi
        # Commands of more than 20 s run once: their first-run costs are noise.
        if awk "BEGIN{exit !($t > 20)}"; then break; fi
    done
    echo "$best $rss"
}

rows=()
row() { # name, megapixels per run, frames per run (0 for stills), command
    local r; r=$(measure "$4") || { rows+=("| $1 | failed | | | | |"); return; }
    local t=${r% *} m=${r#* }
    ms=$(awk "BEGIN{printf \"%.0f\", $t*1000}")
    per=$(awk "BEGIN{printf \"%.1f\", $t*1000/$2}")
    if [ "$3" != 0 ]; then fps=$(awk "BEGIN{printf \"%.1f\", $3/$t}"); else fps=""; fi
    bpp=$(awk "BEGIN{printf \"%.0f\", $m*1048576/($2*1e6)}")
    rows+=("| $1 | $ms | $per | $fps | $m | $bpp |")
    eval "T_$5=$t"
}

MP1=$(awk 'BEGIN{print 1240*846/1e6}'); MP16=$(awk 'BEGIN{print 4960*3384/1e6}'); MPF=$(awk 'BEGIN{print 1920*1080/1e6}')
row "eyeadapt map, 1 MP -> PNG" "$MP1" 0 "$BIN map $WORK/in1.exr -o $WORK/e1.png" e1
row "pfstmo_durand02, 1 MP -> PNG" "$MP1" 0 "pfsin $WORK/in1.exr | pfstmo_durand02 --quiet | pfsout $WORK/d1.png" d1
row "pfstmo_pattanaik00 --local, 1 MP -> PNG" "$MP1" 0 "pfsin $WORK/in1.exr | pfstmo_pattanaik00 --local | pfsout $WORK/p1.png" p1
row "pfstmo_reinhard02 -s, 1 MP -> PNG" "$MP1" 0 "pfsin $WORK/in1.exr | pfstmo_reinhard02 -s | pfsout $WORK/r1.png" r1
row "luminance-hdr-cli --tmo durand, 1 MP -> PNG" "$MP1" 0 "luminance-hdr-cli -l $WORK/in1.exr --tmo durand -o $WORK/l1.png" l1
row "eyeadapt map, 16 MP -> PNG" "$MP16" 0 "$BIN map $WORK/in16.exr -o $WORK/e16.png" e16
row "pfstmo_durand02, 16 MP -> PNG" "$MP16" 0 "pfsin $WORK/in16.exr | pfstmo_durand02 --quiet | pfsout $WORK/d16.png" d16
row "pfstmo_pattanaik00 --local, 16 MP -> PNG" "$MP16" 0 "pfsin $WORK/in16.exr | pfstmo_pattanaik00 --local | pfsout $WORK/p16.png" p16
row "pfstmo_reinhard02 -s, 16 MP -> PNG" "$MP16" 0 "pfsin $WORK/in16.exr | pfstmo_reinhard02 -s | pfsout $WORK/r16.png" r16
row "luminance-hdr-cli --tmo durand, 16 MP -> PNG" "$MP16" 0 "luminance-hdr-cli -l $WORK/in16.exr --tmo durand -o $WORK/l16.png" l16
row "eyeadapt map --threads 1, 16 MP -> PNG" "$MP16" 0 "$BIN --threads 1 map $WORK/in16.exr -o $WORK/e16t1.png" e16t1
MP64=$(awk 'BEGIN{print 9920*6768/1e6}')
row "eyeadapt map, 67 MP -> PNG" "$MP64" 0 "$BIN map $WORK/in64.exr -o $WORK/e64.png" e64
NF=$FRAMES
row "eyeadapt sequence, $NF x 1080p -> H.264 (ffmpeg)" "$(awk "BEGIN{print $MPF*$NF}")" "$NF" "$BIN sequence $WORK/frames -o $WORK/seq.mp4 --fps 30 --start-adapted-to 1000" es
row "eyeadapt sequence, $NF x 1080p -> PNG frames" "$(awk "BEGIN{print $MPF*$NF}")" "$NF" "$BIN sequence $WORK/frames -o $WORK/png/f.%04d.png --fps 30 --start-adapted-to 1000" ep
row "pfstmo_pattanaik00 -t, $NF x 1080p, stream in, nothing out" "$(awk "BEGIN{print $MPF*$NF}")" "$NF" "pfsin $WORK/frames/f.*.exr | pfstmo_pattanaik00 -t > /dev/null" pt
FLOOR=$("$ROOT/target/release/examples/bandwidth")

{
    echo "# Benchmark results"
    echo
    echo "Machine: $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%d)."
    echo "Best of $RUNS runs (commands over 20 s: one), wall time of the whole command (decode, map, encode), peak RSS from /usr/bin/time."
    echo "Input: StillLife.exr (1240x846) and its 4x upscale (4960x3384) by pfssize; 1080p frames by pfssize."
    echo
    echo "| command | ms | ms/MP | frames/s | peak RSS (MiB) | bytes/pixel |"
    echo "|---|---|---|---|---|---|"
    printf '%s\n' "${rows[@]}"
    echo
    echo "Memory-bound floor (one read+write pass over f32 RGB, all cores): $FLOOR ms/MP."
    echo
    ratio() { awk "BEGIN{ if ($1 > 0 && $2 > 0) printf \"%.1f\", $1/$2; else print \"-\" }"; }
    echo "Ratios (peer time / eyeadapt time): durand02 1 MP $(ratio "${T_d1:-0}" "${T_e1:-0}")x, 16 MP $(ratio "${T_d16:-0}" "${T_e16:-0}")x;" \
        "pattanaik00 --local 1 MP $(ratio "${T_p1:-0}" "${T_e1:-0}")x, 16 MP $(ratio "${T_p16:-0}" "${T_e16:-0}")x;" \
        "reinhard02 -s 1 MP $(ratio "${T_r1:-0}" "${T_e1:-0}")x, 16 MP $(ratio "${T_r16:-0}" "${T_e16:-0}")x;" \
        "luminance-hdr-cli durand 1 MP $(ratio "${T_l1:-0}" "${T_e1:-0}")x, 16 MP $(ratio "${T_l16:-0}" "${T_e16:-0}")x;" \
        "eyeadapt 2 threads vs 1 at 16 MP $(ratio "${T_e16t1:-0}" "${T_e16:-0}")x;" \
        "pattanaik00 -t vs eyeadapt sequence (into ffmpeg) $(ratio "${T_pt:-0}" "${T_es:-0}")x."
    if [ -z "${T_d16:-}" ]; then
        echo
        echo "pfstmo_durand02 (pfstools 2.1.0) aborts on the 16.8 MP input with \"*** buffer overflow detected ***\","
        echo "with or without --quiet, with stderr on a terminal or not: its 16 MP row is missing."
    fi
} | tee bench/RESULTS.md
