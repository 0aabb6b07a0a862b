"""The drive solved with SUNDIALS CVODE (BDF, Newton, dense direct solver) through
scikits-odes (scikits_odes_sundials.cvode.CVODE), as a user would.

How the hybrid model is driven (CVODE's root-finding API):
- four root functions, always: the spool's (1 or 2, padded with a constant 1.0), the shaft's
  (constant 1.0 for an active load) and dp1/dt (the net flow into the node, which has the sign of
  dp1/dt) to locate the maxima of p1. CVODE stops at a sign change of any of them in either
  direction; the `onroot` callback says whether to stop: a mode switch is due when one of the
  mode's functions is <= 0 at the root (they are >= 0 inside the mode), otherwise the root is an
  extremum of p1 (kept if it is the highest so far) or a harmless upward crossing, and
  integration goes on;
- at a switch: change the mode, reset the state as the Rust code does (v = 0 at a stop, w2 = 0
  when the shaft stops), apply the switches that then hold at once (model.Drive.settle) and
  restart CVODE there (solve() re-initialises it: CVodeReInit, order 1);
- the feed ripple's kinks are not split out (the error control copes);
- no Jacobian is supplied: CVODE differences the RHS; every call of the RHS function is counted
  (CVODE's own NumRhsEvals leaves out those of the difference Jacobian);
- rtol as given, atol = rtol * (a size per state), the same rule as hydrodrive;
- the trace is sampled on hydrodrive's grid (CVODE's output times, interpolated by CVODE);
- wall time: the integration, sampling and peak only (not the preset read or imports).
"""

import time

import numpy as np
from scikits_odes_sundials.cvode import CVODE, StatusEnum

from model import AT_STOP, SEATED, Drive, trace_figures

N_ROOTS = 4


def solve(drive: Drive, rtol=1e-6, max_steps=200_000, max_segments=20_000, budget_s=120.0):
    grid = np.array(drive.grid())
    atol = rtol * np.array(drive.scale)
    nfev = [0]
    state = {}  # the current mode, read by the callbacks

    def rhs(t, y, ydot):
        nfev[0] += 1
        ydot[:] = drive.rhs(state["spool"], state["shaft"], t, *y.tolist())

    def roots(t, y, g):
        yl = y.tolist()
        spool, shaft = state["spool"], state["shaft"]
        ev = drive.events(spool, shaft, t, *yl)
        n_spool = 1 if spool in (SEATED, AT_STOP) else 2
        g[0] = ev[0]
        g[1] = ev[1] if n_spool == 2 else 1.0
        g[2] = ev[n_spool] if drive.reactive else 1.0
        # the sign of dp1/dt, without its positive factor E/Vc (its zeros are p1's extrema)
        g[3] = drive.rhs(spool, shaft, t, *yl)[0]

    def onroot(t, y, solver):
        yl = y.tolist()
        spool, shaft = state["spool"], state["shaft"]
        ev = drive.events(spool, shaft, t, *yl)
        due = [i for i, gi in enumerate(ev) if gi <= 0.0]
        if due:
            state["due"] = due[0]
            return 1  # stop: a mode switch
        if yl[0] > state["peak"][0]:
            state["peak"] = (yl[0], t)
        return 0  # an extremum of p1 (or an upward crossing): go on

    solver = CVODE(
        rhs, old_api=False, lmm_type="BDF", nonlinsolver="newton", linsolver="dense",
        rtol=rtol, atol=atol, max_steps=max_steps,
        nr_rootfns=N_ROOTS, rootfn=roots, onroot=onroot,
    )

    wall0 = time.perf_counter()
    spool, shaft, y = drive.initial()
    spool, shaft, n_events = drive.settle(spool, shaft, 0.0, y)
    t = 0.0
    p1_s = np.empty(len(grid))
    x_s = np.empty(len(grid))
    q3_s = np.empty(len(grid))
    p1_s[0], x_s[0], q3_s[0] = y[0], y[2], drive.q3(spool, y[0], y[2])
    next_sample = 1
    state["peak"] = (y[0], 0.0)
    n_segments = 0
    n_steps = 0
    while t < drive.t_end - 1e-12:
        state["spool"], state["shaft"], state["due"] = spool, shaft, None
        tspan = np.concatenate(([t], grid[next_sample:]))
        sol = solver.solve(tspan, np.array(y))
        n_segments += 1
        if n_segments > max_segments or time.perf_counter() - wall0 > budget_s:
            raise RuntimeError(f"CVODE gave up at t = {t}: {n_segments} segments, "
                               f"{time.perf_counter() - wall0:.0f} s")
        n_steps += solver.get_info()["NumSteps"]
        if sol.flag < 0:
            raise RuntimeError(f"CVODE failed near t = {sol.errors.t}: {sol.message}")
        ts, ys = sol.values.t[1:], sol.values.y[1:]
        k = len(ts)
        if k:
            sl = slice(next_sample, next_sample + k)
            p1_s[sl] = ys[:, 0]
            x_s[sl] = ys[:, 2]
            q3_s[sl] = [drive.q3(spool, p, xx) for p, xx in zip(ys[:, 0], ys[:, 2])]
            next_sample += k
            i = int(np.argmax(ys[:, 0]))
            if ys[i, 0] > state["peak"][0]:
                state["peak"] = (ys[i, 0], ts[i])
        if sol.flag == StatusEnum.ROOT_RETURN and state["due"] is not None:
            t = float(sol.roots.t[-1])
            y = sol.roots.y[-1].tolist()
            if y[0] > state["peak"][0]:
                state["peak"] = (y[0], t)
            spool, shaft = drive.switch(state["due"], spool, shaft, y)
            spool, shaft, n = drive.settle(spool, shaft, t, y)
            n_events += 1 + n
        elif sol.flag == StatusEnum.SUCCESS:
            t = drive.t_end
        else:
            raise RuntimeError(f"CVODE stopped at t = {t}: {sol.message}")
    wall = time.perf_counter() - wall0
    if next_sample != len(grid):
        raise RuntimeError(f"CVODE: {next_sample} of {len(grid)} samples")
    peak, t_peak = state["peak"]
    return {
        "solver": "CVODE",
        "rtol": rtol,
        "wall_s": wall,
        "rhs_evals": nfev[0],
        "steps": n_steps,
        "events": n_events,
        "segments": n_segments,
        **trace_figures(drive, grid, p1_s, x_s, q3_s, peak, t_peak),
    }
