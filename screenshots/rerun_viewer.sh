#!/usr/bin/env bash
# Regenerates screenshots/rerun_viewer.png: a recording of paper-160-operating opened in the
# official Rerun viewer. Needs Xvfb (apt install xvfb) and the viewer of the SDK's version
# (pip install "rerun-sdk==0.36.3").
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
target/release/hydrodrive run --preset paper-160-operating --rrd "$tmp/run.rrd" >/dev/null
rerun rrd verify "$tmp/run.rrd"
out=screenshots/rerun_viewer.png
rm -f "$out"
# The 0.36.3 viewer may panic while exiting after it has saved the screenshot; the file decides.
xvfb-run -a -s "-screen 0 2200x1400x24" rerun "$tmp/run.rrd" --screenshot-to "$out" >/dev/null 2>&1 || true
test -s "$out" && echo "wrote $out"
