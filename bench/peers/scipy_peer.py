"""The drive solved with scipy.integrate.solve_ivp (LSODA or Radau), as a user would.

How the hybrid model is driven (the usual solve_ivp recipe):
- one solve_ivp call per mode segment; the current mode's event functions are passed as
  `events=` with terminal=True and direction=-1 (a switch is due when one goes from >= 0 to < 0);
- at a terminal event: switch the mode at sol.t_events/sol.y_events, with the state reset of the
  Rust code (v = 0 at a stop, w2 = 0 when the shaft stops), apply any switch that then holds at
  once (model.Drive.settle), and start solve_ivp again from there;
- the feed ripple's kinks (|sin|) are NOT split out by default (a user would not; the error
  control copes by rejecting steps); `split_kinks=True` ends a segment at every kink instead;
- no Jacobian is supplied: Radau and LSODA difference the right-hand side, and those calls are
  counted in the RHS evaluations (every call of the RHS function is counted);
- rtol as given, atol = rtol * (a size per state), the same rule as hydrodrive;
- the trace is sampled on hydrodrive's grid with t_eval; the peak of p1 is the largest value
  on the solver's own steps, refined on the dense output (bounded scalar search);
- wall time: the integration, sampling and peak only (not the preset read or imports).
"""

import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from model import Drive, trace_figures


def _event_functions(drive, spool, shaft, t0):
    """One scipy event callable per event function of the mode. A function that is exactly 0
    at the segment's start t0 (a spool that has just left the seat, at x = 0) is read as
    +0: a switch is due when a function goes from >= 0 to < 0, and scipy's root search would
    otherwise return t0 itself and switch back and forth there for ever."""
    n = len(drive.events(spool, shaft, 0.0, 0.0, 0.0, 0.0, 0.0))
    funcs = []
    for i in range(n):
        def g(t, y, i=i):
            gi = drive.events(spool, shaft, t, *y.tolist())[i]
            return 1e-300 if (gi == 0.0 and t == t0) else gi
        g.terminal = True
        g.direction = -1
        funcs.append(g)
    return funcs


def solve(drive: Drive, method="LSODA", rtol=1e-6, split_kinks=False, max_segments=20_000,
          budget_s=120.0):
    """Runs the preset to t_end; returns wall time, RHS evaluations, peak p1, t_close, trace."""
    grid = np.array(drive.grid())
    atol = rtol * np.array(drive.scale)
    nfev = [0]
    wall0 = time.perf_counter()

    spool, shaft, y = drive.initial()
    spool, shaft, n_events = drive.settle(spool, shaft, 0.0, y)
    t = 0.0
    kinks = drive.feed_kinks() if split_kinks else []
    # Sampled outputs: p1, x and the mode's Q3 on the grid.
    p1_s = np.empty(len(grid))
    x_s = np.empty(len(grid))
    q3_s = np.empty(len(grid))
    p1_s[0], x_s[0], q3_s[0] = y[0], y[2], drive.q3(spool, y[0], y[2])
    next_sample = 1
    best = (-np.inf, 0.0, None, 0)  # (p1, t, dense output of its segment, step index)
    n_segments = 0
    while t < drive.t_end - 1e-12:
        t_stop = next((k for k in kinks if k > t + 1e-12), drive.t_end)

        def fun(tt, yy, spool=spool, shaft=shaft):
            nfev[0] += 1
            return drive.rhs(spool, shaft, tt, *yy.tolist())

        j_end = np.searchsorted(grid, t_stop + 1e-12, side="right")
        t_eval = grid[next_sample:j_end]
        sol = solve_ivp(
            fun, (t, t_stop), np.array(y), method=method, rtol=rtol, atol=atol,
            events=_event_functions(drive, spool, shaft, t), t_eval=t_eval, dense_output=True,
        )
        n_segments += 1
        if n_segments > max_segments or time.perf_counter() - wall0 > budget_s:
            raise RuntimeError(f"{method} gave up at t = {t}: {n_segments} segments, "
                               f"{time.perf_counter() - wall0:.0f} s")
        if sol.status < 0:
            raise RuntimeError(f"{method} failed at t = {t}: {sol.message}")
        # samples of this segment
        k = len(sol.t)
        if k:
            sl = slice(next_sample, next_sample + k)
            p1_s[sl] = sol.y[0]
            x_s[sl] = sol.y[2]
            q3_s[sl] = [drive.q3(spool, p, xx) for p, xx in zip(sol.y[0], sol.y[2])]
            next_sample += k
        # peak on the solver's steps
        ts = sol.sol.ts
        p_steps = sol.sol(ts)[0]
        i = int(np.argmax(p_steps))
        if p_steps[i] > best[0]:
            best = (p_steps[i], ts[i], sol.sol, i)
        if sol.status == 1:  # a terminal event
            fired = [j for j, te in enumerate(sol.t_events) if len(te)]
            j = fired[0]
            t = float(sol.t_events[j][0])
            y = sol.y_events[j][0].tolist()
            spool, shaft = drive.switch(j, spool, shaft, y)
            spool, shaft, n = drive.settle(spool, shaft, t, y)
            n_events += 1 + n
        else:
            t = t_stop
            y = sol.sol(t_stop).tolist()
    # refine the peak between the neighbouring steps on the dense output
    peak, t_peak, dense, i = best
    ts = dense.ts
    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
    if hi > lo:
        r = minimize_scalar(lambda s: -dense(s)[0], bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12 * max(1.0, hi)})
        if -r.fun > peak:
            peak, t_peak = -r.fun, r.x
    wall = time.perf_counter() - wall0
    if next_sample != len(grid):
        raise RuntimeError(f"{method}: {next_sample} of {len(grid)} samples")
    return {
        "solver": f"scipy {method}",
        "rtol": rtol,
        "wall_s": wall,
        "rhs_evals": nfev[0],
        "events": n_events,
        "segments": n_segments,
        **trace_figures(drive, grid, p1_s, x_s, q3_s, peak, t_peak),
    }
