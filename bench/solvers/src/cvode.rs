//! SUNDIALS CVODE (BDF, Newton iteration, dense direct linear solver) on hydrodrive's compiled
//! model, through the `sundials-sys` bindings of the system's SUNDIALS 6.4.
//!
//! - right-hand side and dense Jacobian: the model's own (`CVodeSetJacFn`, no difference
//!   quotients);
//! - events: the current mode's event functions as CVODE root functions (`CVodeRootInit`,
//!   padded with the constant 1 to a fixed count, a 0 handed over as +0: `model::root_value`),
//!   only downward crossings (`CVodeSetRootDirection` −1: an event fires when its function
//!   goes from >= 0 to < 0);
//! - at a root: hydrodrive's `on_event`, the events that then hold at once, and a restart with
//!   `CVodeReInit` from the new state (order 1, a new step size estimate);
//! - breakpoints (the feed ripple's kinks): `CVodeSetStopTime` on each (or not, or a restart
//!   there; `--breakpoints`);
//! - one step at a time (`CV_ONE_STEP`): each step's interpolant (`CVodeGetDky`) gives the
//!   samples on hydrodrive's grid and the located maximum of p1.
//!
//! Every `unsafe` block of the crate is in this module.
#![allow(unsafe_code)]

use crate::model::{Breakpoints, Model, root_count};
use crate::record::{Outcome, Recorder};
use hydrodrive_core::model::{Drive, Forcing, Mode, P1, pad, shrink};
use hydrodrive_core::params::Params;
use hydrodrive_core::solver::OdeSystem;
use nalgebra::SVector;
use std::ffi::{c_int, c_long, c_void};
use std::ptr;
use std::time::Instant;
use sundials_sys as sun;

/// Reads a serial N_Vector of length `N`.
///
/// # Safety
/// `v` must be a valid serial N_Vector of length `N`.
unsafe fn read<const N: usize>(v: sun::N_Vector) -> SVector<f64, N> {
    // SAFETY: by the caller's contract the data pointer holds N contiguous reals.
    let data = unsafe { std::slice::from_raw_parts(sun::N_VGetArrayPointer(v), N) };
    SVector::from_column_slice(data)
}

/// Writes `x` into a serial N_Vector of length `N`.
///
/// # Safety
/// `v` must be a valid serial N_Vector of length `N`, not aliased during the call.
unsafe fn write<const N: usize>(v: sun::N_Vector, x: &SVector<f64, N>) {
    // SAFETY: by the caller's contract the data pointer holds N contiguous, unaliased reals.
    let data = unsafe { std::slice::from_raw_parts_mut(sun::N_VGetArrayPointer(v), N) };
    data.copy_from_slice(x.as_slice());
}

/// CVODE's right-hand side callback: `ydot = f(mode, t, y)`.
unsafe extern "C" fn rhs_cb<const N: usize>(
    t: sun::realtype,
    y: sun::N_Vector,
    ydot: sun::N_Vector,
    user_data: *mut c_void,
) -> c_int
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    // SAFETY: `user_data` is the `Model<N>` registered with CVodeSetUserData, which outlives
    // the CVODE memory (see `Cvode`); CVODE passes serial vectors of length N.
    let model = unsafe { &*(user_data as *const Model<N>) };
    let f = model.rhs(t, &unsafe { read::<N>(y) });
    if !f.iter().all(|v| v.is_finite()) {
        return 1; // recoverable: CVODE retries with a smaller step
    }
    // SAFETY: as above; `ydot` is CVODE's output vector for this call.
    unsafe { write(ydot, &f) };
    0
}

/// CVODE's Jacobian callback: the model's dense ∂f/∂y into the dense SUNMatrix `jac`.
unsafe extern "C" fn jac_cb<const N: usize>(
    t: sun::realtype,
    y: sun::N_Vector,
    _fy: sun::N_Vector,
    jac: sun::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sun::N_Vector,
    _tmp2: sun::N_Vector,
    _tmp3: sun::N_Vector,
) -> c_int
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    // SAFETY: as in `rhs_cb`.
    let model = unsafe { &*(user_data as *const Model<N>) };
    let j = model.jacobian(t, &unsafe { read::<N>(y) });
    // SAFETY: `jac` is the N × N dense matrix given to CVodeSetLinearSolver: its data is
    // column-major with leading dimension N (SUNDenseMatrix_LData = N·N).
    let data = unsafe { std::slice::from_raw_parts_mut(sun::SUNDenseMatrix_Data(jac), N * N) };
    data.copy_from_slice(j.as_slice()); // nalgebra is column-major too
    0
}

/// CVODE's root callback: the mode's event functions, padded with 1.
unsafe extern "C" fn root_cb<const N: usize>(
    t: sun::realtype,
    y: sun::N_Vector,
    gout: *mut sun::realtype,
    user_data: *mut c_void,
) -> c_int
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    // SAFETY: as in `rhs_cb`.
    let model = unsafe { &*(user_data as *const Model<N>) };
    let n_roots = root_count(&model.drive);
    // SAFETY: `gout` has room for the `n_roots` functions registered with CVodeRootInit.
    let out = unsafe { std::slice::from_raw_parts_mut(gout, n_roots) };
    model.root_functions(t, &unsafe { read::<N>(y) }, out);
    0
}

/// Owns every SUNDIALS object of one run and frees them on drop.
struct Cvode {
    ctx: sun::SUNContext,
    mem: *mut c_void,
    y: sun::N_Vector,
    dky: sun::N_Vector,
    atol: sun::N_Vector,
    a: sun::SUNMatrix,
    ls: sun::SUNLinearSolver,
}

impl Drop for Cvode {
    fn drop(&mut self) {
        // SAFETY: each pointer was created by the matching SUNDIALS constructor in `new` (or
        // is null, which these destructors accept or which is skipped) and is freed once.
        unsafe {
            if !self.mem.is_null() {
                sun::CVodeFree(&mut self.mem);
            }
            if !self.ls.is_null() {
                sun::SUNLinSolFree(self.ls);
            }
            if !self.a.is_null() {
                sun::SUNMatDestroy(self.a);
            }
            for v in [self.y, self.dky, self.atol] {
                if !v.is_null() {
                    sun::N_VDestroy(v);
                }
            }
            if !self.ctx.is_null() {
                sun::SUNContext_Free(&mut self.ctx);
            }
        }
    }
}

fn check(flag: c_int, what: &str) -> Result<(), String> {
    if flag < 0 {
        Err(format!("{what} failed with flag {flag}"))
    } else {
        Ok(())
    }
}

impl Cvode {
    /// CVODE BDF with Newton and the dense direct solver, at `(t0, y0)`, tolerances `rtol` and
    /// `atol`, the model's callbacks and Jacobian, `n_roots` downward root functions.
    fn new<const N: usize>(
        model: &Model<N>,
        y0: &SVector<f64, N>,
        rtol: f64,
        atol: &SVector<f64, N>,
        n_roots: usize,
    ) -> Result<Self, String>
    where
        Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
    {
        let mut me = Self {
            ctx: ptr::null_mut(),
            mem: ptr::null_mut(),
            y: ptr::null_mut(),
            dky: ptr::null_mut(),
            atol: ptr::null_mut(),
            a: ptr::null_mut(),
            ls: ptr::null_mut(),
        };
        let n = N as sun::sunindextype;
        // SAFETY: plain SUNDIALS set-up calls on objects created here and checked for null;
        // the user data is `model`, which the caller keeps alive (and unmoved) for as long
        // as `me` lives.
        unsafe {
            check(
                sun::SUNContext_Create(sun::comm_no_mpi(), &mut me.ctx),
                "SUNContext_Create",
            )?;
            me.y = sun::N_VNew_Serial(n, me.ctx);
            me.dky = sun::N_VNew_Serial(n, me.ctx);
            me.atol = sun::N_VNew_Serial(n, me.ctx);
            if me.y.is_null() || me.dky.is_null() || me.atol.is_null() {
                return Err("N_VNew_Serial failed".into());
            }
            // The fused vector kernels (one loop for a linear combination, instead of one
            // N_VScale and N_VLinearSum call per term): CVODE clones its vectors from `y`.
            for v in [me.y, me.dky] {
                check(
                    sun::N_VEnableFusedOps_Serial(v, 1),
                    "N_VEnableFusedOps_Serial",
                )?;
            }
            write(me.y, y0);
            write(me.atol, atol);
            me.mem = sun::CVodeCreate(sun::CV_BDF, me.ctx);
            if me.mem.is_null() {
                return Err("CVodeCreate failed".into());
            }
            check(
                sun::CVodeInit(me.mem, Some(rhs_cb::<N>), 0.0, me.y),
                "CVodeInit",
            )?;
            check(
                sun::CVodeSetUserData(me.mem, model as *const Model<N> as *mut c_void),
                "CVodeSetUserData",
            )?;
            check(
                sun::CVodeSVtolerances(me.mem, rtol, me.atol),
                "CVodeSVtolerances",
            )?;
            me.a = sun::SUNDenseMatrix(n, n, me.ctx);
            if me.a.is_null() {
                return Err("SUNDenseMatrix failed".into());
            }
            me.ls = sun::SUNLinSol_Dense(me.y, me.a, me.ctx);
            if me.ls.is_null() {
                return Err("SUNLinSol_Dense failed".into());
            }
            check(
                sun::CVodeSetLinearSolver(me.mem, me.ls, me.a),
                "CVodeSetLinearSolver",
            )?;
            check(
                sun::CVodeSetJacFn(me.mem, Some(jac_cb::<N>)),
                "CVodeSetJacFn",
            )?;
            check(
                sun::CVodeSetMaxNumSteps(me.mem, 10_000_000 as c_long),
                "CVodeSetMaxNumSteps",
            )?;
            check(
                sun::CVodeRootInit(me.mem, n_roots as c_int, Some(root_cb::<N>)),
                "CVodeRootInit",
            )?;
            let mut dirs: Vec<c_int> = vec![-1; n_roots];
            check(
                sun::CVodeSetRootDirection(me.mem, dirs.as_mut_ptr()),
                "CVodeSetRootDirection",
            )?;
        }
        Ok(me)
    }

    fn set_stop_time(&mut self, t: f64) -> Result<(), String> {
        // SAFETY: `mem` is a live CVODE memory.
        check(
            unsafe { sun::CVodeSetStopTime(self.mem, t) },
            "CVodeSetStopTime",
        )
    }

    /// One step (`CV_ONE_STEP`): the flag and the time returned (the step's end, a root or the
    /// stop time); the state there is in `self.y`.
    fn one_step(&mut self, t_out: f64) -> Result<(c_int, f64), String> {
        let mut t_ret = 0.0;
        // SAFETY: `mem` is live, `y` is a vector of its size.
        let flag = unsafe { sun::CVode(self.mem, t_out, self.y, &mut t_ret, sun::CV_ONE_STEP) };
        if flag < 0 {
            return Err(format!("CVode failed with flag {flag} near t = {t_ret}"));
        }
        Ok((flag, t_ret))
    }

    /// The `k`-th derivative of the last step's interpolant at `t`.
    fn dky<const N: usize>(&self, t: f64, k: c_int) -> Result<SVector<f64, N>, String> {
        // SAFETY: `mem` is live; `dky` is a serial vector of length N.
        unsafe {
            check(sun::CVodeGetDky(self.mem, t, k, self.dky), "CVodeGetDky")?;
            Ok(read::<N>(self.dky))
        }
    }

    fn y<const N: usize>(&self) -> SVector<f64, N> {
        // SAFETY: `y` is a serial vector of length N.
        unsafe { read::<N>(self.y) }
    }

    /// The first root function that fired in the last `CV_ROOT_RETURN`.
    fn root_index(&self, n_roots: usize) -> Result<usize, String> {
        let mut found: Vec<c_int> = vec![0; n_roots];
        // SAFETY: `found` has room for the `n_roots` registered root functions.
        check(
            unsafe { sun::CVodeGetRootInfo(self.mem, found.as_mut_ptr()) },
            "CVodeGetRootInfo",
        )?;
        found
            .iter()
            .position(|&f| f != 0)
            .ok_or_else(|| "CV_ROOT_RETURN without a root".to_owned())
    }

    /// Restarts at `(t, y)`: order 1, a new first step.
    fn reinit<const N: usize>(&mut self, t: f64, y: &SVector<f64, N>) -> Result<(), String> {
        // SAFETY: `mem` is live, `y` is a vector of its size.
        unsafe {
            write(self.y, y);
            check(sun::CVodeReInit(self.mem, t, self.y), "CVodeReInit")
        }
    }

    /// (steps, rejected) since the last (re)initialisation.
    fn counts(&self) -> (u64, u64) {
        let (mut steps, mut etf, mut ncf): (c_long, c_long, c_long) = (0, 0, 0);
        // SAFETY: `mem` is live; the outputs are plain integers.
        unsafe {
            sun::CVodeGetNumSteps(self.mem, &mut steps);
            sun::CVodeGetNumErrTestFails(self.mem, &mut etf);
            sun::CVodeGetNumNonlinSolvConvFails(self.mem, &mut ncf);
        }
        (steps as u64, (etf + ncf) as u64)
    }
}

/// One run of `params` at `rtol`.
pub fn solve(params: &Params, rtol: f64, breakpoints: Breakpoints) -> Result<Outcome, String> {
    let drive = Drive::from_params(params);
    if drive.pilot.is_some() {
        solve_sized::<7>(&drive, params, rtol, breakpoints)
    } else {
        solve_sized::<4>(&drive, params, rtol, breakpoints)
    }
}

fn solve_sized<const N: usize>(
    drive: &Drive,
    params: &Params,
    rtol: f64,
    breakpoints: Breakpoints,
) -> Result<Outcome, String>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    let started = Instant::now();
    let t_end = params.run.t_end_s;
    let tol = params.run.sample_interval_s * 1e-6;
    let (mode0, y_full) = drive.initial();
    // Declared before `cv`, so it outlives the CVODE memory that points at it.
    let model = Model::<N>::new(drive, mode0);
    let mut y: SVector<f64, N> = shrink(&y_full);
    model.resolve_at_instant(0.0, &mut y)?;
    let n_roots = root_count(drive);
    let mut cv = Cvode::new(&model, &y, rtol, &model.atol(rtol), n_roots)?;
    let mut rec = Recorder::new(
        drive,
        params.run.sample_interval_s,
        t_end,
        model.mode(),
        &pad(&y),
    );
    let (mut steps, mut rejected, mut restarts) = (0u64, 0u64, 0u64);
    let mut stop = breakpoints.next_stop(&model, 0.0, t_end);
    cv.set_stop_time(stop)?;
    let mut t_prev = 0.0;
    loop {
        let (flag, t_ret) = cv.one_step(t_end)?;
        let mode = model.mode();
        let clamp = |t: f64| t.clamp(t_prev, t_ret);
        rec.sample_to(&model.drive, mode, t_ret, |t| {
            Ok(pad(&cv.dky::<N>(clamp(t), 0)?))
        })?;
        rec.peak_on_step(
            t_prev,
            t_ret,
            |t| Ok(cv.dky::<N>(clamp(t), 0)?[P1]),
            |t| Ok(cv.dky::<N>(clamp(t), 1)?[P1]),
        )?;
        match flag {
            sun::CV_ROOT_RETURN => {
                let i = cv.root_index(n_roots)?;
                let mut y = cv.y::<N>();
                model.switch(i, t_ret, &mut y)?;
                let (s, r) = cv.counts();
                (steps, rejected) = (steps + s, rejected + r);
                cv.reinit(t_ret, &y)?;
                cv.set_stop_time(stop)?;
                restarts += 1;
                rec.restarted();
            }
            sun::CV_TSTOP_RETURN => {
                if t_ret >= t_end - tol {
                    break;
                }
                if breakpoints == Breakpoints::Restart {
                    let y = cv.y::<N>();
                    let (s, r) = cv.counts();
                    (steps, rejected) = (steps + s, rejected + r);
                    cv.reinit(t_ret, &y)?;
                    restarts += 1;
                    rec.restarted();
                }
                stop = breakpoints.next_stop(&model, t_ret, t_end);
                cv.set_stop_time(stop)?;
            }
            _ => {}
        }
        t_prev = t_ret;
    }
    let complete = rec.finish(t_end);
    let (s, r) = cv.counts();
    drop(cv);
    let wall_s = started.elapsed().as_secs_f64();
    if !complete {
        return Err(format!("CVODE: the trace ends short of {t_end} s"));
    }
    let mut out = Outcome::from_recorder(rec, drive, wall_s);
    out.steps = steps + s;
    out.rejected = rejected + r;
    out.rhs_evals = model.rhs_evals();
    out.jac_evals = model.jac_evals();
    out.events = model.events();
    out.restarts = restarts;
    Ok(out)
}
