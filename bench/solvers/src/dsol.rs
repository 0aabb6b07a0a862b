//! diffsol (nalgebra back end) on hydrodrive's compiled systems (the drive, a circuit of
//! elements): its BDF, and its SDIRK methods (ESDIRK34, TR-BDF2), with the dense LU of nalgebra.
//!
//! - the equations are a custom `OdeEquations`: the right-hand side calls the model's `rhs`,
//!   and `jacobian_inplace` writes the system's own ∂f/∂y (the analytic one of the direct
//!   valve; a circuit's by its grouped differences, on a zeroed matrix) into diffsol's dense
//!   matrix, so diffsol never differences; a circuit's padding is left out (diffsol sees its
//!   own `dimension()` states);
//! - events: the current mode's event functions as diffsol's root function (padded with the
//!   constant 1 to a fixed count, a 0 handed over as +0: `model::root_value`; diffsol locates
//!   any sign change, and within a mode the functions start >= 0, so the first change is the
//!   event's);
//! - at a root: the state interpolated there, hydrodrive's `on_event` and the events that then
//!   hold at once, and a restart from the new state: `state_mut` (y, dy = f in the new mode, t,
//!   a first step by diffsol's own initial-step rule), which makes BDF start again at order 1
//!   and re-initialises the root finder in the new mode;
//! - breakpoints: a stop time on each (`--breakpoints`), as for CVODE;
//! - the steps' interpolants give the samples on hydrodrive's grid and the maximum of the
//!   measured pressure (the drive's p1, the circuit's p2).

use crate::model::{Breakpoints, Model, System};
use crate::record::{Outcome, Recorder};
use diffsol::{
    ConstantOp, Matrix, NalgebraContext, NalgebraLU, NalgebraMat, NalgebraVec, NonLinearOp,
    NonLinearOpJacobian, OdeBuilder, OdeEquations, OdeEquationsRef, OdeSolverMethod,
    OdeSolverProblem, OdeSolverStopReason, Op, UnitCallable, Vector, VectorCommon,
};
use hydrodrive_core::solver::MAX_EVENTS;
use nalgebra::SVector;
use std::time::Instant;

type V = NalgebraVec<f64>;
type M = NalgebraMat<f64>;
type C = NalgebraContext;
type Ls = NalgebraLU<f64>;

/// Which of diffsol's methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Variable-order BDF (orders 1–5, NDF-style error control).
    Bdf,
    /// ESDIRK34: a 4-stage ESDIRK of order 3 (Jørgensen, Kristensen & Thomsen 2018).
    Esdirk34,
    /// TR-BDF2: the trapezoidal rule and BDF2, order 2.
    TrBdf2,
}

/// The system as diffsol's equations: the model and its initial state.
pub struct Eqn<S: System<N>, const N: usize> {
    model: Model<S, N>,
    y0: SVector<f64, N>,
    n_roots: usize,
    ctx: C,
}

impl<S: System<N>, const N: usize> Eqn<S, N> {
    /// A diffsol vector of the system's own states as its padded state.
    fn to_s(&self, v: &V) -> SVector<f64, N> {
        self.model.pad(v.inner().as_slice())
    }
}

/// Writes the first `dim` values of `x` into `y`.
fn write<const N: usize>(x: &SVector<f64, N>, y: &mut V, dim: usize) {
    for i in 0..dim {
        y[i] = x[i];
    }
}

impl<S: System<N>, const N: usize> Op for Eqn<S, N> {
    type T = f64;
    type V = V;
    type M = M;
    type C = C;
    fn context(&self) -> &C {
        &self.ctx
    }
    fn nstates(&self) -> usize {
        self.model.dim()
    }
    fn nout(&self) -> usize {
        self.model.dim()
    }
    fn nparams(&self) -> usize {
        0
    }
}

/// The right-hand side and its Jacobian.
pub struct Rhs<'a, S: System<N>, const N: usize> {
    eqn: &'a Eqn<S, N>,
}

/// The event functions of the current mode, padded with 1.
pub struct Root<'a, S: System<N>, const N: usize> {
    eqn: &'a Eqn<S, N>,
}

/// The initial state.
pub struct Init<'a, S: System<N>, const N: usize> {
    eqn: &'a Eqn<S, N>,
}

macro_rules! op_of_eqn {
    ($ty:ident, $nout:expr) => {
        impl<S: System<N>, const N: usize> Op for $ty<'_, S, N> {
            type T = f64;
            type V = V;
            type M = M;
            type C = C;
            fn context(&self) -> &C {
                &self.eqn.ctx
            }
            fn nstates(&self) -> usize {
                self.eqn.model.dim()
            }
            fn nout(&self) -> usize {
                #[allow(clippy::redundant_closure_call)]
                ($nout)(self.eqn)
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}
op_of_eqn!(Rhs, |e: &Eqn<S, N>| e.model.dim());
op_of_eqn!(Root, |e: &Eqn<S, N>| e.n_roots);
op_of_eqn!(Init, |e: &Eqn<S, N>| e.model.dim());

impl<S: System<N>, const N: usize> NonLinearOp for Rhs<'_, S, N> {
    fn call_inplace(&self, x: &V, t: f64, y: &mut V) {
        let f = self.eqn.model.rhs(t, &self.eqn.to_s(x));
        write(&f, y, self.eqn.model.dim());
    }
}

impl<S: System<N>, const N: usize> NonLinearOpJacobian for Rhs<'_, S, N> {
    fn jac_mul_inplace(&self, x: &V, t: f64, v: &V, y: &mut V) {
        let v = self.eqn.to_s(v);
        let jv = self
            .eqn
            .model
            .jacobian_with(t, &self.eqn.to_s(x), None, |j| j * v);
        write(&jv, y, self.eqn.model.dim());
    }

    fn jacobian_inplace(&self, x: &V, t: f64, y: &mut M) {
        let n = self.eqn.model.dim();
        self.eqn
            .model
            .jacobian_with(t, &self.eqn.to_s(x), None, |j| {
                // diffsol's dense matrix is nalgebra's, column-major with n rows
                let m = y.inner_mut().as_mut_slice();
                for c in 0..n {
                    m[c * n..(c + 1) * n].copy_from_slice(&j.column(c).as_slice()[..n]);
                }
            });
    }
}

impl<S: System<N>, const N: usize> NonLinearOp for Root<'_, S, N> {
    fn call_inplace(&self, x: &V, t: f64, y: &mut V) {
        let mut g = [0.0; MAX_EVENTS];
        let n_roots = self.eqn.n_roots;
        self.eqn
            .model
            .root_functions(t, &self.eqn.to_s(x), &mut g[..n_roots]);
        for (i, gi) in g[..n_roots].iter().enumerate() {
            y[i] = *gi;
        }
    }
}

impl<S: System<N>, const N: usize> ConstantOp for Init<'_, S, N> {
    fn call_inplace(&self, _t: f64, y: &mut V) {
        write(&self.eqn.y0, y, self.eqn.model.dim());
    }
}

impl<'a, S: System<N>, const N: usize> OdeEquationsRef<'a> for Eqn<S, N> {
    type Mass = UnitCallable<M>;
    type Rhs = Rhs<'a, S, N>;
    type Root = Root<'a, S, N>;
    type Init = Init<'a, S, N>;
    type Out = UnitCallable<M>;
    type Reset = UnitCallable<M>;
}

impl<S: System<N>, const N: usize> OdeEquations for Eqn<S, N> {
    fn rhs(&self) -> Rhs<'_, S, N> {
        Rhs { eqn: self }
    }
    fn mass(&self) -> Option<UnitCallable<M>> {
        None
    }
    fn root(&self) -> Option<Root<'_, S, N>> {
        Some(Root { eqn: self })
    }
    fn init(&self) -> Init<'_, S, N> {
        Init { eqn: self }
    }
    fn set_params(&mut self, _p: &V) {}
    fn get_params(&self, _p: &mut V) {}
}

/// One run of `sys` over `run` at `rtol` with `method`; the wall time from here.
pub fn solve<S: System<N>, const N: usize>(
    sys: &S,
    run: crate::RunSpec,
    rtol: f64,
    breakpoints: Breakpoints,
    method: Method,
) -> Result<Outcome, String> {
    let started = Instant::now();
    let (mode0, mut y0) = sys.start();
    let model = Model::<S, N>::new(sys, mode0);
    model.resolve_at_instant(0.0, &mut y0)?;
    let atol = model.atol(rtol);
    let n_roots = model.root_count();
    let eqn = Eqn {
        model,
        y0,
        n_roots,
        ctx: C::default(),
    };
    let mut problem = OdeBuilder::<M>::new()
        .rtol(rtol)
        .atol(atol.iter().copied())
        .t0(0.0)
        .build_from_eqn(eqn)
        .map_err(|e| format!("diffsol problem: {e}"))?;
    problem.ode_options.max_number_timesteps = usize::MAX / 2;
    let problem = problem;
    let err = |e: diffsol::DiffsolError| format!("diffsol: {e}");
    // The order diffsol's initial-step rule is given at a restart: what a new solver starts
    // with (BDF: 1; an SDIRK method: its tableau's).
    let (rec, counts) = match method {
        Method::Bdf => run_with(
            problem.bdf::<Ls>().map_err(err)?,
            &problem,
            run,
            breakpoints,
            1,
        )?,
        Method::Esdirk34 => {
            let s = problem.esdirk34::<Ls>().map_err(err)?;
            let order = s.order();
            run_with(s, &problem, run, breakpoints, order)?
        }
        Method::TrBdf2 => {
            let s = problem.tr_bdf2::<Ls>().map_err(err)?;
            let order = s.order();
            run_with(s, &problem, run, breakpoints, order)?
        }
    };
    let wall_s = started.elapsed().as_secs_f64();
    let model = &problem.eqn.model;
    let mut out = rec.outcome(sys, wall_s);
    out.steps = counts.steps;
    out.rejected = counts.rejected;
    out.lu = counts.lu;
    out.newton_iters = counts.newton_iters;
    out.rhs_evals = model.rhs_evals();
    out.jac_evals = model.jac_evals();
    out.events = model.events();
    out.restarts = counts.restarts;
    Ok(out)
}

/// What diffsol counted in a run.
struct Counts {
    steps: u64,
    rejected: u64,
    lu: u64,
    newton_iters: u64,
    restarts: u64,
}

/// Steps `solver` to the end of the run: the recording, and diffsol's counts.
fn run_with<'a, S: System<N>, const N: usize, D>(
    mut solver: D,
    problem: &'a OdeSolverProblem<Eqn<S, N>>,
    run: crate::RunSpec,
    breakpoints: Breakpoints,
    start_order: usize,
) -> Result<(Recorder<S::Samples>, Counts), String>
where
    D: OdeSolverMethod<'a, Eqn<S, N>>,
{
    let err = |e: diffsol::DiffsolError| format!("diffsol: {e}");
    let eqn = &problem.eqn;
    let model = &eqn.model;
    let n = model.dim();
    let t_end = run.t_end_s;
    let tol = run.sample_interval_s * 1e-6;
    let mut rec = Recorder::new(
        &model.sys,
        run.sample_interval_s,
        t_end,
        model.mode(),
        &eqn.y0,
    );
    let ps = rec.peak_state();
    let mut restarts = 0u64;
    solver
        .set_stop_time(breakpoints.next_stop(model, 0.0, t_end))
        .map_err(err)?;
    let mut t_prev = 0.0;
    let mut buf = V::zeros(n, C::default());
    let mut dbuf = V::zeros(n, C::default());
    loop {
        let reason = solver.step().map_err(err)?;
        let t_hi = match reason {
            OdeSolverStopReason::RootFound(t_root, _) => t_root,
            _ => solver.state().t,
        };
        let mode = model.mode();
        {
            let clamp = |t: f64| t.clamp(t_prev, t_hi);
            let s = &solver;
            // At a step's end (not a root inside it) the value is the solver's state there.
            let end = match reason {
                OdeSolverStopReason::RootFound(..) => None,
                _ => Some(s.state().y[ps]),
            };
            rec.sample_to(&model.sys, mode, t_hi, |t| {
                s.interpolate_inplace(clamp(t), &mut buf).map_err(err)?;
                Ok(eqn.to_s(&buf))
            })?;
            rec.peak_on_step(
                t_prev,
                t_hi,
                |t| match end {
                    Some(v) if t.to_bits() == t_hi.to_bits() => Ok(v),
                    _ => {
                        s.interpolate_inplace(clamp(t), &mut buf).map_err(err)?;
                        Ok(buf[ps])
                    }
                },
                |t| {
                    s.interpolate_dy_inplace(clamp(t), &mut dbuf).map_err(err)?;
                    Ok(dbuf[ps])
                },
            )?;
        }
        match reason {
            OdeSolverStopReason::InternalTimestep => {}
            OdeSolverStopReason::RootFound(t_root, index) => {
                solver.interpolate_inplace(t_root, &mut buf).map_err(err)?;
                let mut y = eqn.to_s(&buf);
                model.switch(index, t_root, &mut y)?;
                restart(&mut solver, problem, t_root, &y, start_order);
                restarts += 1;
                rec.restarted();
            }
            OdeSolverStopReason::TstopReached => {
                if t_hi >= t_end - tol {
                    break;
                }
                if breakpoints == Breakpoints::Restart {
                    let y = eqn.to_s(solver.state().y);
                    restart(&mut solver, problem, t_hi, &y, start_order);
                    restarts += 1;
                    rec.restarted();
                }
                solver
                    .set_stop_time(breakpoints.next_stop(model, t_hi, t_end))
                    .map_err(err)?;
            }
        }
        t_prev = t_hi;
    }
    if !rec.finish(t_end) {
        return Err(format!("diffsol: the trace ends short of {t_end} s"));
    }
    let stats = solver.get_statistics();
    let counts = Counts {
        steps: stats.number_of_steps as u64,
        rejected: (stats.number_of_error_test_failures + stats.number_of_nonlinear_solver_fails)
            as u64,
        lu: stats.number_of_linear_solver_setups as u64,
        newton_iters: stats.number_of_nonlinear_solver_iterations as u64,
        restarts,
    };
    Ok((rec, counts))
}

/// Restarts `solver` at `(t, y)` in the model's (new) mode, as a fresh solver would start:
/// dy = f(t, y) and diffsol's initial step-size rule. BDF goes back to order 1 and the root
/// finder is re-initialised on the next step (diffsol's handling of a mutated state).
fn restart<'a, S: System<N>, const N: usize, D>(
    solver: &mut D,
    problem: &'a OdeSolverProblem<Eqn<S, N>>,
    t: f64,
    y: &SVector<f64, N>,
    order: usize,
) where
    D: OdeSolverMethod<'a, Eqn<S, N>>,
{
    let f = problem.eqn.model.rhs(t, y);
    let n = problem.eqn.model.dim();
    let mut st = solver.state_mut();
    for i in 0..n {
        st.y[i] = y[i];
        st.dy[i] = f[i];
    }
    *st.t = t;
    st.set_step_size(problem.h0, &problem.atol, problem.rtol, &problem.eqn, order);
}
