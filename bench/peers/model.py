"""The drive of docs/model.md, written out in plain Python for the peer solvers.

This is the model a user would write from docs/model.md to solve it with scipy or SUNDIALS: the same
equations as hydrodrive (crates/hydrodrive-core/src/model/*.rs), one function
per element, SI inside, the preset read from `hydrodrive presets show NAME` (the fully resolved
TOML), so both sides use the same numbers.

    y = [p1, w2, x, v]   line pressure [Pa], motor speed [rad/s], spool travel [m], velocity [m/s]
    dp1/dt = E(p1)/Vc * [Q10(t) - Q11 - Q12 - Q14 - Q20 - Q21 - Q22 - Q24 - Q3 - S*v]
    Vc     = (V1 + V10)/2 + (V2 + V20)/2 + V3 + Vline
    J dw2/dt = M2 - Mc(t)                        (a reactive load holds the shaft: mode Stuck)
    m dv/dt  = S*dp - Cs*(x0 + x) - b*v - Fflow, dx/dt = v   (spool modes, below)

Discrete modes (events), as in relief_valve.rs and load.rs:
  spool SEATED  (x = 0, v = 0)     -> COVERED when S*dp - Cs*x0 turns positive
        COVERED (0 < x < xz, h = 0) -> SEATED at x = 0 (x, v := 0, 0); OPEN at x = xz
        OPEN    (h = x - xz)       -> COVERED at x = xz; AT_STOP at x = xmax (x, v := xmax, 0)
        AT_STOP (x = xmax, v = 0)  -> OPEN when the net force on the stop turns negative
  shaft STUCK (w2 = 0) -> TURNING when M2 - Mc turns positive; TURNING -> STUCK at w2 = 0 (w2 := 0)
Each mode's event functions are written so that the switch is due when one goes from >= 0 to < 0.
After a switch, switches that hold already at that instant are applied too (`settle`).
"""

import math
import subprocess
import tomllib

P_ATM = 98_066.5  # one technical atmosphere, the "+1" of eq. (10) [Pa]
P_ABS_MIN = 1_000.0  # cavitation guard of the air model [Pa abs]
LAMINAR_DP = 1_000.0  # below this |dp| the orifice law is linear [Pa]

SEATED, COVERED, OPEN, AT_STOP = 0, 1, 2, 3
STUCK, TURNING = 0, 1
SPOOL_NAMES = ("seated", "covered", "open", "at_stop")

M3S_TO_LPM = 60_000.0


def load_preset(name, hydrodrive):
    """The fully resolved preset `name`, as printed by `hydrodrive presets show NAME`."""
    text = subprocess.run(
        [hydrodrive, "presets", "show", name], check=True, capture_output=True, text=True
    ).stdout
    return tomllib.loads(text)


class Drive:
    """The drive in SI, built from a resolved preset (the unit conversions of Drive::from_params)."""

    def __init__(self, preset):
        pu, mo, lo = preset["pump"], preset["motor"], preset["load"]
        fr, va, fl, ci, run = (preset[k] for k in ("feed_ripple", "valve", "fluid", "circuit", "run"))
        kl = ci["leak_unit_lpm_per_mpa"] * 1e-3 / 60.0 / 1e6  # leak unit kL [m^3/(s Pa)]
        # pump: V1/(2 pi) from the rated feed at e = 1
        self.w1 = pu["shaft_speed_rad_s"]
        self.d1 = pu["feed_lpm"] * 1e-3 / 60.0 / self.w1
        self.e_ctrl = pu["control"]
        self.c1 = pu["c1_cm3"] * 1e-6
        self.g11 = pu["c11"] * kl
        self.g12 = pu["c12"] * kl
        v10 = pu["inactive_volume_cm3"] * 1e-6
        # motor
        self.d2 = mo["displacement_cm3"] * 1e-6 / (2 * math.pi)
        v20 = mo["inactive_volume_cm3"] * 1e-6
        self.c2 = mo["c2_cm3"] * 1e-6
        self.g21 = mo["c21"] * kl
        self.g22 = mo["c22"] * kl
        self.eta_m = mo["mech_efficiency"]
        self.inertia = mo["inertia_kg_m2"]
        # load, eq. (12)
        self.reactive = lo["kind"] == "reactive"
        self.mc0 = lo["torque_nm"]
        self.t_rise = lo["rise_time_s"]
        self.m_omega = lo["ripple_nm"]
        self.omega_l = 2 * math.pi * lo["ripple_hz"]
        # feed ripple, eq. (11)
        self.k_feed = fr["depth"]
        self.omega_f = fr["omega_rad_s"]
        self.tau = fr["shift_s"]
        # valve
        if va["kind"] != "direct":
            raise ValueError("the peers model the direct-acting valve only")
        self.cs = va["spring_rate_n_per_mm"] * 1e3
        self.x0 = va["preload_mm"] * 1e-3
        self.xz = va["overlap_mm"] * 1e-3
        self.xmax = va["stroke_mm"] * 1e-3
        d = va["diameter_mm"] * 1e-3
        self.area = math.pi * d * d / 4
        self.mass = va["mass_kg"]
        self.damping = va["damping_n_s_per_m"]
        self.rho = fl["density_kg_m3"]
        self.q3_gain = va["discharge_coeff"] * math.pi * d * math.sqrt(2.0 / self.rho)
        self.ff_gain = va["flow_force_coeff"] * 2.0 * va["discharge_coeff"] * math.pi * d
        # fluid, eq. (10)
        self.kpoly = fl["polytropic_index"]
        self.a_slope = fl["modulus_slope"]
        self.b_mod = fl["modulus_mpa"] * 1e6
        self.m0 = fl["air_content_pct"] / 100.0
        # circuit
        self.p0 = ci["suction_mpa"] * 1e6
        self.p0d = ci["drain_mpa"] * 1e6
        self.p2 = ci["outlet_mpa"] * 1e6
        self.vc = (
            0.5 * (2 * math.pi * self.d1 + v10)
            + 0.5 * (2 * math.pi * self.d2 + v20)
            + (ci["line_volume_cm3"] + ci["valve_cavity_cm3"]) * 1e-6
        )
        # run
        self.t_end = run["t_end_s"]
        self.dt_sample = run["sample_interval_s"]
        self.p_crack = self.cs * (self.x0 + self.xz) / self.area
        # A spool that crosses the port edge x = xz is put this far past it, on the new side, so
        # the new mode's event function starts strictly positive (hydrodrive's root finder
        # returns the first point past the root; scipy's and CVODE's land within rounding on
        # either side). 16 ulp of xz, ~1.4e-17 m.
        self.edge = 16 * math.ulp(self.xz)
        # sizes for the absolute tolerances: atol = rtol * scale (hydrodrive's state_scale)
        self.scale = (max(self.p_crack, 1e6) * 0.01, 1.0, self.xmax * 0.01, self.xmax)

    # ---- elements -------------------------------------------------------------------------

    def bulk_modulus(self, p1):
        """E(p1) of oil with undissolved air, eq. (10) [Pa]."""
        p_abs = max(p1 + P_ATM, P_ABS_MIN)
        p_g = p_abs - P_ATM
        k, m0 = self.kpoly, self.m0
        e_air = k * p_abs
        e_oil = self.a_slope * p_g + self.b_mod
        d2 = (P_ATM / p_abs) ** (1.0 / k)
        return e_air * e_oil * ((1 - m0) + m0 * d2) / (e_air * (1 - m0) + m0 * e_oil * d2)

    def feed_factor(self, t):
        """Feed ripple r(t), eq. (11) blended by the depth k; mean 1."""
        k = self.k_feed
        if k <= 0.0:
            return 1.0
        w = self.omega_f
        return (1 - k) + k * (math.pi / 4) * (abs(math.sin(w * t)) + abs(math.sin(w * (t - self.tau))))

    def feed_kinks(self):
        """The kinks of r(t) in (0, t_end): zeros of either sine (optional breakpoints)."""
        if self.k_feed <= 0.0:
            return []
        period = math.pi / self.omega_f
        kinks = set()
        for off in (0.0, self.tau):
            n = math.floor(-off / period) + 1
            while off + n * period < self.t_end:
                tk = off + n * period
                if tk > 0:
                    kinks.add(tk)
                n += 1
        return sorted(kinks)

    def pump_flow(self, t, p1, dp, e):
        """Q10 - Q11 - Q12 - Q14: geometric feed minus leakage, flow-over, compression [m^3/s]."""
        q10 = self.d1 * self.w1 * self.e_ctrl * self.feed_factor(t)
        q11 = self.g11 * (p1 - self.p0d)
        q12 = self.g12 * (p1 - self.p0)
        q14 = self.c1 * self.w1 / e * dp
        return q10 - q11 - q12 - q14

    def motor_flow(self, w2, p1, dp, e):
        """Q20 + Q21 + Q22 + Q24: geometric flow, case leakage, flow-over, compression [m^3/s]."""
        return self.d2 * w2 + self.g21 * (p1 - self.p0d) + self.g22 * dp + self.c2 * abs(w2) / e * dp

    def motor_torque(self, dp):
        """M2 = V2/(2 pi) * eta_m * (p1 - p2) [N m]."""
        return self.d2 * self.eta_m * dp

    def load_torque(self, t):
        """Mc(t) = max(0, Mc0 (1 - exp(-t/T)) + Mw sin(W_L t)), T = 0 a step [N m]."""
        rise = 1.0 - math.exp(-t / self.t_rise) if self.t_rise > 0 else 1.0
        ripple = self.m_omega * math.sin(self.omega_l * t) if self.m_omega > 0 else 0.0
        return max(0.0, self.mc0 * rise + ripple)

    def opening(self, spool, x):
        """Port opening h past the overlap: 0 while seated or covered, x - xz otherwise."""
        return x - self.xz if spool >= OPEN else 0.0

    def valve_flow(self, h, dp):
        """Q3 = mu pi d h sqrt(2|dp|/rho) sign(dp), eq. (3), laminar below |dp| = 1 kPa [m^3/s]."""
        if abs(dp) >= LAMINAR_DP:
            root = math.copysign(math.sqrt(abs(dp)), dp)
        else:
            root = dp / math.sqrt(LAMINAR_DP)
        return self.q3_gain * h * root

    def spool_force(self, x, v, h, dp):
        """Net opening force on the spool: pressure - spring - damping - flow force [N]."""
        return self.area * dp - self.cs * (self.x0 + x) - self.damping * v - self.ff_gain * h * abs(dp)

    # ---- the system ------------------------------------------------------------------------

    def rhs(self, spool, shaft, t, p1, w2, x, v):
        """dy/dt in mode (spool, shaft), as a tuple."""
        dp = p1 - self.p2
        e = self.bulk_modulus(p1)
        h = self.opening(spool, x)
        moving = spool == COVERED or spool == OPEN
        net = (
            self.pump_flow(t, p1, dp, e)
            - self.motor_flow(w2, p1, dp, e)
            - self.valve_flow(h, dp)
            - (self.area * v if moving else 0.0)
        )
        if shaft == TURNING:
            dw = (self.motor_torque(dp) - self.load_torque(t)) / self.inertia
        else:
            dw = 0.0
        if moving:
            dx, dv = v, self.spool_force(x, v, h, dp) / self.mass
        else:
            dx, dv = 0.0, 0.0
        return (e / self.vc * net, dw, dx, dv)

    def events(self, spool, shaft, t, p1, w2, x, v):
        """The mode's event functions: spool ones first (1 or 2), then the shaft's (0 or 1)."""
        dp = p1 - self.p2
        if spool == SEATED:
            g = [-self.spool_force(0.0, 0.0, 0.0, dp)]
        elif spool == COVERED:
            g = [x, self.xz - x]
        elif spool == OPEN:
            g = [x - self.xz, self.xmax - x]
        else:
            g = [self.spool_force(self.xmax, 0.0, self.xmax - self.xz, dp)]
        if self.reactive:
            g.append(w2 if shaft == TURNING else self.load_torque(t) - self.motor_torque(dp))
        return g

    def switch(self, i, spool, shaft, y):
        """Handles event i of mode (spool, shaft) at state y (a list, changed in place)."""
        n_spool = 1 if spool in (SEATED, AT_STOP) else 2
        if i >= n_spool:  # the shaft
            if shaft == TURNING:
                y[1] = 0.0
                return spool, STUCK
            return spool, TURNING
        if spool == SEATED:
            y[2], y[3] = 0.0, 0.0
            return COVERED, shaft
        if spool == COVERED:
            if i == 0:
                y[2], y[3] = 0.0, 0.0
                return SEATED, shaft
            y[2] = max(y[2], self.xz + self.edge)
            return OPEN, shaft
        if spool == OPEN:
            if i == 0:
                y[2] = min(y[2], self.xz - self.edge)
                return COVERED, shaft
            y[2], y[3] = self.xmax, 0.0
            return AT_STOP, shaft
        y[2], y[3] = self.xmax, 0.0  # AT_STOP -> OPEN
        return OPEN, shaft

    def settle(self, spool, shaft, t, y, max_switches=8):
        """Applies the force and torque switches that hold already at time t (function < 0).

        Position events (x at 0, xz, xmax) are only taken as crossings: a solver's root lands
        within rounding on either side of the boundary, and taking a -1e-19 m as "below" would
        switch straight back. Returns (spool, shaft, number of switches).
        """
        n = 0
        while True:
            g = self.events(spool, shaft, t, *y)
            force_events = []
            if spool in (SEATED, AT_STOP):
                force_events.append(0)
            if self.reactive:
                force_events.append(len(g) - 1)
            due = [i for i in force_events if g[i] < 0.0]
            if not due:
                return spool, shaft, n
            n += 1
            if n > max_switches:
                raise RuntimeError(f"chattering at t = {t}")
            spool, shaft = self.switch(due[0], spool, shaft, y)

    def initial(self):
        """The cold start: everything at rest, spool seated, a reactive load holding the shaft."""
        return SEATED, (STUCK if self.reactive else TURNING), [0.0, 0.0, 0.0, 0.0]

    def q3(self, spool, p1, x):
        """Valve flow Q3 in a mode [m^3/s] (for the stage t_close)."""
        return self.valve_flow(self.opening(spool, x), p1 - self.p2)

    def grid(self):
        """The sample times of hydrodrive's trace: every sample interval from 0 to t_end."""
        n = int(round(self.t_end / self.dt_sample))
        return [k * self.dt_sample for k in range(n + 1)]


# ---- stages (crates/hydrodrive-core/src/model/stages.rs) ----------------------------------------------------------

SHUT_LPM = 0.5
SHUT_HOLD_S = 0.1


def t_close(t, x, q3, overlap_m):
    """End of stage 2: the first time after which the valve stays shut (|Q3| < 0.5 l/min) for
    at least 0.1 s or to the end, searched from the first maximum of the opening h, and
    interpolated linearly across the threshold: the same rule as stages.rs, on the same grid."""
    n = len(t)
    h = [max(0.0, xi - overlap_m) for xi in x]
    i1 = next((i for i in range(n - 1) if h[i] > 0.0 and h[i + 1] < h[i]), None)
    if i1 is None:
        i1 = 0 if all(v <= 0.0 for v in h) else n - 1
    shut = [abs(q) * M3S_TO_LPM for q in q3]
    start = None
    found = None
    for i in range(i1, n):
        if shut[i] < SHUT_LPM:
            if start is None:
                start = i
            if t[i] - t[start] >= SHUT_HOLD_S - 1e-9 or i == n - 1:
                found = start
                break
        else:
            start = None
    if found is None:
        return None
    s = found
    if s == 0 or s <= i1:
        return t[s]
    qa, qb = shut[s - 1], shut[s]
    frac = min(1.0, max(0.0, (qa - SHUT_LPM) / (qa - qb)))
    return t[s - 1] + frac * (t[s] - t[s - 1])


def trace_figures(drive, grid, p1_s, x_s, q3_s, peak, t_peak):
    """What every peer reports of its run besides its own counts: the peak p1 and its time,
    t_close (stages.rs) and the p1 trace in MPa on the sample grid."""
    return {
        "peak_p1_mpa": peak / 1e6,
        "peak_t_s": t_peak,
        "t_close_s": t_close(list(grid), list(x_s), list(q3_s), drive.xz),
        "p1_mpa": p1_s / 1e6,
    }
