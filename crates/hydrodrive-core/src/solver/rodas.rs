//! RODAS: a stiffly accurate, L-stable Rosenbrock method of order 4 with an embedded order-3
//! solution (Hairer & Wanner, *Solving Ordinary Differential Equations II*, 2nd ed., §IV.7,
//! Table 7.2 coefficients in the transformed form of their code `RODAS`).
//!
//! One step from `(t, y)` with size `h`, `W = I/(γ h) − J`, `J = ∂f/∂y`, `f_t = ∂f/∂t`:
//!
//! ```text
//! W k_i = f(t + c_i h, y + Σ_{j<i} a_ij k_j) + Σ_{j<i} (c_ij / h) k_j + d_i h f_t,   i = 1..6
//! ```
//!
//! with the stage-5 and stage-6 arguments at `t + h`; the embedded solution is
//! `y + Σ a_5j k_j + k_5`, the new solution adds `k_6`, and `k_6` is the error estimate. The
//! Jacobian and `f_t` come from the system (or forward differences) and are reused when a step
//! is retried. The forcing is evaluated at the four distinct times of a step (`t + c_2 h`,
//! `t + c_3 h`, `t + c_4 h`, `t + h`); the one at `t + h` also serves the end slope and the
//! next step's Jacobian and first stage.

use super::lu::Lu;
use super::{MAX_EVENTS, OdeSystem, Options, Segment, SolverError, Stats};
use nalgebra::{SMatrix, SVector};

const GAMMA: f64 = 0.25;
const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
const D1: f64 = 0.25;
const D2: f64 = -0.1043;
const D3: f64 = 0.1035;
const D4: f64 = -0.036_200_000_000_000_23;
const A21: f64 = 1.544;
const A31: f64 = 0.946_678_528_081_582_6;
const A32: f64 = 0.255_701_169_898_328_4;
const A41: f64 = 3.314_825_187_068_521;
const A42: f64 = 2.896_124_015_972_201;
const A43: f64 = 0.998_641_913_997_781_7;
const A51: f64 = 1.221_224_509_226_641;
const A52: f64 = 6.019_134_481_288_629;
const A53: f64 = 12.537_083_329_320_87;
const A54: f64 = -0.687_886_036_105_895;
const C21: f64 = -5.6688;
const C31: f64 = -2.430_093_356_833_875;
const C32: f64 = -0.206_359_915_709_191_5;
const C41: f64 = -0.107_352_905_815_137_5;
const C42: f64 = -9.594_562_251_023_355;
const C43: f64 = -20.470_286_148_096_16;
const C51: f64 = 7.496_443_313_967_647;
const C52: f64 = -10.246_804_314_643_52;
const C53: f64 = -33.999_903_528_199_05;
const C54: f64 = 11.708_908_932_061_6;
const C61: f64 = 8.083_246_795_921_522;
const C62: f64 = -7.981_132_988_064_893;
const C63: f64 = -31.521_594_328_743_71;
const C64: f64 = 16.319_305_431_231_36;
const C65: f64 = -6.058_818_238_834_054;

/// Interior points of each step at which the event functions are checked as well.
const EVENT_PROBES: usize = 3;

/// Step-size controller limits and safety factor.
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 6.0;
const SAFETY: f64 = 0.9;
/// A step that would reach this fraction of the way to its limit is landed on the limit
/// instead (no sliver of a step left after it).
const CLIP: f64 = 0.999;

/// The integrator's state between steps, for a system of `N` states with modes `M` and
/// forcing `F`.
pub struct Integrator<const N: usize, M, F> {
    t: f64,
    y: SVector<f64, N>,
    f: SVector<f64, N>,
    /// The system's forcing at `t`.
    at: F,
    mode: M,
    h: f64,
    g: [f64; MAX_EVENTS],
    n_g: usize,
    atol: SVector<f64, N>,
    opts: Options,
    stats: Stats,
    /// The last accepted step and its error, for the predictive controller.
    last_accepted: Option<(f64, f64)>,
    /// The step's linearisation and, for a band system, the iteration matrix's factors: kept
    /// here, written in place each step (a padded circuit's are kilobytes).
    lin: Linearisation<N>,
    lu: Lu<N>,
}

/// An integrator's place between two steps, without what each step makes afresh (its
/// linearisation and factors): put back with [`Integrator::restore`], the integrator takes the
/// same steps from there as it took the first time, bit for bit. A co-simulation that has
/// stepped past the instant an input changes goes back to one of these and steps again onto
/// that instant, as a run aimed at it would have.
#[derive(Clone, Copy)]
pub struct Checkpoint<const N: usize, M, F> {
    t: f64,
    y: SVector<f64, N>,
    f: SVector<f64, N>,
    at: F,
    mode: M,
    h: f64,
    g: [f64; MAX_EVENTS],
    n_g: usize,
    stats: Stats,
    last_accepted: Option<(f64, f64)>,
}

impl<const N: usize, M, F> Checkpoint<N, M, F> {
    /// Its time [s].
    pub fn t(&self) -> f64 {
        self.t
    }
}

/// The iteration matrix's pieces at the step's start.
struct Linearisation<const N: usize> {
    jac: SMatrix<f64, N, N>,
    f_t: SVector<f64, N>,
}

impl<const N: usize, M: Copy + PartialEq + std::fmt::Debug, F: Copy> Integrator<N, M, F> {
    /// Starts at `(t, y)` in `mode`, first resolving any event that holds already there.
    pub fn new<S>(
        sys: &S,
        mode: M,
        t: f64,
        y: SVector<f64, N>,
        opts: Options,
    ) -> Result<Self, SolverError>
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        let mut me = Self {
            t,
            y,
            f: SVector::zeros(),
            at: sys.forcing(t),
            mode,
            h: opts.h_init,
            g: [0.0; MAX_EVENTS],
            n_g: 0,
            atol: sys.scale() * opts.rtol,
            opts,
            stats: Stats::default(),
            last_accepted: None,
            lin: Linearisation {
                jac: SMatrix::zeros(),
                f_t: SVector::zeros(),
            },
            lu: Lu::identity(),
        };
        me.restart(sys)?;
        Ok(me)
    }

    /// Continues from the current `(t, y, mode)` with a new system (new parameters): the
    /// tolerances are re-derived, pending events resolved and the slope re-evaluated.
    pub fn restart<S>(&mut self, sys: &S) -> Result<(), SolverError>
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        self.atol = sys.scale() * self.opts.rtol;
        self.at = sys.forcing(self.t);
        self.resolve_events_at_instant(sys)?;
        Ok(())
    }

    /// Replaces the state and mode (a restart from new initial conditions).
    pub fn reset<S>(
        &mut self,
        sys: &S,
        mode: M,
        t: f64,
        y: SVector<f64, N>,
    ) -> Result<(), SolverError>
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        self.t = t;
        self.y = y;
        self.mode = mode;
        self.h = self.opts.h_init;
        self.stats = Stats::default();
        self.last_accepted = None;
        self.restart(sys)
    }

    /// Time reached [s].
    pub fn t(&self) -> f64 {
        self.t
    }
    /// State at `t`.
    pub fn y(&self) -> SVector<f64, N> {
        self.y
    }
    /// Mode at `t`.
    pub fn mode(&self) -> M {
        self.mode
    }
    /// Solver work since the start or the last [`Self::reset`].
    pub fn stats(&self) -> Stats {
        self.stats
    }
    /// The settings it runs with.
    pub fn options(&self) -> Options {
        self.opts
    }

    /// Where it stands now, to come back to with [`Self::restore`].
    pub fn checkpoint(&self) -> Checkpoint<N, M, F> {
        Checkpoint {
            t: self.t,
            y: self.y,
            f: self.f,
            at: self.at,
            mode: self.mode,
            h: self.h,
            g: self.g,
            n_g: self.n_g,
            stats: self.stats,
            last_accepted: self.last_accepted,
        }
    }

    /// Back to a checkpoint this integrator (with the same system) passed.
    pub fn restore(&mut self, c: &Checkpoint<N, M, F>) {
        self.t = c.t;
        self.y = c.y;
        self.f = c.f;
        self.at = c.at;
        self.mode = c.mode;
        self.h = c.h;
        self.g = c.g;
        self.n_g = c.n_g;
        self.stats = c.stats;
        self.last_accepted = c.last_accepted;
    }

    /// Whether the step from checkpoint `c`, aimed at a limit after `t_limit`, could have
    /// ended elsewhere had it been aimed at `t_limit` itself. [`Self::step`] lands a trial
    /// step on its limit when it would reach [`CLIP`] of the way there; trials only shrink
    /// from the first, `min(h, h_max)`, so a first trial short of that fraction of the way to
    /// `t_limit` makes the same step either way, and so does a step a breakpoint at or before
    /// `t_limit` ends first.
    pub fn limit_matters<S>(&self, sys: &S, c: &Checkpoint<N, M, F>, t_limit: f64) -> bool
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        let breakpoint_first = sys.next_breakpoint(c.t).is_some_and(|tb| tb <= t_limit);
        !breakpoint_first && c.h.min(self.opts.h_max) >= (t_limit - c.t) * CLIP
    }

    /// Applies every event that holds at the current instant (function already `< 0`), then
    /// evaluates the slope and the event functions for the next step (`self.at` is the
    /// forcing at the instant).
    fn resolve_events_at_instant<S>(&mut self, sys: &S) -> Result<(), SolverError>
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        let mut count = 0;
        loop {
            self.n_g = sys.events(self.mode, self.t, &self.y, &mut self.g);
            let Some(i) = (0..self.n_g).find(|&i| self.g[i] < 0.0) else {
                break;
            };
            count += 1;
            if count > self.opts.max_events_at_instant {
                return Err(SolverError::Chattering {
                    t_s: self.t,
                    count: count - 1,
                });
            }
            sys.on_event(i, &mut self.mode, self.t, &mut self.y);
            self.stats.events += 1;
        }
        self.f = sys.rhs(self.mode, &self.at, &self.y);
        self.stats.rhs_evals += 1;
        if !all_finite(&self.y) || !all_finite(&self.f) {
            return Err(SolverError::NonFinite { t_s: self.t });
        }
        Ok(())
    }

    fn linearise<S>(&mut self, sys: &S)
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        self.stats.jacobians += 1;
        let Linearisation { jac, f_t } = &mut self.lin;
        if sys.jacobian(self.mode, &self.at, &self.y, &self.f, jac, f_t) {
            return;
        }
        let sqrt_eps = f64::EPSILON.sqrt();
        let scale = sys.scale();
        let n = sys.dimension();
        for j in 0..n {
            let delta = sqrt_eps * self.y[j].abs().max(scale[j]);
            let mut yp = self.y;
            yp[j] += delta;
            let fp = sys.rhs(self.mode, &self.at, &yp);
            let dj = (fp - self.f) / (yp[j] - self.y[j]);
            self.lin.jac.set_column(j, &dj);
        }
        let dt = sqrt_eps * self.t.abs().max(1e-3);
        self.lin.f_t = (sys.rhs(self.mode, &sys.forcing(self.t + dt), &self.y) - self.f) / dt;
        self.stats.rhs_evals += n as u64 + 1;
    }

    /// One Rosenbrock step of size `h` from the current point: the new state, its weighted
    /// RMS error (≤ 1 passes) and the forcing at `t + h`.
    fn attempt<S>(&mut self, sys: &S, h: f64) -> Option<(SVector<f64, N>, f64, F)>
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        let lin = &self.lin;
        let n = sys.dimension();
        // A system of full size takes the factorisation with its bound known at compile time
        // (unrolled for the drive's 4 × 4); a padded one works on its leading block only, a
        // band one in place on its band.
        let (lower, upper) = sys.bandwidth();
        let full;
        let lu = if lower + upper + 1 < n && n < N {
            if !self
                .lu
                .refactor_banded(&lin.jac, 1.0 / (GAMMA * h), n, lower, upper)
            {
                return None;
            }
            &self.lu
        } else {
            let w = SMatrix::<f64, N, N>::identity() / (GAMMA * h) - lin.jac;
            full = if n == N {
                Lu::leading(w, N)?
            } else {
                Lu::leading(w, n)?
            };
            &full
        };
        let (t, y, m) = (self.t, self.y, self.mode);
        let ft = lin.f_t * h;
        let k1 = lu.solve(&(self.f + ft * D1));
        let f2 = sys.rhs(m, &sys.forcing(t + C2 * h), &(y + k1 * A21));
        let k2 = lu.solve(&(f2 + k1 * (C21 / h) + ft * D2));
        let f3 = sys.rhs(m, &sys.forcing(t + C3 * h), &(y + k1 * A31 + k2 * A32));
        let k3 = lu.solve(&(f3 + (k1 * C31 + k2 * C32) / h + ft * D3));
        let f4 = sys.rhs(
            m,
            &sys.forcing(t + C4 * h),
            &(y + k1 * A41 + k2 * A42 + k3 * A43),
        );
        let k4 = lu.solve(&(f4 + (k1 * C41 + k2 * C42 + k3 * C43) / h + ft * D4));
        let dy5 = k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54;
        let at_end = sys.forcing(t + h);
        let f5 = sys.rhs(m, &at_end, &(y + dy5));
        let k5 = lu.solve(&(f5 + (k1 * C51 + k2 * C52 + k3 * C53 + k4 * C54) / h));
        let dy6 = dy5 + k5;
        let f6 = sys.rhs(m, &at_end, &(y + dy6));
        let k6 = lu.solve(&(f6 + (k1 * C61 + k2 * C62 + k3 * C63 + k4 * C64 + k5 * C65) / h));
        self.stats.rhs_evals += 5;
        let y_new = y + dy6 + k6;
        let err = if n == N {
            self.error_norm(&y, &y_new, &k6, N)
        } else {
            self.error_norm(&y, &y_new, &k6, n)
        };
        Some((y_new, err, at_end))
    }

    /// The weighted RMS of the error estimate `k6` over the first `n` components.
    #[inline(always)]
    fn error_norm(
        &self,
        y: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        k6: &SVector<f64, N>,
        n: usize,
    ) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            let sc = self.atol[i] + self.opts.rtol * y[i].abs().max(y_new[i].abs());
            sum += (k6[i] / sc).powi(2);
        }
        (sum / n as f64).sqrt()
    }

    /// Takes one accepted step that ends no later than `t_limit`, at the next breakpoint, or at
    /// the first event inside it, whichever comes first, and returns the step as a segment in
    /// the mode it was taken in. After an event the integrator stands at the event time in the
    /// new mode.
    pub fn step<S>(&mut self, sys: &S, t_limit: f64) -> Result<Segment<N, M>, SolverError>
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        super::give_way();
        let t_end = match sys.next_breakpoint(self.t) {
            Some(tb) if tb < t_limit => tb,
            _ => t_limit,
        };
        self.linearise(sys);
        let h_min = 16.0 * f64::EPSILON * self.t.abs().max(1e-3);
        let mut h = self.h.min(self.opts.h_max);
        for _ in 0..self.opts.max_attempts_per_step {
            let remaining = t_end - self.t;
            let clipped = h >= remaining * CLIP;
            let h_try = if clipped { remaining } else { h };
            if h_try < h_min {
                return Err(SolverError::StepSizeCollapse {
                    t_s: self.t,
                    h_s: h_try,
                });
            }
            let result = self.attempt(sys, h_try);
            let Some((y_new, err, at_stage_end)) =
                result.filter(|(y, e, _)| e.is_finite() && all_finite(y))
            else {
                self.stats.rejected += 1;
                h = h_try * FAC_MIN;
                continue;
            };
            let err = err.max(1e-10);
            // err^(−1/4) as two square roots (a pow costs several times more, twice a step).
            let mut fac = (SAFETY / err.sqrt().sqrt()).clamp(FAC_MIN, FAC_MAX);
            if err > 1.0 {
                self.stats.rejected += 1;
                h = h_try * fac.min(1.0);
                continue;
            }
            // Gustafsson's predictive controller (as in Hairer's RODAS): take the more cautious
            // of the standard proposal and one that extrapolates the error's trend.
            if let Some((h_prev, err_prev)) = self.last_accepted {
                let fac_pred = (SAFETY * (h_try / h_prev) * (err_prev / (err * err)).sqrt().sqrt())
                    .clamp(FAC_MIN, FAC_MAX);
                fac = fac.min(fac_pred);
            }
            self.last_accepted = Some((h_try, err.max(1e-2)));
            self.stats.steps += 1;
            let t_new = if clipped { t_end } else { self.t + h_try };
            // The stages ended at t + h; a step clipped onto a limit may end a rounding away
            // (the same time is the same bits).
            let at_new = if t_new.to_bits() == (self.t + h_try).to_bits() {
                at_stage_end
            } else {
                sys.forcing(t_new)
            };
            let f_new = sys.rhs(self.mode, &at_new, &y_new);
            self.stats.rhs_evals += 1;
            // The controller's proposal; a step shortened to land on a limit keeps the longer one.
            self.h = (h_try * fac).max(if clipped { h } else { 0.0 });
            let seg = Segment {
                t0: self.t,
                t1: t_new,
                y0: self.y,
                y1: y_new,
                f0: self.f,
                f1: f_new,
                mode: self.mode,
            };
            return self.finish_step(sys, seg, at_new);
        }
        Err(SolverError::StepSizeCollapse {
            t_s: self.t,
            h_s: h,
        })
    }

    /// Checks the accepted segment for events; moves the integrator to its end (where the
    /// forcing is `at_end`) or to the earliest event in it.
    fn finish_step<S>(
        &mut self,
        sys: &S,
        mut seg: Segment<N, M>,
        at_end: F,
    ) -> Result<Segment<N, M>, SolverError>
    where
        S: OdeSystem<N, Mode = M, Forcing = F>,
    {
        let mut g1 = [0.0; MAX_EVENTS];
        let n = sys.events(seg.mode, seg.t1, &seg.y1, &mut g1);
        // The event functions at interior points of the step too, so a function that dips below
        // zero and comes back within one step (a shaft that stops and is pushed on again) is not
        // missed: the first bracket with a sign change is the one located.
        let h = seg.t1 - seg.t0;
        let mut probes = [(0.0, [0.0; MAX_EVENTS]); EVENT_PROBES];
        for (k, (t, g)) in probes.iter_mut().enumerate() {
            *t = seg.t0 + h * (k + 1) as f64 / (EVENT_PROBES + 1) as f64;
            sys.events(seg.mode, *t, &seg.state_at(*t), g);
        }
        let mut first: Option<(usize, f64)> = None;
        for i in 0..n.min(self.n_g) {
            if self.g[i] < 0.0 {
                continue;
            }
            let (mut ta, mut ga) = (seg.t0, self.g[i]);
            let points = probes
                .iter()
                .map(|(t, g)| (*t, g[i]))
                .chain(std::iter::once((seg.t1, g1[i])));
            for (tb, gb) in points {
                if gb < 0.0 {
                    let t_root = locate_root(sys, &seg, i, (ta, ga), (tb, gb));
                    if first.is_none_or(|(_, tf)| t_root < tf) {
                        first = Some((i, t_root));
                    }
                    break;
                }
                (ta, ga) = (tb, gb);
            }
        }
        match first {
            None => {
                self.t = seg.t1;
                self.y = seg.y1;
                self.f = seg.f1;
                self.at = at_end;
                self.g = g1;
                self.n_g = n;
            }
            Some((i, t_root)) => {
                let y_root = seg.state_at(t_root);
                self.at = sys.forcing(t_root);
                seg.f1 = sys.rhs(seg.mode, &self.at, &y_root);
                self.stats.rhs_evals += 1;
                seg.t1 = t_root;
                seg.y1 = y_root;
                self.t = t_root;
                self.y = y_root;
                sys.on_event(i, &mut self.mode, t_root, &mut self.y);
                self.stats.events += 1;
                self.resolve_events_at_instant(sys)?;
            }
        }
        if !all_finite(&self.y) {
            return Err(SolverError::NonFinite { t_s: self.t });
        }
        Ok(seg)
    }
}

/// The Illinois (modified regula falsi) method on the segment's interpolant: returns the end
/// of the final bracket at which event `i` has already fired (`g < 0`).
fn locate_root<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    seg: &Segment<N, S::Mode>,
    i: usize,
    (mut a, mut ga): (f64, f64),
    (mut b, mut gb): (f64, f64),
) -> f64 {
    let tol = 4.0 * f64::EPSILON * b.abs().max(1e-3);
    let mut side = 0i8;
    let mut g = [0.0; MAX_EVENTS];
    for _ in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut t = if (ga - gb).abs() <= f64::MIN_POSITIVE {
            0.5 * (a + b)
        } else {
            b - gb * (b - a) / (gb - ga)
        };
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        sys.events(seg.mode, t, &seg.state_at(t), &mut g);
        let gt = g[i];
        if gt < 0.0 {
            b = t;
            gb = gt;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            a = t;
            ga = gt;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
    }
    b
}

fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|x| x.is_finite())
}
