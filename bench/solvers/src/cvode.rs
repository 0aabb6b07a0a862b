//! SUNDIALS CVODE (BDF, Newton iteration, dense or band direct linear solver) on hydrodrive's
//! compiled systems (the drive, a circuit of elements), through the `sundials-sys` bindings of
//! the system's SUNDIALS 6.4.
//!
//! - right-hand side and Jacobian: the system's own (`CVodeSetJacFn`, no difference quotients
//!   of CVODE's; a circuit's grouped differences, handed CVODE's `f(t, y)`), into CVODE's dense
//!   matrix, or for a circuit (`--solver cvode-band`) its band matrix of the circuit's
//!   bandwidths (`OdeSystem::bandwidth`) with the band LU; a circuit's padding is left out
//!   (CVODE sees its own `dimension()` states);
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

use crate::model::{Breakpoints, Model, System};
use crate::record::{Outcome, Recorder};
use nalgebra::SVector;
use std::ffi::{c_int, c_long, c_void};
use std::ptr;
use std::time::Instant;
use sundials_sys as sun;

/// CVODE's linear solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Linear {
    /// Dense matrix and LU.
    Dense,
    /// Band matrix of the system's bandwidths and the band LU.
    Band,
}

/// Reads a serial N_Vector of `model.dim()` values as the padded state.
///
/// # Safety
/// `v` must be a valid serial N_Vector of length `model.dim()`.
unsafe fn read<S: System<N>, const N: usize>(
    model: &Model<S, N>,
    v: sun::N_Vector,
) -> SVector<f64, N> {
    // SAFETY: by the caller's contract the data pointer holds dim() contiguous reals.
    let data = unsafe { std::slice::from_raw_parts(sun::N_VGetArrayPointer(v), model.dim()) };
    model.pad(data)
}

/// Writes the first `n` values of `x` into a serial N_Vector.
///
/// # Safety
/// `v` must be a valid serial N_Vector of length `n`, not aliased during the call.
unsafe fn write<const N: usize>(v: sun::N_Vector, x: &SVector<f64, N>, n: usize) {
    // SAFETY: by the caller's contract the data pointer holds n contiguous, unaliased reals.
    let data = unsafe { std::slice::from_raw_parts_mut(sun::N_VGetArrayPointer(v), n) };
    data.copy_from_slice(&x.as_slice()[..n]);
}

/// The model registered as CVODE's user data.
///
/// # Safety
/// `user_data` must be the `Model<S, N>` registered with CVodeSetUserData, alive.
unsafe fn model_of<'a, S: System<N>, const N: usize>(user_data: *mut c_void) -> &'a Model<S, N> {
    // SAFETY: by the caller's contract.
    unsafe { &*(user_data as *const Model<S, N>) }
}

/// CVODE's right-hand side callback: `ydot = f(mode, t, y)`.
unsafe extern "C" fn rhs_cb<S: System<N>, const N: usize>(
    t: sun::realtype,
    y: sun::N_Vector,
    ydot: sun::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: `user_data` is the `Model<S, N>` registered with CVodeSetUserData, which outlives
    // the CVODE memory (see `Cvode`); CVODE passes serial vectors of length dim().
    let model = unsafe { model_of::<S, N>(user_data) };
    let f = model.rhs(t, &unsafe { read(model, y) });
    if !f.iter().all(|v| v.is_finite()) {
        return 1; // recoverable: CVODE retries with a smaller step
    }
    // SAFETY: as above; `ydot` is CVODE's output vector for this call.
    unsafe { write(ydot, &f, model.dim()) };
    0
}

/// CVODE's Jacobian callback for the dense solver: the system's ∂f/∂y into the dense
/// SUNMatrix `jac`.
unsafe extern "C" fn jac_dense_cb<S: System<N>, const N: usize>(
    t: sun::realtype,
    y: sun::N_Vector,
    fy: sun::N_Vector,
    jac: sun::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sun::N_Vector,
    _tmp2: sun::N_Vector,
    _tmp3: sun::N_Vector,
) -> c_int {
    // SAFETY: as in `rhs_cb`; `fy` is f(t, y), a vector of the same length.
    let model = unsafe { model_of::<S, N>(user_data) };
    let f = unsafe { read(model, fy) };
    let n = model.dim();
    // SAFETY: `jac` is the n × n dense matrix given to CVodeSetLinearSolver: its data is
    // column-major with leading dimension n (SUNDenseMatrix_LData = n·n).
    let data = unsafe { std::slice::from_raw_parts_mut(sun::SUNDenseMatrix_Data(jac), n * n) };
    model.jacobian_with(t, &unsafe { read(model, y) }, Some(&f), |j| {
        for c in 0..n {
            data[c * n..(c + 1) * n].copy_from_slice(&j.column(c).as_slice()[..n]);
        }
    });
    0
}

/// CVODE's Jacobian callback for the band solver: the system's ∂f/∂y within its band into the
/// band SUNMatrix `jac` (entries outside the band are zero by the system's structure).
unsafe extern "C" fn jac_band_cb<S: System<N>, const N: usize>(
    t: sun::realtype,
    y: sun::N_Vector,
    fy: sun::N_Vector,
    jac: sun::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sun::N_Vector,
    _tmp2: sun::N_Vector,
    _tmp3: sun::N_Vector,
) -> c_int {
    // SAFETY: as in `jac_dense_cb`.
    let model = unsafe { model_of::<S, N>(user_data) };
    let f = unsafe { read(model, fy) };
    let n = model.dim();
    let (lower, upper) = model.sys.bandwidth();
    model.jacobian_with(t, &unsafe { read(model, y) }, Some(&f), |j| {
        for c in 0..n {
            // SAFETY: `jac` is the band matrix of upper bandwidth `upper` and lower `lower`
            // given to CVodeSetLinearSolver; SUNBandMatrix_Column points at its diagonal entry
            // of column c, and entry (r, c) for c − upper <= r <= c + lower is at offset r − c
            // from it.
            unsafe {
                let col = sun::SUNBandMatrix_Column(jac, c as sun::sunindextype);
                for r in c.saturating_sub(upper)..(c + lower + 1).min(n) {
                    *col.offset(r as isize - c as isize) = j[(r, c)];
                }
            }
        }
    });
    0
}

/// CVODE's root callback: the mode's event functions, padded with 1.
unsafe extern "C" fn root_cb<S: System<N>, const N: usize>(
    t: sun::realtype,
    y: sun::N_Vector,
    gout: *mut sun::realtype,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: as in `rhs_cb`.
    let model = unsafe { model_of::<S, N>(user_data) };
    let n_roots = model.root_count();
    // SAFETY: `gout` has room for the `n_roots` functions registered with CVodeRootInit.
    let out = unsafe { std::slice::from_raw_parts_mut(gout, n_roots) };
    model.root_functions(t, &unsafe { read(model, y) }, out);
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
    /// The vectors' length.
    n: usize,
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
    /// CVODE BDF with Newton and a direct solver (`linear`), at `(t0, y0)`, tolerances `rtol`
    /// and `atol`, the model's callbacks and Jacobian, `n_roots` downward root functions.
    fn new<S: System<N>, const N: usize>(
        model: &Model<S, N>,
        y0: &SVector<f64, N>,
        rtol: f64,
        atol: &[f64],
        n_roots: usize,
        linear: Linear,
    ) -> Result<Self, String> {
        let mut me = Self {
            ctx: ptr::null_mut(),
            mem: ptr::null_mut(),
            y: ptr::null_mut(),
            dky: ptr::null_mut(),
            atol: ptr::null_mut(),
            a: ptr::null_mut(),
            ls: ptr::null_mut(),
            n: model.dim(),
        };
        let n = model.dim() as sun::sunindextype;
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
            write(me.y, y0, me.n);
            std::slice::from_raw_parts_mut(sun::N_VGetArrayPointer(me.atol), me.n)
                .copy_from_slice(atol);
            me.mem = sun::CVodeCreate(sun::CV_BDF, me.ctx);
            if me.mem.is_null() {
                return Err("CVodeCreate failed".into());
            }
            check(
                sun::CVodeInit(me.mem, Some(rhs_cb::<S, N>), 0.0, me.y),
                "CVodeInit",
            )?;
            check(
                sun::CVodeSetUserData(me.mem, model as *const Model<S, N> as *mut c_void),
                "CVodeSetUserData",
            )?;
            check(
                sun::CVodeSVtolerances(me.mem, rtol, me.atol),
                "CVodeSVtolerances",
            )?;
            let jac: sun::CVLsJacFn = match linear {
                Linear::Dense => {
                    me.a = sun::SUNDenseMatrix(n, n, me.ctx);
                    if me.a.is_null() {
                        return Err("SUNDenseMatrix failed".into());
                    }
                    me.ls = sun::SUNLinSol_Dense(me.y, me.a, me.ctx);
                    Some(jac_dense_cb::<S, N>)
                }
                Linear::Band => {
                    let (lower, upper) = model.sys.bandwidth();
                    me.a = sun::SUNBandMatrix(
                        n,
                        upper as sun::sunindextype,
                        lower as sun::sunindextype,
                        me.ctx,
                    );
                    if me.a.is_null() {
                        return Err("SUNBandMatrix failed".into());
                    }
                    me.ls = sun::SUNLinSol_Band(me.y, me.a, me.ctx);
                    Some(jac_band_cb::<S, N>)
                }
            };
            if me.ls.is_null() {
                return Err("SUNLinSol_Dense/Band failed".into());
            }
            check(
                sun::CVodeSetLinearSolver(me.mem, me.ls, me.a),
                "CVodeSetLinearSolver",
            )?;
            check(sun::CVodeSetJacFn(me.mem, jac), "CVodeSetJacFn")?;
            check(
                sun::CVodeSetMaxNumSteps(me.mem, 10_000_000 as c_long),
                "CVodeSetMaxNumSteps",
            )?;
            check(
                sun::CVodeRootInit(me.mem, n_roots as c_int, Some(root_cb::<S, N>)),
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

    /// The `k`-th derivative of the last step's interpolant at `t`, as the padded state.
    fn dky<S: System<N>, const N: usize>(
        &self,
        model: &Model<S, N>,
        t: f64,
        k: c_int,
    ) -> Result<SVector<f64, N>, String> {
        // SAFETY: `mem` is live; `dky` is a serial vector of length dim().
        unsafe {
            check(sun::CVodeGetDky(self.mem, t, k, self.dky), "CVodeGetDky")?;
            Ok(read(model, self.dky))
        }
    }

    /// Component `i` of the `k`-th derivative of the last step's interpolant at `t`.
    fn dky_at(&self, t: f64, k: c_int, i: usize) -> Result<f64, String> {
        // SAFETY: `mem` is live; `dky` is a serial vector of length `self.n` > i.
        unsafe {
            check(sun::CVodeGetDky(self.mem, t, k, self.dky), "CVodeGetDky")?;
            Ok(std::slice::from_raw_parts(sun::N_VGetArrayPointer(self.dky), self.n)[i])
        }
    }

    /// Component `i` of the state CVODE returned.
    fn y_at(&self, i: usize) -> f64 {
        // SAFETY: `y` is a serial vector of length `self.n` > i.
        unsafe { std::slice::from_raw_parts(sun::N_VGetArrayPointer(self.y), self.n)[i] }
    }

    fn y<S: System<N>, const N: usize>(&self, model: &Model<S, N>) -> SVector<f64, N> {
        // SAFETY: `y` is a serial vector of length dim().
        unsafe { read(model, self.y) }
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
            write(self.y, y, self.n);
            check(sun::CVodeReInit(self.mem, t, self.y), "CVodeReInit")
        }
    }

    /// What CVODE counted since the last (re)initialisation.
    fn counts(&self) -> Counts {
        let (mut steps, mut etf, mut ncf, mut setups, mut nni): (
            c_long,
            c_long,
            c_long,
            c_long,
            c_long,
        ) = (0, 0, 0, 0, 0);
        // SAFETY: `mem` is live; the outputs are plain integers.
        unsafe {
            sun::CVodeGetNumSteps(self.mem, &mut steps);
            sun::CVodeGetNumErrTestFails(self.mem, &mut etf);
            sun::CVodeGetNumNonlinSolvConvFails(self.mem, &mut ncf);
            sun::CVodeGetNumLinSolvSetups(self.mem, &mut setups);
            sun::CVodeGetNumNonlinSolvIters(self.mem, &mut nni);
        }
        Counts {
            steps: steps as u64,
            rejected: (etf + ncf) as u64,
            lu: setups as u64,
            newton_iters: nni as u64,
        }
    }
}

/// CVODE's counts (they start again at each `CVodeReInit`: a run adds them up).
#[derive(Clone, Copy, Default)]
struct Counts {
    steps: u64,
    rejected: u64,
    lu: u64,
    newton_iters: u64,
}

impl std::ops::AddAssign for Counts {
    fn add_assign(&mut self, o: Self) {
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.lu += o.lu;
        self.newton_iters += o.newton_iters;
    }
}

/// One run of `sys` over `run` at `rtol`; the wall time from here.
pub fn solve<S: System<N>, const N: usize>(
    sys: &S,
    run: crate::RunSpec,
    rtol: f64,
    breakpoints: Breakpoints,
    linear: Linear,
) -> Result<Outcome, String> {
    let started = Instant::now();
    let t_end = run.t_end_s;
    let tol = run.sample_interval_s * 1e-6;
    let (mode0, mut y) = sys.start();
    // Declared before `cv`, so it outlives the CVODE memory that points at it.
    let model = Model::<S, N>::new(sys, mode0);
    model.resolve_at_instant(0.0, &mut y)?;
    let n_roots = sys.root_count();
    let mut cv = Cvode::new(&model, &y, rtol, &model.atol(rtol), n_roots, linear)?;
    let mut rec = Recorder::new(sys, run.sample_interval_s, t_end, model.mode(), &y);
    let ps = rec.peak_state();
    let mut counts = Counts::default();
    let mut restarts = 0u64;
    let mut stop = breakpoints.next_stop(&model, 0.0, t_end);
    cv.set_stop_time(stop)?;
    let mut t_prev = 0.0;
    loop {
        let (flag, t_ret) = cv.one_step(t_end)?;
        let mode = model.mode();
        let clamp = |t: f64| t.clamp(t_prev, t_ret);
        rec.sample_to(&model.sys, mode, t_ret, |t| cv.dky(&model, clamp(t), 0))?;
        // At the step's end the value is CVODE's returned state, no interpolation.
        let end = cv.y_at(ps);
        rec.peak_on_step(
            t_prev,
            t_ret,
            |t| {
                if t.to_bits() == t_ret.to_bits() {
                    Ok(end)
                } else {
                    cv.dky_at(clamp(t), 0, ps)
                }
            },
            |t| cv.dky_at(clamp(t), 1, ps),
        )?;
        match flag {
            sun::CV_ROOT_RETURN => {
                let i = cv.root_index(n_roots)?;
                let mut y = cv.y(&model);
                model.switch(i, t_ret, &mut y)?;
                counts += cv.counts();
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
                    let y = cv.y(&model);
                    counts += cv.counts();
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
    counts += cv.counts();
    drop(cv);
    let wall_s = started.elapsed().as_secs_f64();
    if !complete {
        return Err(format!("CVODE: the trace ends short of {t_end} s"));
    }
    let mut out = rec.outcome(sys, wall_s);
    out.steps = counts.steps;
    out.rejected = counts.rejected;
    out.lu = counts.lu;
    out.newton_iters = counts.newton_iters;
    out.rhs_evals = model.rhs_evals();
    out.jac_evals = model.jac_evals();
    out.events = model.events();
    out.restarts = restarts;
    Ok(out)
}
