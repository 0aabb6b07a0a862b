#!/usr/bin/env bash
# hydrodrive against scipy solve_ivp (LSODA, Radau) and SUNDIALS CVODE on paper-160-ideal and
# paper-160-operating: one table (wall time, RHS evaluations, errors in peak p1, t_close and the
# p1 trace against hydrodrive at rel_tol 1e-11), the time ratio at equal accuracy, and the
# work-precision picture screenshots/work_precision.png. See bench/README.md.
#
#   bench/compare.sh [--quick]        (--quick: 3 tolerances, fewer repeats)
#
# Equal accuracy (the rule for the ratios): E* = hydrodrive's RMS p1 error at its default
# rel_tol (1e-5). Each peer's runs over rtol 1e-3 ... 1e-9 are reduced to their work-precision
# front and its time at E* is interpolated in log-log between the two runs bracketing E* ("<="
# / ">=" when E* is outside the peer's range); ratio = that time / hydrodrive's time at 1e-5.
#
# Needs Python >= 3.11 (tomllib) with the packages of bench/peers/requirements.txt, and SUNDIALS
# 6.x for scikits-odes-sundials 3.0.0 (3.1.x wants SUNDIALS 7):
#   apt-get install -y libsundials-dev
#   pip install -r bench/peers/requirements.txt
# HYDRODRIVE=path/to/hydrodrive uses that binary; unset, target/release/hydrodrive is built with
# `cargo build --release --locked`.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
if ! "$PY" -c 'import sys; assert sys.version_info >= (3, 11)' 2>/dev/null; then
    echo "compare.sh: needs Python >= 3.11 (set PYTHON=...)" >&2; exit 2
fi
if ! "$PY" -c 'import numpy, scipy, matplotlib, scikits_odes_sundials' 2>/dev/null; then
    echo "compare.sh: missing Python packages. Install them with:" >&2
    echo "  apt-get install -y libsundials-dev" >&2
    echo "  $PY -m pip install -r bench/peers/requirements.txt" >&2
    exit 2
fi
if [ -z "${HYDRODRIVE:-}" ]; then
    cargo build --release --locked
    HYDRODRIVE=target/release/hydrodrive
fi
export HYDRODRIVE
exec "$PY" bench/compare.py "$@"
