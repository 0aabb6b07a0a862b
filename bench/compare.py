#!/usr/bin/env python3
"""hydrodrive against its peers: scipy solve_ivp (LSODA, Radau) and SUNDIALS CVODE with a Python
right-hand side, and diffsol (BDF, SDIRK) and CVODE on hydrodrive's compiled model.

Runs hydrodrive and every peer (bench/peers/, and the `solver-peers` binary of bench/solvers/) on
the same presets, in the same run, over the same tolerances, and prints per run: wall time,
right-hand-side evaluations, located events, and the errors in peak p1, t_close and the p1 trace
(RMS over hydrodrive's 0.5 ms grid) against a reference, hydrodrive at rel_tol 1e-11. Then the
time ratio at equal accuracy, and a work-precision picture (error against wall time, log-log, one
panel per preset).

Timing: hydrodrive's own `wall_time_s` (the in-process solve, sampling and books included, no
process start), the best of the solves that fill about 0.25 s in one process (`run --repeat N`);
the peers' solve loop (integration, sampling, peak; not the imports or the preset read), the
best of up to five repeats within 1.5 s; the compiled peers (bench/solvers: diffsol BDF, diffsol
SDIRK = ESDIRK34, CVODE compiled) the same rule as hydrodrive, in their own process (solver set-up,
integration, sampling, peak). The bests are so taken over a comparable stretch of wall time.
With --no-python-peers hydrodrive's rows and the reference come from the solver-peers binary too
(`Simulation::new` + `run_to_end`, the solve `hydrodrive run --repeat` times, by the same rule),
so that no hydrodrive binary is needed.
Every run uses rtol as given and atol = rtol * (a size per state), hydrodrive's rule.

Equal accuracy (the rule): E* is hydrodrive's RMS p1 error at its default rel_tol (the preset's
run.rel_tol, 1e-5). For each peer, its runs are reduced to their work-precision front (sorted by
time, each run kept only if it is more accurate than every faster one); the peer's time at E* is
interpolated linearly in log(time) against log(error) between the two front runs that bracket
E*. If even the peer's fastest run is more accurate than E*, its time is an upper bound ("<=");
if no run reaches E*, its most accurate run's time is a lower bound (">="). The ratio printed is
peer time at E* / hydrodrive time at its default tolerance.

Circuits of elements (circuit-water-hammer): hydrodrive's CircuitSimulation and the compiled
peers alone (the Python peers model the drive only), every run in the `solver-peers` binary, the
errors computed there against hydrodrive at rel_tol 1e-10: the RMS over the 0.2 ms grid of the
pressure at the distributor (node p2), which is the accuracy measure of E* (hydrodrive at the
preset's rel_tol, 1e-4), and every node's RMS error over its range in the reference (the
largest). `--preset NAME` picks presets; with circuits alone, or with --no-python-peers, neither
the `hydrodrive` binary nor the Python peers' packages beyond numpy and matplotlib are needed.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(HERE, "peers"))

DRIVE_PRESETS = ["paper-160-ideal", "paper-160-operating"]
CIRCUIT_PRESETS = ["circuit-water-hammer"]
PRESETS = DRIVE_PRESETS + CIRCUIT_PRESETS
TOLS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
TOLS_QUICK = [1e-3, 1e-5, 1e-7]
# A circuit's quick tolerances hold its preset's rel_tol (1e-4) and the peers' runs about E*.
CIRCUIT_TOLS_QUICK = [1e-3, 1e-4, 1e-5, 1e-6]
REF_TOL = 1e-11
CIRCUIT_REF_TOL = 1e-10
PY_PEERS = ["scipy LSODA", "scipy Radau", "CVODE"]
# The compiled peers: hydrodrive's own Rust model (rhs, analytic Jacobian, events, modes) solved by
# library integrators, rows of `solver-peers` (bench/solvers/src/main.rs), by their --solver names.
COMPILED_PEERS = {"diffsol BDF": "diffsol-bdf", "diffsol SDIRK": "diffsol-sdirk",
                  "CVODE compiled": "cvode"}
PEERS = PY_PEERS + list(COMPILED_PEERS)
# A circuit's rows: hydrodrive (CircuitSimulation), its integrator under the peers' loop and
# recorder (not a peer: what the same sampling costs it), and the compiled peers, CVODE with its
# band solver too (the circuit's Jacobian is a band).
CIRCUIT_HD = {"hydrodrive": "hydrodrive", "hydrodrive loop": "hydrodrive-loop"}
CIRCUIT_PEERS = {**COMPILED_PEERS, "CVODE band": "cvode-band"}


def is_circuit(preset):
    """The shipped circuits of elements are named circuit-*."""
    return preset.startswith("circuit-")


HD_BUDGET_S = 0.25  # wall time of hydrodrive's timed solves per case (see hd_case)


def check_imports(python_peers=True):
    missing = []
    mods = [("numpy", "numpy"), ("matplotlib", "matplotlib")]
    if python_peers:
        mods += [("scipy", "scipy"), ("scikits_odes_sundials", "scikits-odes-sundials==3.0.0")]
    for mod, pip in mods:
        try:
            __import__(mod)
        except ImportError:
            missing.append(pip)
    if missing:
        sys.exit(
            "missing Python packages: " + ", ".join(missing) + "\n"
            "install: apt-get install -y libsundials-dev   (SUNDIALS 6.x, for scikits-odes-sundials)\n"
            "         pip install -r bench/peers/requirements.txt"
        )


def log(msg):
    print(msg, file=sys.stderr, flush=True)


# ---- hydrodrive ------------------------------------------------------------------------------

def hd_run(hd, preset, tol, csv=None, repeat=1):
    cmd = [hd, "run", "--preset", preset, "--set", f"run.rel_tol={tol:g}", "--json",
           "--repeat", str(repeat)]
    if csv:
        cmd += ["--csv", csv]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def read_csv(path):
    import numpy as np
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=range(len(header) - 1))
    return {name: data[:, i] for i, name in enumerate(header[:-1])}


def hd_case(hd, preset, tol, repeats, tmp, timed=True):
    csv = os.path.join(tmp, f"{preset}-{tol:g}.csv")
    # Timed warm, as the peers are: the best of `repeats` solves in one process, then the best
    # of as many solves as fill HD_BUDGET_S (up to the CLI's 1000), so that hydrodrive's best is
    # taken over about as much wall time as a peer's best of a few 50 ms runs, and a 4 ms burst
    # of noise on this shared machine cannot decide it.
    first = hd_run(hd, preset, tol, csv, repeat=repeats)
    walls = [first["wall_time_s"]]
    n = min(1000, math.ceil(HD_BUDGET_S / max(first["wall_time_s"], 1e-6)))
    if timed and n > repeats:
        walls.append(hd_run(hd, preset, tol, repeat=n)["wall_time_s"])
    trace = read_csv(csv)
    return {
        "solver": "hydrodrive",
        "rtol": tol,
        "wall_s": min(walls),
        "rhs_evals": first["solver"]["rhs_evals"],
        "events": first["solver"]["events"],
        "peak_p1_mpa": first["peak_p1_mpa"],
        "t_close_s": first["stages"]["t_close_s"],
        "p1_mpa": trace["p1_mpa"],
        "trace": trace,
    }


# ---- peers -----------------------------------------------------------------------------------

def peer_case(name, drive, tol, max_repeats):
    import cvode_peer
    import scipy_peer

    def once():
        if name == "CVODE":
            return cvode_peer.solve(drive, tol)
        return scipy_peer.solve(drive, name.split()[1], tol)

    try:
        best = once()
    except RuntimeError as e:
        log(f"    {name} rtol {tol:g} failed: {e}")
        return {"solver": name, "rtol": tol, "failed": str(e)}
    spent = best["wall_s"]
    for _ in range(max_repeats - 1):
        if spent > 1.5:
            break
        r = once()
        spent += r["wall_s"]
        if r["wall_s"] < best["wall_s"]:
            best = r
    return best


def compiled_cases(peers_bin, preset, tols, names, quick):
    """One `solver-peers` process for the compiled peers `names` (and "hydrodrive", its
    `Simulation`) on `preset` over `tols`: (its reference row, hydrodrive at REF_TOL, with the p1
    trace as an array; a run dict per (name, tol), with its p1 trace on hydrodrive's grid). The
    errors are added here, against the same reference as every other row."""
    import numpy as np
    table = {"hydrodrive": "hydrodrive", **COMPILED_PEERS}
    cmd = [peers_bin, "--preset", preset, "--trace", "--format", "jsonl",
           "--ref-tol", f"{REF_TOL:g}",
           "--budget", str(HD_BUDGET_S), "--repeats", "3" if quick else "7"]
    for n in names:
        cmd += ["--solver", table[n]]
    for tol in tols:
        cmd += ["--rtol", f"{tol:g}"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    ref, found = None, {}
    for line in out.splitlines():
        r = json.loads(line)
        if "failed" not in r:
            r["p1_mpa"] = np.asarray(r["p1_mpa"])
        if r["solver"] == "reference":
            ref = r
            continue
        found[(r["solver"], r["rtol"])] = r
    return ref, {(n, j): found.get((n, tol), {"solver": n, "rtol": tol, "failed": "no row"})
                 for n in names for j, tol in enumerate(tols)}


def circuit_cases(peers_bin, preset, tols, names, quick):
    """One `solver-peers` process for every row of a circuit (`names` of CIRCUIT_HD and
    CIRCUIT_PEERS) over `tols`: (reference row, {(name, j): row}), the errors computed in the
    process against hydrodrive at CIRCUIT_REF_TOL."""
    table = {**CIRCUIT_HD, **CIRCUIT_PEERS}
    cmd = [peers_bin, "--preset", preset, "--format", "jsonl", "--ref-tol", f"{CIRCUIT_REF_TOL:g}",
           "--budget", str(HD_BUDGET_S), "--repeats", "3" if quick else "7"]
    for n in names:
        cmd += ["--solver", table[n]]
    for tol in tols:
        cmd += ["--rtol", f"{tol:g}"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    ref, found = None, {}
    for line in out.splitlines():
        r = json.loads(line)
        if r["solver"] == "reference":
            ref = r
            continue
        found[(r["solver"], r["rtol"])] = r
    return ref, {(n, j): found.get((n, tol), {"solver": n, "rtol": tol, "failed": "no row"})
                 for n in names for j, tol in enumerate(tols)}


def keep_faster(runs, j, r):
    """Keeps in runs[j] the faster of the run there and `r` (a failed run only if nothing else),
    noting every pass's time in `walls_s`."""
    old = runs[j]
    walls = (old or {}).get("walls_s", []) + ([r["wall_s"]] if "failed" not in r else [])
    if old is None or "failed" in old or ("failed" not in r and r["wall_s"] < old["wall_s"]):
        runs[j] = r
    runs[j]["walls_s"] = walls


# ---- errors and the equal-accuracy rule ------------------------------------------------------

def add_errors(run, ref):
    import numpy as np
    if "failed" in run:
        return run
    d = np.asarray(run["p1_mpa"]) - ref["p1_mpa"]
    run["err_rms_mpa"] = float(np.sqrt(np.mean(d * d)))
    run["err_peak_mpa"] = abs(run["peak_p1_mpa"] - ref["peak_p1_mpa"])
    tc, tr = run["t_close_s"], ref["t_close_s"]
    run["err_t_close_s"] = abs(tc - tr) if tc is not None and tr is not None else float("nan")
    return run


def cost_at_error(runs, target, key="wall_s"):
    """(cost, bound) of a solver at RMS error `target`, by the rule in the header; the cost is
    `key` of its runs (wall time, or RHS evaluations), bound is '=', '<=' or '>='."""
    ok = sorted((r[key], r["err_rms_mpa"]) for r in runs if "failed" not in r)
    front = []
    for t, e in ok:
        if not front or e < front[-1][1]:
            front.append((t, e))
    if not front:
        return float("nan"), "?"
    if front[0][1] <= target:
        return front[0][0], "<="
    for (t0, e0), (t1, e1) in zip(front, front[1:]):
        if e1 <= target < e0:
            s = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + s * (math.log(t1) - math.log(t0))), "="
    return front[-1][0], ">="


# ---- output ----------------------------------------------------------------------------------

def fmt_ratio(x, width=8):
    """A time ratio: whole numbers from 10 on, two decimals below (the compiled peers are near 1)."""
    if x is None or math.isnan(x):
        return f"{'nan':>{width}}"
    return f"{x:{width}.0f}" if x >= 10 else f"{x:{width}.2f}"


def fmt_e(x):
    return "     nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:8.1e}"


def print_table(preset, ref, runs_by_solver, hd_by_tol):
    print(f"\n## {preset}   reference: hydrodrive rel_tol {REF_TOL:g}: peak p1 "
          f"{ref['peak_p1_mpa']:.6f} MPa, t_close {ref['t_close_s']:.6f} s")
    print(f"{'solver':<14} {'rtol':>6} {'wall ms':>9} {'RHS evals':>10} {'events':>6} "
          f"{'peak err':>9} {'t_close':>9} {'p1 RMS':>9} {'peer/hd':>8} {'spread':>7}")
    print(f"{'':<14} {'':>6} {'':>9} {'':>10} {'':>6} {'MPa':>9} {'err s':>9} {'err MPa':>9} "
          f"{'time':>8}")
    for solver, runs in runs_by_solver.items():
        for r in runs:
            if "failed" in r:
                print(f"{solver:<14} {r['rtol']:>6.0e}   failed: {r['failed'][:60]}")
                continue
            hd = hd_by_tol.get(r["rtol"])
            ratio = "" if solver == "hydrodrive" or hd is None else fmt_ratio(r['wall_s'] / hd['wall_s'])
            w = r.get("walls_s") or [r["wall_s"]]
            print(f"{solver:<14} {r['rtol']:>6.0e} {r['wall_s'] * 1e3:9.3f} {r['rhs_evals']:10d} "
                  f"{r['events']:6d}  {fmt_e(r['err_peak_mpa'])} {fmt_e(r['err_t_close_s'])} "
                  f"{fmt_e(r['err_rms_mpa'])} {ratio:>8} {max(w) / min(w):6.2f}x")


def print_circuit_table(preset, ref, runs_by_solver, hd_by_tol):
    sig = ref["signal"]
    print(f"\n## {preset}   reference: hydrodrive rel_tol {ref['rtol']:g}: peak {sig} "
          f"{ref['peak_mpa']:.6f} MPa at {ref['t_peak_s']:.6f} s, {ref['events']} mode switches")
    print(f"{'solver':<15} {'rtol':>6} {'wall ms':>9} {'RHS evals':>10} {'Jacs':>6} {'LUs':>6} "
          f"{'Newton':>7} {'steps':>7} {'rej':>5} {'events':>6} {'peak err':>9} {'RMS err':>9} "
          f"{'nodes':>8} {'peer/hd':>8} {'spread':>7}")
    print(f"{'':<15} {'':>6} {'':>9} {'':>10} {'':>6} {'':>6} {'':>7} {'':>7} {'':>5} {'':>6} "
          f"{sig + ' MPa':>9} {sig + ' MPa':>9} {'rel':>8} {'time':>8}")
    for solver, runs in runs_by_solver.items():
        for r in runs:
            if "failed" in r:
                print(f"{solver:<15} {r['rtol']:>6.0e}   failed: {r['failed'][:80]}")
                continue
            hd = hd_by_tol.get(r["rtol"])
            ratio = ("" if solver == "hydrodrive" or hd is None or "failed" in hd
                     else fmt_ratio(r["wall_s"] / hd["wall_s"]))
            w = r.get("walls_s") or [r["wall_s"]]
            print(f"{solver:<15} {r['rtol']:>6.0e} {r['wall_s'] * 1e3:9.3f} {r['rhs_evals']:10d} "
                  f"{r['jac_evals']:6d} {r['lu']:6d} {r['newton_iters']:7d} {r['steps']:7d} "
                  f"{r['rejected']:5d} {r['events']:6d}  {fmt_e(r['err_peak_mpa'])} "
                  f"{fmt_e(r['err_rms_mpa'])} {fmt_e(r['err_nodes_rel'])} {ratio:>8} "
                  f"{max(w) / min(w):6.2f}x")


def plot(results, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    style = {"hydrodrive": ("C3", "o", "-"), "scipy LSODA": ("C0", "s", "-"),
             "scipy Radau": ("C2", "^", "-"), "CVODE": ("C1", "D", "-"),
             "diffsol BDF": ("C4", "v", "--"), "diffsol SDIRK": ("C5", "P", "--"),
             "CVODE compiled": ("C1", "d", "--"), "CVODE band": ("C8", "X", "--"),
             "hydrodrive loop": ("C7", ".", ":")}
    fig, axes = plt.subplots(1, len(results), figsize=(max(6.4, 5.5 * len(results)), 4.6),
                             dpi=80, squeeze=False)
    axes = axes[0]
    for ax, (preset, res) in zip(axes, results.items()):
        default_tol = res["default_tol"]
        for solver, runs in res["runs"].items():
            pts = [(r["wall_s"], r["err_rms_mpa"], r["rtol"]) for r in runs if "failed" not in r]
            if not pts:
                continue
            c, m, ls = style[solver]
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], marker=m, color=c, ms=4,
                      lw=1.2, ls=ls, label=solver)
            if solver == "hydrodrive":
                for t, e, tol in pts:
                    ax.annotate(f"{tol:.0e}", (t, e), textcoords="offset points", xytext=(4, 3),
                                fontsize=6, color=c)
                star = [p for p in pts if p[2] == default_tol]
                if star:
                    ax.axhline(star[0][1], color=c, ls=":", lw=0.8)
                    ax.plot(star[0][0], star[0][1], marker="*", color=c, ms=11, zorder=5)
        ax.set_title(preset, fontsize=10)
        # Milliseconds as plain numbers; the 2s and 5s between decades labelled only when the
        # axis spans under two decades (matplotlib's own minor labels, "3 × 10⁻⁴", run into
        # each other there).
        ms = FuncFormatter(lambda v, _: f"{v * 1e3:g}")
        ax.xaxis.set_major_formatter(ms)
        lo, hi = ax.get_xlim()
        if math.log10(hi / lo) < 2:
            ax.xaxis.set_minor_locator(LogLocator(subs=(2, 5)))
            ax.xaxis.set_minor_formatter(ms)
        else:
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("wall time per run [ms]")
        ax.set_ylabel(f"RMS error of the {res.get('signal', 'p1')} trace [MPa]")
        ax.grid(True, which="major", lw=0.4, alpha=0.6)
        ax.tick_params(labelsize=8)
    axes[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=80, pil_kwargs={"optimize": True})
    log(f"wrote {path} ({os.path.getsize(path) // 1024} kB)")


# ---- main ------------------------------------------------------------------------------------

def equal_accuracy(res, peers):
    """E*, hydrodrive's time there, and each peer's time and RHS evaluations at E*."""
    hd_def = next(r for r in res["runs"]["hydrodrive"] if r["rtol"] == res["default_tol"])
    target = hd_def["err_rms_mpa"]
    out = {"target_err_mpa": target, "hydrodrive_s": hd_def["wall_s"],
           "hydrodrive_rhs": hd_def["rhs_evals"]}
    for p in peers:
        t, bound = cost_at_error(res["runs"][p], target)
        n, nbound = cost_at_error(res["runs"][p], target, "rhs_evals")
        out[p] = {"time_s": t, "bound": bound, "ratio": t / hd_def["wall_s"],
                  "rhs_evals": n, "rhs_bound": nbound}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="three tolerances, fewer repeats")
    ap.add_argument("--hydrodrive", default=os.environ.get("HYDRODRIVE",
                    os.path.join(ROOT, "target", "release", "hydrodrive")))
    ap.add_argument("--png", default=os.path.join(ROOT, "screenshots", "work_precision.png"),
                    help="the drive presets' work-precision picture")
    ap.add_argument("--png-circuit",
                    default=os.path.join(ROOT, "screenshots", "work_precision_circuit.png"),
                    help="the circuits' work-precision picture")
    ap.add_argument("--json", help="also write every number (not the traces) to this file")
    ap.add_argument("--passes", type=int, default=3,
                    help="time every case this many times, a pass apart, and keep its fastest")
    ap.add_argument("--solver-peers", default=os.environ.get("SOLVER_PEERS",
                    os.path.join(ROOT, "target", "release", "solver-peers")),
                    help="the solver-peers binary of bench/solvers (the compiled peers)")
    ap.add_argument("--no-python-peers", action="store_true",
                    help="only hydrodrive and the compiled peers (no scipy, no scikits-odes)")
    ap.add_argument("--no-compiled-peers", action="store_true",
                    help="only hydrodrive and the Python peers")
    ap.add_argument("--preset", action="append", choices=PRESETS,
                    help="run this preset (repeatable; default: all). Circuits (circuit-*) run "
                         "from the solver-peers binary alone: with only circuits neither the "
                         "hydrodrive binary nor the Python peers are needed")
    args = ap.parse_args()
    global PEERS
    # By default every preset, the circuits only where their (compiled) peers run.
    presets = args.preset or [p for p in PRESETS
                              if not (is_circuit(p) and args.no_compiled_peers)]
    drives = [p for p in presets if not is_circuit(p)]
    circuits = [p for p in presets if is_circuit(p)]
    if circuits and args.no_compiled_peers:
        sys.exit("compare.py: the circuits have compiled peers only: drop --no-compiled-peers "
                 "or pick drive presets with --preset")
    py_peers = [] if args.no_python_peers or not drives else PY_PEERS
    compiled = [] if args.no_compiled_peers else list(COMPILED_PEERS)
    PEERS = py_peers + compiled
    check_imports(python_peers=bool(py_peers))
    # Without the Python peers, hydrodrive's drive rows and the reference come from the
    # solver-peers binary too (`Simulation::new` + `run_to_end`, what `hydrodrive run --repeat`
    # times): the hydrodrive binary is needed for the Python peers only.
    hd_from_peers = bool(drives) and not py_peers
    if (compiled or circuits or hd_from_peers) and not os.access(args.solver_peers, os.X_OK):
        sys.exit(f"no solver-peers binary at {args.solver_peers}: build it with\n"
                 "  cargo build --release --locked -p hydrodrive-solver-peers --features cvode\n"
                 "or pass --no-compiled-peers")
    if py_peers and not os.access(args.hydrodrive, os.X_OK):
        sys.exit(f"no hydrodrive binary at {args.hydrodrive} (needed with the Python peers): "
                 "set HYDRODRIVE, or pass --no-python-peers")
    if py_peers:
        from model import Drive, load_preset, t_close

    hd = args.hydrodrive
    tols = TOLS_QUICK if args.quick else TOLS
    hd_repeats = 3 if args.quick else 7
    peer_repeats = 1 if args.quick else 5
    passes = 1 if args.quick else args.passes
    started = time.perf_counter()
    results = {}
    circuit_rows = list(CIRCUIT_HD) + list(CIRCUIT_PEERS)
    with tempfile.TemporaryDirectory() as tmp:
        for preset in (drives if hd_from_peers else []):
            runs = {s: [None] * len(tols) for s in ["hydrodrive"] + PEERS}
            results[preset] = {"ref": None, "runs": runs, "default_tol": None, "signal": "p1",
                               "from_peers": True}
        for preset in (drives if not hd_from_peers else []):
            drive = Drive(load_preset(preset, hd))
            default_tol = load_preset(preset, hd)["run"]["rel_tol"]
            log(f"{preset}: reference (hydrodrive rel_tol {REF_TOL:g})")
            ref = hd_case(hd, preset, REF_TOL, 1, tmp, timed=False)
            # the peers' t_close is the Python port of stages.rs: check it on hydrodrive's trace
            tr = ref["trace"]
            tc_port = t_close(tr["t_s"].tolist(), (tr["valve_x_mm"] * 1e-3).tolist(),
                              (tr["q3_lpm"] / 60_000.0).tolist(), drive.xz)
            if tc_port is None or abs(tc_port - ref["t_close_s"]) > 1e-9:
                log(f"WARNING: t_close port gives {tc_port}, hydrodrive {ref['t_close_s']}")
            runs = {s: [None] * len(tols) for s in ["hydrodrive"] + PEERS}
            results[preset] = {"ref": ref, "runs": runs, "default_tol": default_tol,
                               "drive": drive, "signal": "p1"}
        ctols = CIRCUIT_TOLS_QUICK if args.quick else TOLS
        for preset in circuits:
            runs = {s: [None] * len(ctols) for s in circuit_rows}
            results[preset] = {"ref": None, "runs": runs, "default_tol": None, "circuit": True}
        # Every case is timed once per pass, the passes a minute apart, and keeps its fastest
        # pass: this machine is shared and has slow spells of seconds (25 % on a 0.4 ms solve),
        # so each solver gets the same chances to be timed in a quiet one.
        for k in range(passes):
            for preset, res in results.items():
                runs, ref = res["runs"], res["ref"]
                if res.get("circuit"):
                    t0 = time.perf_counter()
                    ref, rows = circuit_cases(args.solver_peers, preset, ctols, circuit_rows,
                                              args.quick)
                    res["ref"], res["default_tol"] = ref, ref["default_rtol"]
                    res["signal"] = ref["signal"]
                    for (name, j), r in rows.items():
                        keep_faster(runs[name], j, r)
                    log(f"pass {k + 1}/{passes} {preset}: every solver: "
                        f"{time.perf_counter() - t0:.1f} s")
                    continue
                if res.get("from_peers"):
                    t0 = time.perf_counter()
                    ref_row, rows = compiled_cases(args.solver_peers, preset, tols,
                                                   ["hydrodrive"] + compiled, args.quick)
                    if ref is None:
                        res["ref"] = ref = ref_row
                        res["default_tol"] = ref_row["default_rtol"]
                    for (name, j), r in rows.items():
                        keep_faster(runs[name], j, add_errors(r, ref))
                    log(f"pass {k + 1}/{passes} {preset}: hydrodrive and the compiled peers "
                        f"(solver-peers): {time.perf_counter() - t0:.1f} s")
                    continue
                for j, tol in enumerate(tols):
                    log(f"pass {k + 1}/{passes} {preset}: hydrodrive rtol {tol:g}")
                    keep_faster(runs["hydrodrive"], j,
                                add_errors(hd_case(hd, preset, tol, hd_repeats, tmp), ref))
                if compiled:
                    t0 = time.perf_counter()
                    _, rows = compiled_cases(args.solver_peers, preset, tols, compiled,
                                             args.quick)
                    for (name, j), r in rows.items():
                        keep_faster(runs[name], j, add_errors(r, ref))
                    log(f"pass {k + 1}/{passes} {preset}: compiled peers: "
                        f"{time.perf_counter() - t0:.1f} s")
                for name in py_peers:
                    for j, tol in enumerate(tols):
                        t0 = time.perf_counter()
                        r = add_errors(peer_case(name, res["drive"], tol, peer_repeats), ref)
                        log(f"pass {k + 1}/{passes} {preset}: {name} rtol {tol:g}: "
                            f"{time.perf_counter() - t0:.1f} s")
                        keep_faster(runs[name], j, r)
    print(f"(timing: the fastest of {passes} passes for every run; 'spread' is its slowest "
          "pass over its fastest)")

    for preset, res in results.items():
        hd_by_tol = {r["rtol"]: r for r in res["runs"]["hydrodrive"]}
        if res.get("circuit"):
            print_circuit_table(preset, res["ref"], res["runs"], hd_by_tol)
        else:
            print_table(preset, res["ref"], res["runs"], hd_by_tol)

    summary = {}
    if drives:
        print("\n## Time at equal accuracy (rule: bench/compare.py header; E* = hydrodrive's RMS "
              "p1 error at its default rel_tol)")
        print(f"{'preset':<20} {'E* MPa':>8} {'hd ms':>7}  " + "  ".join(f"{p:>24}" for p in PEERS))
    for preset in drives:
        res = results[preset]
        summary[preset] = s = equal_accuracy(res, PEERS)
        cells = []
        for p in PEERS:
            b = "" if s[p]["bound"] == "=" else s[p]["bound"]
            cells.append(f"{s[p]['time_s'] * 1e3:8.2f} ms  {b:>2}{fmt_ratio(s[p]['ratio'], 6)}x")
        print(f"{preset:<20} {s['target_err_mpa']:8.1e} {s['hydrodrive_s'] * 1e3:7.3f}  "
              + "  ".join(f"{c:>24}" for c in cells))
    if drives:
        print("(each peer cell: the peer's time at E*, and peer time / hydrodrive time; '<=' an "
              "upper, '>=' a lower bound)")
        print("RHS evaluations at E* (the same rule on evaluations; the language-neutral view):")
    for preset in drives:
        s = summary[preset]
        cells = []
        for p in PEERS:
            b = "" if s[p]["rhs_bound"] == "=" else s[p]["rhs_bound"]
            cells.append(f"{b}{s[p]['rhs_evals']:.0f} ({s[p]['rhs_evals'] / s['hydrodrive_rhs']:.2f}x)")
        print(f"  {preset:<20} hydrodrive {s['hydrodrive_rhs']}   " + "   ".join(
            f"{p} {c}" for p, c in zip(PEERS, cells)))
    if compiled and drives:
        print("hydrodrive against the compiled peers at E* (peer time / hydrodrive time; > 1: "
              "hydrodrive faster):")
        for preset in drives:
            s = summary[preset]
            print(f"  {preset:<20} " + ",  ".join(
                f"{p} {s[p]['bound'] if s[p]['bound'] != '=' else ''}{fmt_ratio(s[p]['ratio'], 0)}x"
                for p in compiled))
    if drives and not py_peers:
        print("(Python peers skipped: --no-python-peers)")
    if py_peers:
        print("targets: >= 100x scipy LSODA, > 1x CVODE:")
    for preset in (drives if py_peers else []):
        s = summary[preset]
        lsoda, cv = s["scipy LSODA"], s["CVODE"]
        print(f"  {preset:<20} LSODA {lsoda['bound'] if lsoda['bound'] != '=' else ''}{lsoda['ratio']:.0f}x "
              f"({'met' if lsoda['ratio'] >= 100 else 'NOT met'}),  CVODE "
              f"{cv['bound'] if cv['bound'] != '=' else ''}{cv['ratio']:.0f}x "
              f"({'met' if cv['ratio'] > 1 else 'NOT met'})")

    cpeers = list(CIRCUIT_PEERS)
    for preset in circuits:
        res = results[preset]
        summary[preset] = s = equal_accuracy(res, cpeers)
        sig = res["signal"]
        print(f"\n## {preset}: time at equal accuracy (E* = hydrodrive's RMS {sig} error at the "
              f"preset's rel_tol {res['default_tol']:g}: {s['target_err_mpa']:.2e} MPa; "
              f"hydrodrive {s['hydrodrive_s'] * 1e3:.2f} ms, {s['hydrodrive_rhs']} RHS)")
        print(f"{'peer':<16} {'time at E*':>12} {'peer/hd':>8} {'RHS at E*':>12} {'peer/hd':>8}")
        for p in cpeers:
            c = s[p]
            b = "" if c["bound"] == "=" else c["bound"]
            nb = "" if c["rhs_bound"] == "=" else c["rhs_bound"]
            print(f"{p:<16} {b:>2}{c['time_s'] * 1e3:7.2f} ms {fmt_ratio(c['ratio'])}x "
                  f"{nb:>2}{c['rhs_evals']:10.0f} {c['rhs_evals'] / s['hydrodrive_rhs']:8.2f}x")
        worst = min(cpeers, key=lambda p: s[p]["ratio"])
        verdict = all(s[p]["ratio"] >= 2 for p in cpeers)
        print(f"hydrodrive >= 2x faster than each at E*: {'met' if verdict else 'NOT met'} "
              f"(closest: {worst} {fmt_ratio(s[worst]['ratio'], 0)}x)")

    print("\n## Cross-check: the peers at their tightest rtol against the reference")
    for preset, res in results.items():
        ref = res["ref"]
        if res.get("circuit"):
            for p in cpeers:
                r = res["runs"][p][-1]
                if "failed" in r:
                    continue
                print(f"  {preset:<20} {p:<14} rtol {r['rtol']:.0e}: peak {res['signal']} "
                      f"{r['peak_mpa']:.7f} MPa (rel {r['err_peak_mpa'] / ref['peak_mpa']:.1e}), "
                      f"{res['signal']} RMS {r['err_rms_mpa']:.1e} MPa, every node within "
                      f"{r['err_nodes_rel']:.1e} of its range, events {r['events']} "
                      f"(hydrodrive {ref['events']})")
            continue
        for p in PEERS:
            r = res["runs"][p][-1]
            if "failed" in r:
                continue
            print(f"  {preset:<20} {p:<14} rtol {r['rtol']:.0e}: peak p1 {r['peak_p1_mpa']:.7f} MPa "
                  f"(rel {r['err_peak_mpa'] / ref['peak_p1_mpa']:.1e}), t_close {r['t_close_s'] or float('nan'):.7f} s, "
                  f"p1 RMS {r['err_rms_mpa']:.1e} MPa (rel to peak {r['err_rms_mpa'] / ref['peak_p1_mpa']:.1e}), "
                  f"events {r['events']} (hydrodrive {ref['events']})")

    if drives:
        plot({p: results[p] for p in drives}, args.png,
             "Work-precision: rtol 1e-3 ... 1e-9, reference hydrodrive rtol 1e-11 "
             "(star, dotted: hydrodrive at its default 1e-5; dashed: the compiled peers, "
             "hydrodrive's Rust model)")
    if circuits:
        plot({p: results[p] for p in circuits}, args.png_circuit,
             f"Work-precision: rtol 1e-3 ... 1e-9, reference hydrodrive rtol {CIRCUIT_REF_TOL:g}\n"
             "star, dotted: hydrodrive at the preset's rel_tol (1e-4); dashed: the compiled "
             "peers on the circuit's\nown right-hand side, Jacobian and events")
    if args.json:
        strip = lambda r: {k: v for k, v in r.items() if k not in ("p1_mpa", "trace")}
        out = {p: {"ref": strip(res["ref"]), "runs": {s: [strip(r) for r in rs] for s, rs in res["runs"].items()},
                   "equal_accuracy": summary[p]} for p, res in results.items()}
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, default=float)
    print(f"\ntotal {time.perf_counter() - started:.0f} s" + (
        f"; hydrodrive {hd}" if py_peers else f"; every row from {args.solver_peers}"))


if __name__ == "__main__":
    main()
