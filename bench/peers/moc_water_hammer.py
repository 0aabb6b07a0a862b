"""An independent solution of hydrodrive's water-hammer peer circuit (water-hammer.toml): the
line by the method of characteristics, the textbook solution of the water-hammer equations
(Wylie & Streeter, *Fluid Transients*, ch. 3), against hydrodrive's chain of lumped segments.

    momentum:    dQ/dt + (A/ρ)·dp/dx + f·Q·|Q| / (2·d·A) = 0
    continuity:  dp/dt + (ρ·c²/A)·dQ/dx = 0
    C±:          p_P = C± ∓ B·Q_P,  B = ρ·c/A,  friction f·Δt·ρ·c/(2·d·A²)·Q·|Q| at the foot

with the reservoir's constant pressure upstream and, downstream, the valve's orifice
Q = Cd·π·D·h(t)·√(2·p/ρ) to the tank, its opening h = x − x_o following the spool's ramp.
f is hydrodrive's: the larger of the laminar 64/Re and Blasius' 0.316·Re^(−¼). The MOC line
starts in its steady state; hydrodrive's has run to it from rest (1.5 s).

What is compared, after the closure, over four round trips of the wave (2L/c each): the
pressure at the valve on each plateau (its mean over the middle 60 % of each round trip, away
from the wavefronts, where the lumped chain rings at its segments' frequency), within 3 % of the
surge ρ·c·v0; and when each front passes (the first crossing of the level halfway between two
plateaus), within two segments' travel time 2·Δl/c. That is the chain's resolution: a chain of
lumped segments is dispersive, so its fronts are spread over a few segments instead of sharp,
and their half-level arrives up to a segment's travel time or two off. Plain Python, no
packages:

    python3 bench/peers/moc_water_hammer.py path/to/hydrodrive
"""

import csv
import math
import os
import subprocess
import sys
import tempfile

RHO = 870.0
E = 1740e6
C = math.sqrt(E / RHO)
NU = 1e-6
L = 100.0
D = 0.025
A = math.pi * D * D / 4.0
P_RES = 10e6
CD = 0.7
SPOOL_D = 5e-3
STROKE = 1e-3
OVERLAP = 1e-4
T_CLOSE = 1.5
T_RAMP = 1e-3
PLATEAU_TOLERANCE = 0.03
SEGMENTS = 30
FRONT_TOLERANCE_S = 2.0 * L / SEGMENTS / C


def friction_factor(q):
    re = abs(q) / A * D / NU
    if re <= 1.0:
        return 64.0
    return max(64.0 / re, 0.316 / re ** 0.25)


def valve_gain(t_rel):
    """K in Q = K·√p for the valve, `t_rel` after the closure starts."""
    u = 1.0 if t_rel <= 0.0 else max(0.0, 1.0 - t_rel / T_RAMP)
    h = max(0.0, u * STROKE - OVERLAP)
    return CD * math.pi * SPOOL_D * h * math.sqrt(2.0 / RHO)


def steady_flow():
    """The flow at which the reservoir's pressure is the line's friction plus the valve's drop."""
    k = valve_gain(0.0)
    lo, hi = 0.0, k * math.sqrt(P_RES)
    for _ in range(200):
        q = 0.5 * (lo + hi)
        v = q / A
        drop = friction_factor(q) * L / D * RHO * v * v / 2.0 + (q / k) ** 2
        lo, hi = (q, hi) if drop < P_RES else (lo, q)
    return 0.5 * (lo + hi)


def moc(reaches=200, t_after=0.6):
    """The pressure at the valve from the closure's start on: [(t_rel, p)]."""
    dx = L / reaches
    dt = dx / C
    b = RHO * C / A
    q0 = steady_flow()
    v0 = q0 / A
    grad = friction_factor(q0) * RHO * v0 * v0 / (2.0 * D)
    p = [P_RES - grad * dx * i for i in range(reaches + 1)]
    q = [q0] * (reaches + 1)
    r = lambda qi: friction_factor(qi) * dt * RHO * C / (2.0 * D * A * A) * qi * abs(qi)
    out = [(0.0, p[-1])]
    t = 0.0
    while t < t_after:
        t += dt
        pn, qn = p[:], q[:]
        for i in range(1, reaches):
            cp = p[i - 1] + b * q[i - 1] - r(q[i - 1])
            cm = p[i + 1] - b * q[i + 1] + r(q[i + 1])
            pn[i] = 0.5 * (cp + cm)
            qn[i] = (cp - cm) / (2.0 * b)
        cm = p[1] - b * q[1] + r(q[1])
        pn[0] = P_RES
        qn[0] = (P_RES - cm) / b
        cp = p[-2] + b * q[-2] - r(q[-2])
        k = valve_gain(t)
        if k == 0.0:
            qn[-1] = 0.0
        else:
            qn[-1] = (-k * k * b + math.sqrt(k ** 4 * b * b + 4.0 * k * k * max(cp, 0.0))) / 2.0
        pn[-1] = cp - b * qn[-1]
        p, q = pn, qn
        out.append((t, p[-1]))
    return out, v0


def mean_over(series, t0, t1):
    xs = [x for t, x in series if t0 <= t < t1]
    return sum(xs) / len(xs)


def first_crossing(series, t0, t1, level):
    """The first time in [t0, t1) at which the series crosses `level` (either way)."""
    pts = [(t, x) for t, x in series if t0 <= t < t1]
    for (ta, xa), (tb, xb) in zip(pts, pts[1:]):
        if (xa - level) * (xb - level) <= 0.0 and xa != xb:
            return ta + (level - xa) / (xb - xa) * (tb - ta)
    return float("nan")


def hydrodrive(binary):
    here = os.path.dirname(os.path.abspath(__file__))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.csv")
        subprocess.run(
            [binary, "run", "--preset", os.path.join(here, "water-hammer.toml"), "--csv", path],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    return [(float(r["t_s"]) - T_CLOSE, float(r["p_end_mpa"]) * 1e6) for r in rows]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    ours = [(t, p) for t, p in hydrodrive(sys.argv[1]) if t >= -0.05]
    theirs, v0 = moc()
    surge = RHO * C * v0
    period = 2 * L / C
    print(f"v0 {v0:.3f} m/s, Joukowsky's surge rho*c*v0 {surge * 1e-6:.3f} MPa, 2L/c {period * 1e3:.1f} ms")
    print(f"valve before the closure: hydrodrive {mean_over(ours, -0.02, 0.0) * 1e-6:.4f} MPa, MOC {theirs[0][1] * 1e-6:.4f} MPa")
    worst_plateau, worst_front = 0.0, 0.0
    previous = None
    for k in range(4):
        a, b = (k + 0.2) * period, (k + 0.8) * period
        ours_k, theirs_k = mean_over(ours, a, b), mean_over(theirs, a, b)
        dp = abs(ours_k - theirs_k) / surge
        worst_plateau = max(worst_plateau, dp)
        line = f"  round trip {k + 1}: plateau hydrodrive {ours_k * 1e-6:8.3f}, MOC {theirs_k * 1e-6:8.3f} MPa ({dp:.2%} of the surge)"
        if previous is not None:
            level = 0.5 * (previous + theirs_k)
            lo, hi = (k - 0.2) * period, (k + 0.2) * period
            t_ours, t_theirs = first_crossing(ours, lo, hi, level), first_crossing(theirs, lo, hi, level)
            df = abs(t_ours - t_theirs)
            worst_front = max(worst_front, df) if df == df else float("inf")
            line += f"; front at {t_ours * 1e3:.1f} against {t_theirs * 1e3:.1f} ms"
        previous = theirs_k
        print(line)
    print(
        f"worst plateau {worst_plateau:.2%} of the surge (tolerance {PLATEAU_TOLERANCE:.0%}), "
        f"worst front {worst_front * 1e3:.1f} ms off (tolerance 2·Δl/c = {FRONT_TOLERANCE_S * 1e3:.1f} ms)"
    )
    if not (worst_plateau <= PLATEAU_TOLERANCE and worst_front <= FRONT_TOLERANCE_S):
        sys.exit("hydrodrive's line and the method of characteristics disagree")


if __name__ == "__main__":
    main()
