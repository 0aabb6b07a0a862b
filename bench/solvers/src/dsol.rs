//! diffsol (nalgebra back end) on hydrodrive's compiled model: its BDF, and its SDIRK methods
//! (ESDIRK34, TR-BDF2), with the dense LU of nalgebra.
//!
//! - the equations are a custom `OdeEquations`: the right-hand side calls the model's `rhs`,
//!   and `jacobian_inplace` writes the model's dense ∂f/∂y (the analytic one of the direct
//!   valve) straight into diffsol's matrix, so diffsol never differences;
//! - events: the current mode's event functions as diffsol's root function (padded with the
//!   constant 1 to a fixed count, a 0 handed over as +0: `model::root_value`; diffsol locates
//!   any sign change, and within a mode the functions start >= 0, so the first change is the
//!   event's);
//! - at a root: the state interpolated there, hydrodrive's `on_event` and the events that then
//!   hold at once, and a restart from the new state: `state_mut` (y, dy = f in the new mode, t,
//!   a first step by diffsol's own initial-step rule), which makes BDF start again at order 1
//!   and re-initialises the root finder in the new mode;
//! - breakpoints: a stop time on each (`--breakpoints`), as for CVODE;
//! - the steps' interpolants give the samples on hydrodrive's grid and the maximum of p1.

use crate::model::{Breakpoints, Model, root_count};
use crate::record::{Outcome, Recorder};
use diffsol::{
    ConstantOp, NalgebraContext, NalgebraLU, NalgebraMat, NalgebraVec, NonLinearOp,
    NonLinearOpJacobian, OdeBuilder, OdeEquations, OdeEquationsRef, OdeSolverMethod,
    OdeSolverProblem, OdeSolverStopReason, Op, UnitCallable, Vector,
};
use hydrodrive_core::model::{Drive, Forcing, Mode, P1, pad, shrink};
use hydrodrive_core::params::Params;
use hydrodrive_core::solver::{MAX_EVENTS, OdeSystem};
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

/// The drive as diffsol's equations: the model and its initial state.
pub struct Eqn<const N: usize> {
    model: Model<N>,
    y0: SVector<f64, N>,
    n_roots: usize,
    ctx: C,
}

fn to_s<const N: usize>(v: &V) -> SVector<f64, N> {
    SVector::from_fn(|i, _| v[i])
}

impl<const N: usize> Op for Eqn<N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    type T = f64;
    type V = V;
    type M = M;
    type C = C;
    fn context(&self) -> &C {
        &self.ctx
    }
    fn nstates(&self) -> usize {
        N
    }
    fn nout(&self) -> usize {
        N
    }
    fn nparams(&self) -> usize {
        0
    }
}

/// The right-hand side and its Jacobian.
pub struct Rhs<'a, const N: usize> {
    eqn: &'a Eqn<N>,
}

/// The event functions of the current mode, padded with 1.
pub struct Root<'a, const N: usize> {
    eqn: &'a Eqn<N>,
}

/// The initial state.
pub struct Init<'a, const N: usize> {
    eqn: &'a Eqn<N>,
}

macro_rules! op_of_eqn {
    ($ty:ident, $nout:expr) => {
        impl<const N: usize> Op for $ty<'_, N>
        where
            Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
        {
            type T = f64;
            type V = V;
            type M = M;
            type C = C;
            fn context(&self) -> &C {
                &self.eqn.ctx
            }
            fn nstates(&self) -> usize {
                N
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
op_of_eqn!(Rhs, |_: &Eqn<N>| N);
op_of_eqn!(Root, |e: &Eqn<N>| e.n_roots);
op_of_eqn!(Init, |_: &Eqn<N>| N);

impl<const N: usize> NonLinearOp for Rhs<'_, N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    fn call_inplace(&self, x: &V, t: f64, y: &mut V) {
        let f = self.eqn.model.rhs(t, &to_s(x));
        for i in 0..N {
            y[i] = f[i];
        }
    }
}

impl<const N: usize> NonLinearOpJacobian for Rhs<'_, N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    fn jac_mul_inplace(&self, x: &V, t: f64, v: &V, y: &mut V) {
        let jv = self.eqn.model.jacobian(t, &to_s(x)) * to_s::<N>(v);
        for i in 0..N {
            y[i] = jv[i];
        }
    }

    fn jacobian_inplace(&self, x: &V, t: f64, y: &mut M) {
        let j = self.eqn.model.jacobian(t, &to_s(x));
        for c in 0..N {
            for r in 0..N {
                y[(r, c)] = j[(r, c)];
            }
        }
    }
}

impl<const N: usize> NonLinearOp for Root<'_, N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    fn call_inplace(&self, x: &V, t: f64, y: &mut V) {
        let mut g = [0.0; MAX_EVENTS];
        let n_roots = self.eqn.n_roots;
        self.eqn
            .model
            .root_functions(t, &to_s(x), &mut g[..n_roots]);
        for (i, gi) in g[..n_roots].iter().enumerate() {
            y[i] = *gi;
        }
    }
}

impl<const N: usize> ConstantOp for Init<'_, N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    fn call_inplace(&self, _t: f64, y: &mut V) {
        for i in 0..N {
            y[i] = self.eqn.y0[i];
        }
    }
}

impl<'a, const N: usize> OdeEquationsRef<'a> for Eqn<N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    type Mass = UnitCallable<M>;
    type Rhs = Rhs<'a, N>;
    type Root = Root<'a, N>;
    type Init = Init<'a, N>;
    type Out = UnitCallable<M>;
    type Reset = UnitCallable<M>;
}

impl<const N: usize> OdeEquations for Eqn<N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    fn rhs(&self) -> Rhs<'_, N> {
        Rhs { eqn: self }
    }
    fn mass(&self) -> Option<UnitCallable<M>> {
        None
    }
    fn root(&self) -> Option<Root<'_, N>> {
        Some(Root { eqn: self })
    }
    fn init(&self) -> Init<'_, N> {
        Init { eqn: self }
    }
    fn set_params(&mut self, _p: &V) {}
    fn get_params(&self, _p: &mut V) {}
}

/// One run of `params` at `rtol` with `method`.
pub fn solve(
    params: &Params,
    rtol: f64,
    breakpoints: Breakpoints,
    method: Method,
) -> Result<Outcome, String> {
    let drive = Drive::from_params(params);
    if drive.pilot.is_some() {
        solve_sized::<7>(&drive, params, rtol, breakpoints, method)
    } else {
        solve_sized::<4>(&drive, params, rtol, breakpoints, method)
    }
}

fn solve_sized<const N: usize>(
    drive: &Drive,
    params: &Params,
    rtol: f64,
    breakpoints: Breakpoints,
    method: Method,
) -> Result<Outcome, String>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    let started = Instant::now();
    let (mode0, y_full) = drive.initial();
    let model = Model::<N>::new(drive, mode0);
    let mut y0: SVector<f64, N> = shrink(&y_full);
    model.resolve_at_instant(0.0, &mut y0)?;
    let atol = model.atol(rtol);
    let n_roots = root_count(drive);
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
    let (rec, steps, rejected, restarts) = match method {
        Method::Bdf => run(
            problem.bdf::<Ls>().map_err(err)?,
            &problem,
            params,
            breakpoints,
            1,
        )?,
        Method::Esdirk34 => {
            let s = problem.esdirk34::<Ls>().map_err(err)?;
            let order = s.order();
            run(s, &problem, params, breakpoints, order)?
        }
        Method::TrBdf2 => {
            let s = problem.tr_bdf2::<Ls>().map_err(err)?;
            let order = s.order();
            run(s, &problem, params, breakpoints, order)?
        }
    };
    let wall_s = started.elapsed().as_secs_f64();
    let model = &problem.eqn.model;
    let mut out = Outcome::from_recorder(rec, drive, wall_s);
    out.steps = steps;
    out.rejected = rejected;
    out.rhs_evals = model.rhs_evals();
    out.jac_evals = model.jac_evals();
    out.events = model.events();
    out.restarts = restarts;
    Ok(out)
}

/// Steps `solver` to the end of the run: the trace, and (steps, rejected, restarts).
fn run<'a, const N: usize, S>(
    mut solver: S,
    problem: &'a OdeSolverProblem<Eqn<N>>,
    params: &Params,
    breakpoints: Breakpoints,
    start_order: usize,
) -> Result<(Recorder, u64, u64, u64), String>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
    S: OdeSolverMethod<'a, Eqn<N>>,
{
    let err = |e: diffsol::DiffsolError| format!("diffsol: {e}");
    let model = &problem.eqn.model;
    let t_end = params.run.t_end_s;
    let tol = params.run.sample_interval_s * 1e-6;
    let mut rec = Recorder::new(
        &model.drive,
        params.run.sample_interval_s,
        t_end,
        model.mode(),
        &pad(&problem.eqn.y0),
    );
    let mut restarts = 0u64;
    solver
        .set_stop_time(breakpoints.next_stop(model, 0.0, t_end))
        .map_err(err)?;
    let mut t_prev = 0.0;
    let mut buf = V::zeros(N, C::default());
    let mut dbuf = V::zeros(N, C::default());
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
            rec.sample_to(&model.drive, mode, t_hi, |t| {
                s.interpolate_inplace(clamp(t), &mut buf).map_err(err)?;
                Ok(pad(&to_s::<N>(&buf)))
            })?;
            rec.peak_on_step(
                t_prev,
                t_hi,
                |t| {
                    s.interpolate_inplace(clamp(t), &mut buf).map_err(err)?;
                    Ok(buf[P1])
                },
                |t| {
                    s.interpolate_dy_inplace(clamp(t), &mut dbuf).map_err(err)?;
                    Ok(dbuf[P1])
                },
            )?;
        }
        match reason {
            OdeSolverStopReason::InternalTimestep => {}
            OdeSolverStopReason::RootFound(t_root, index) => {
                solver.interpolate_inplace(t_root, &mut buf).map_err(err)?;
                let mut y = to_s::<N>(&buf);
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
                    let y = to_s::<N>(solver.state().y);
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
    Ok((
        rec,
        stats.number_of_steps as u64,
        (stats.number_of_error_test_failures + stats.number_of_nonlinear_solver_fails) as u64,
        restarts,
    ))
}

/// Restarts `solver` at `(t, y)` in the model's (new) mode, as a fresh solver would start:
/// dy = f(t, y) and diffsol's initial step-size rule. BDF goes back to order 1 and the root
/// finder is re-initialised on the next step (diffsol's handling of a mutated state).
fn restart<'a, const N: usize, S>(
    solver: &mut S,
    problem: &'a OdeSolverProblem<Eqn<N>>,
    t: f64,
    y: &SVector<f64, N>,
    order: usize,
) where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
    S: OdeSolverMethod<'a, Eqn<N>>,
{
    let f = problem.eqn.model.rhs(t, y);
    let mut st = solver.state_mut();
    for i in 0..N {
        st.y[i] = y[i];
        st.dy[i] = f[i];
    }
    *st.t = t;
    st.set_step_size(problem.h0, &problem.atol, problem.rtol, &problem.eqn, order);
}
