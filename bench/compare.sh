#!/usr/bin/env bash
# hydrodrive against scipy solve_ivp (LSODA, Radau) and SUNDIALS CVODE with a Python right-hand
# side, and against diffsol (BDF, SDIRK) and CVODE on hydrodrive's compiled model (bench/solvers),
# on paper-160-ideal and paper-160-operating: one table (wall time, RHS evaluations, errors in
# peak p1, t_close and the p1 trace against hydrodrive at rel_tol 1e-11), the time ratio at equal
# accuracy, and the work-precision picture screenshots/work_precision.png. And on the circuit
# circuit-water-hammer, hydrodrive's CircuitSimulation against diffsol (BDF, SDIRK) and CVODE
# (dense and band) on the circuit's own right-hand side, Jacobian, events and breakpoints, the
# errors in the pressure at the distributor (p2) against hydrodrive at rel_tol 1e-10. See
# bench/README.md.
#
#   bench/compare.sh [--quick] [--no-python-peers] [--no-compiled-peers] [--passes N]
#                    [--preset NAME]...
#   (--quick: 3 tolerances, fewer repeats; --preset: these presets only; see
#   bench/compare.py --help)
#
# Without the Python peers every row comes from the solver-peers binary (hydrodrive's drive rows
# as `Simulation`, the circuit's as `CircuitSimulation`, the solves `hydrodrive run --repeat`
# times): `bench/compare.sh --no-python-peers` neither builds nor needs the hydrodrive binary,
# and `--preset circuit-water-hammer` runs the circuit alone (the Python peers model the drive
# only).
#
# Equal accuracy (the rule for the ratios): E* = hydrodrive's RMS p1 error at its default
# rel_tol (1e-5). Each peer's runs over rtol 1e-3 ... 1e-9 are reduced to their work-precision
# front and its time at E* is interpolated in log-log between the two runs bracketing E* ("<="
# / ">=" when E* is outside the peer's range); ratio = that time / hydrodrive's time at 1e-5.
#
# Needs Python >= 3.11 (tomllib) with the packages of bench/peers/requirements.txt (numpy and
# matplotlib alone without the Python peers), and SUNDIALS 6.x for scikits-odes-sundials 3.0.0
# (3.1.x wants SUNDIALS 7):
#   apt-get install -y libsundials-dev
#   pip install -r bench/peers/requirements.txt
# HYDRODRIVE=path/to/hydrodrive uses that binary; unset, target/release/hydrodrive is built with
# `cargo build --release --locked` (with the Python peers only). The compiled peers are the binary of bench/solvers, which links
# the system's SUNDIALS 6.x (libsundials-dev, and libclang-dev for its bindings):
# SOLVER_PEERS=path/to/solver-peers uses that one; unset, target/release/solver-peers is built with
# `cargo build --release --locked -p hydrodrive-solver-peers --features cvode` (not a default
# member of the workspace, and CVODE only with that feature, so neither a plain `cargo build` nor
# `cargo test --workspace` needs SUNDIALS).
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
if ! "$PY" -c 'import sys; assert sys.version_info >= (3, 11)' 2>/dev/null; then
    echo "compare.sh: needs Python >= 3.11 (set PYTHON=...)" >&2; exit 2
fi
want_py_peers=1 want_compiled=1 want_drives=1 presets_given=0 prev=
for a in "$@"; do
    case "$a" in
        --no-python-peers) want_py_peers=0 ;;
        --no-compiled-peers) want_compiled=0 ;;
    esac
    if [ "$prev" = --preset ]; then
        # only the presets named: the drives only if one of them is a drive
        [ "$presets_given" = 0 ] && want_drives=0
        presets_given=1
        case "$a" in circuit-*) ;; *) want_drives=1 ;; esac
    fi
    case "$a" in
        --preset=*) echo "compare.sh: write --preset NAME, not --preset=NAME" >&2; exit 2 ;;
    esac
    prev="$a"
done
# The Python peers model the drive only.
[ "$want_drives" = 0 ] && want_py_peers=0
# Without them every row, hydrodrive's too, comes from the solver-peers binary.
[ "$want_py_peers" = 0 ] && want_compiled=1
mods='numpy, matplotlib'
[ "$want_py_peers" = 1 ] && mods='numpy, scipy, matplotlib, scikits_odes_sundials'
if ! "$PY" -c "import $mods" 2>/dev/null; then
    echo "compare.sh: missing Python packages. Install them with:" >&2
    echo "  apt-get install -y libsundials-dev" >&2
    echo "  $PY -m pip install -r bench/peers/requirements.txt" >&2
    exit 2
fi
if [ "$want_py_peers" = 1 ] && [ -z "${HYDRODRIVE:-}" ]; then
    cargo build --release --locked
    HYDRODRIVE="${CARGO_TARGET_DIR:-target}/release/hydrodrive"
fi
[ -n "${HYDRODRIVE:-}" ] && export HYDRODRIVE
if [ "$want_compiled" = 1 ] && [ -z "${SOLVER_PEERS:-}" ]; then
    cargo build --release --locked -p hydrodrive-solver-peers --features cvode
    SOLVER_PEERS="${CARGO_TARGET_DIR:-target}/release/solver-peers"
fi
[ -n "${SOLVER_PEERS:-}" ] && export SOLVER_PEERS
exec "$PY" bench/compare.py "$@"
