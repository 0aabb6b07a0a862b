#!/usr/bin/env bash
# Regenerates screenshots/rerun_viewer.png: a recording of paper-160-operating opened in the
# official Rerun viewer (or of PRESET into OUT: `screenshots/rerun_viewer.sh circuit-water-hammer
# screenshots/rerun_circuit.png`). Needs Xvfb (apt install xvfb) and the viewer of the SDK's version
# (pip install "rerun-sdk==0.36.3"), and imagemagick.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
preset="${1:-paper-160-operating}"
"${CARGO_TARGET_DIR:-target}/release/hydrodrive" run --preset "$preset" --rrd "$tmp/run.rrd" >/dev/null
rerun rrd verify "$tmp/run.rrd"
out="${2:-screenshots/rerun_viewer.png}"
rm -f "$out"
# RUST_LOG=error keeps the viewer's start-up notices (running in Docker, a software rasteriser,
# the gRPC port) out of its notification toasts. The 0.36.3 viewer may panic while exiting after it has saved the screenshot; the file
# decides.
RUST_LOG=error xvfb-run -a -s "-screen 0 1600x1000x24" \
    rerun "$tmp/run.rrd" --window-size 1400x900 --screenshot-to "$tmp/shot.png" >/dev/null 2>&1 || true
test -s "$tmp/shot.png"
# The viewer saves at two pixels a point; halved and with a palette of 256 colours the picture
# stays small (imagemagick).
convert "$tmp/shot.png" -resize 1400x900 -colors 256 "PNG8:$out"
echo "wrote $out"
