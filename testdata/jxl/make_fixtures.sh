#!/usr/bin/env bash
# The JPEG XL fixtures of the corpus, written by libjxl's cjxl (Debian's libjxl-tools 0.7.0), an encoder independent
# of eyeadapt's reader (jxl-oxide), from the corpus's stills/exr/Garden.exr box-downsampled 2x (garden.exr here):
#   linear.jxl       its scene, linear float, intensity_target 179 (the EXR's default calibration), lossy
#   pq.jxl, hlg.jxl  the 16-bit PQ and HLG PNGs `eyeadapt map --hdr` writes of it, tagged PQ or HLG, BT.2100, lossy
#                    (PQ with intensity_target 10000, as libjxl assumes for PQ)
#   pq_no_target.jxl the PQ PNG, lossy, no intensity_target: refused (jxl-oxide would clip it at 255 cd/m²)
#   sdr.jxl          an 8-bit sRGB PNG `eyeadapt map` writes of it: refused as not HDR
# Run from the repository root: bash testdata/jxl/make_fixtures.sh
set -euo pipefail
command -v cjxl >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libjxl-tools >/dev/null; }
cargo build --release -q --bin eyeadapt
cargo build --release -q -p eyeadapt-io --example downsize --example scene_pfm
T=$(mktemp -d)
J=testdata/jxl
target/release/examples/downsize testdata/stills/exr/Garden.exr 2 "$J/garden.exr"
target/release/examples/scene_pfm "$J/garden.exr" "$T/garden.pfm"
cjxl "$T/garden.pfm" "$J/linear.jxl" -d 1 -x color_space=RGB_D65_SRG_Rel_Lin --intensity_target=179
target/release/eyeadapt map "$J/garden.exr" -o "$T/pq.png" --hdr pq --overwrite
target/release/eyeadapt map "$J/garden.exr" -o "$T/hlg.png" --hdr hlg --overwrite
target/release/eyeadapt map "$J/garden.exr" -o "$T/sdr.png" --overwrite
cjxl "$T/pq.png" "$J/pq.jxl" -d 1 -x color_space=RGB_D65_202_Rel_PeQ --intensity_target=10000
cjxl "$T/pq.png" "$J/pq_no_target.jxl" -d 1 -x color_space=RGB_D65_202_Rel_PeQ
cjxl "$T/hlg.png" "$J/hlg.jxl" -d 1 -x color_space=RGB_D65_202_Rel_HLG
cjxl "$T/sdr.png" "$J/sdr.jxl" -d 1
rm -r "$T"
