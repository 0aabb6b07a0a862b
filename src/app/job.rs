//! The explorer's background work (sweeps, sensitivity tables, fits), with a counter of the runs
//! done and a cancel flag. The UI polls it and never waits on it.
//!
//! The work is written once for both targets, as a function of [`Runs`]: every run it makes
//! (one solve of the model) goes through [`Runs::get`], under a key that names it.
//!
//! - On the desktop the work runs on its own thread, and [`Runs`] only makes each run. Its
//!   parallel parts (a sweep's runs, a sensitivity table's) run on a rayon pool of the jobs'
//!   own ([`jobs_pool`]), whose threads the OS schedules after the window's: the plots draw on
//!   rayon's global pool, so a job neither queues ahead of a frame's drawing nor takes the
//!   cores from it while the window wants them.
//! - In a browser (wasm32) there are no threads, so the work is spread over tasks between the
//!   page's frames ([`pump`]): each task makes one *pass* of each job, the work replayed from
//!   its start, the runs made in earlier passes answered from [`Runs`]' memory and new ones made
//!   until the task's slice ([`SLICE_S`], shared by the jobs, [`start_slice`]) is spent (at
//!   least one new run, or one step of a run made in steps, per task). Once it is spent, every
//!   later run of the pass is refused (`None`), the work falls through to an outcome that is
//!   thrown away, and the next task goes on. The first pass that needed no refused run is the
//!   result. This holds because the work is deterministic: the same runs are asked for in the
//!   same order each pass. A task holds the page for its slice or one run (one step of a fit's
//!   run), whichever is longer; the replayed steps (the fit's linear algebra, the table's
//!   bookkeeping) cost microseconds beside a run.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How long a browser's task of passes may go on making new runs [s]: short beside a 60 Hz
/// frame, which the page's drawing needs most of.
pub const SLICE_S: f64 = 0.005;

/// A slice of time for new runs (a browser's task of passes, [`pump`]), shared by the jobs in
/// it: when it ends, and the new runs made in it so far (`None` before the first).
type Slice = Arc<Mutex<Option<(super::clock::Instant, usize)>>>;

thread_local! {
    /// The UI thread's slice; a job's [`Runs`] keep the one of the thread that made them (its
    /// work may run on others: rayon's, in tests).
    static SLICE: Slice = Arc::new(Mutex::new(None));
}

/// Starts a slice: the jobs' passes made until the next may make new runs for `slice` (and
/// always one). The browser's pump calls it before each task.
pub fn start_slice(slice: Duration) {
    SLICE.with(|f| {
        *f.lock().unwrap_or_else(|e| e.into_inner()) =
            Some((super::clock::Instant::now() + slice, 0))
    });
}

/// Whether `slice` allows a new run, counting it if so.
fn slice_allows_a_run(slice: &Slice) -> bool {
    let mut f = slice.lock().unwrap_or_else(|e| e.into_inner());
    let (deadline, made) = f.unwrap_or_else(|| (super::clock::Instant::now(), 0));
    let allowed = made == 0 || super::clock::Instant::now() < deadline;
    if allowed {
        *f = Some((deadline, made + 1));
    }
    allowed
}

/// Why a job gave no result: its thread panicked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JobFailed;

/// The runs a job makes, each through [`Runs::get`]: made at once on the desktop; in a browser
/// remembered across passes and made within the pass's slice.
pub struct Runs<V> {
    /// In a browser: the runs made so far, by key, and the pass's budget.
    sliced: Option<Mutex<Sliced<V>>>,
}

/// A browser's memory of runs, and whether the current pass had one refused.
struct Sliced<V> {
    made: HashMap<String, V>,
    /// Runs begun and not finished ([`Runs::get_in_steps`]), by key.
    begun: HashMap<String, Box<dyn std::any::Any + Send>>,
    /// The slice the passes are made in.
    slice: Slice,
    /// A run of this pass was refused: the pass's outcome is to be thrown away.
    refused: bool,
}

impl<V: Clone> Runs<V> {
    /// Runs that are made at once (a thread's).
    pub fn at_once() -> Self {
        Self { sliced: None }
    }

    /// Runs remembered across passes, each task's new ones within its slice.
    #[cfg(any(test, target_arch = "wasm32"))]
    pub fn sliced() -> Self {
        Self {
            sliced: Some(Mutex::new(Sliced {
                made: HashMap::new(),
                begun: HashMap::new(),
                slice: SLICE.with(Arc::clone),
                refused: false,
            })),
        }
    }

    /// The run named by `key` (where runs are remembered): from memory, or made by `make` while
    /// the slice lasts (and always the slice's first new run); `None` once it is spent.
    pub fn get(&self, key: impl FnOnce() -> String, make: impl FnOnce() -> V) -> Option<V> {
        // A run of one step: its outcome comes at its beginning.
        self.get_in_steps(key, || Err(make()), |_: &mut ()| None)
    }

    /// [`Runs::get`] for a run made in steps: `begin` starts it (or gives its outcome at once,
    /// `Err`), `step` takes it on a little and gives its outcome once it is done. In a browser a
    /// run may be left between two steps when the slice is spent and taken on in the
    /// next task's pass, so that one long run does not hold the page; it is `None` meanwhile.
    pub fn get_in_steps<S: Send + 'static>(
        &self,
        key: impl FnOnce() -> String,
        begin: impl FnOnce() -> Result<S, V>,
        mut step: impl FnMut(&mut S) -> Option<V>,
    ) -> Option<V> {
        let Some(sliced) = &self.sliced else {
            let mut run = match begin() {
                Ok(run) => run,
                Err(v) => return Some(v),
            };
            loop {
                if let Some(v) = step(&mut run) {
                    return Some(v);
                }
            }
        };
        let key = key();
        let (begun, slice) = {
            let mut s = sliced.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(v) = s.made.get(&key) {
                return Some(v.clone());
            }
            if s.refused || !slice_allows_a_run(&s.slice) {
                s.refused = true;
                return None;
            }
            (s.begun.remove(&key), s.slice.clone())
        };
        let mut run = match begun.and_then(|b| b.downcast::<S>().ok()) {
            Some(run) => *run,
            None => match begin() {
                Ok(run) => run,
                Err(v) => return Some(self.remember(key, v)),
            },
        };
        loop {
            if let Some(v) = step(&mut run) {
                return Some(self.remember(key, v));
            }
            let spent = slice
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .is_none_or(|(deadline, _)| super::clock::Instant::now() >= deadline);
            if spent {
                let mut s = sliced.lock().unwrap_or_else(|e| e.into_inner());
                s.begun.insert(key, Box::new(run));
                s.refused = true;
                return None;
            }
        }
    }

    /// Keeps `v` as the run `key`'s outcome, and gives it back.
    fn remember(&self, key: String, v: V) -> V {
        if let Some(sliced) = &self.sliced {
            sliced
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .made
                .insert(key, v.clone());
        }
        v
    }

    /// Starts a pass.
    #[cfg(any(test, target_arch = "wasm32"))]
    fn start_pass(&self) {
        if let Some(sliced) = &self.sliced {
            sliced.lock().unwrap_or_else(|e| e.into_inner()).refused = false;
        }
    }

    /// Whether the pass just made had a run refused (its outcome does not count).
    #[cfg(any(test, target_arch = "wasm32"))]
    fn refused(&self) -> bool {
        self.sliced
            .as_ref()
            .is_some_and(|s| s.lock().unwrap_or_else(|e| e.into_inner()).refused)
    }

    /// How many runs are remembered.
    #[cfg(any(test, target_arch = "wasm32"))]
    pub fn remembered(&self) -> usize {
        self.sliced.as_ref().map_or(0, |s| {
            s.lock().unwrap_or_else(|e| e.into_inner()).made.len()
        })
    }
}

#[cfg(any(test, target_arch = "wasm32"))]
/// One pass of a job's work over its runs, with the counter and the cancel flag; `None` if a run
/// was refused.
pub(crate) fn pass<T, V: Clone>(
    work: &impl Fn(&Runs<V>, &AtomicUsize, &AtomicBool) -> T,
    runs: &Runs<V>,
    done: &AtomicUsize,
    cancel: &AtomicBool,
) -> Option<T> {
    runs.start_pass();
    done.store(0, std::sync::atomic::Ordering::Relaxed);
    let out = work(runs, done, cancel);
    (!runs.refused()).then_some(out)
}

/// A job's runs of `items`, the `i`-th made by `make` under the key `i`: in parallel on the
/// desktop, in order in a browser; each counted in `done` once made. The runs a browser's pass
/// did not make (its slice spent) are left out, and the pass is thrown away.
pub fn each_run<T: Sync, V: Clone + Send>(
    runs: &Runs<V>,
    done: &AtomicUsize,
    items: &[T],
    make: impl Fn(&T) -> V + Sync,
) -> Vec<V> {
    #[cfg(not(target_arch = "wasm32"))]
    use rayon::prelude::*;
    #[cfg(not(target_arch = "wasm32"))]
    let each = items.par_iter().enumerate();
    #[cfg(target_arch = "wasm32")]
    let each = items.iter().enumerate();
    let made: Vec<Option<V>> = each
        .map(|(i, item)| {
            let v = runs.get(|| i.to_string(), || make(item));
            if v.is_some() {
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            v
        })
        .collect();
    made.into_iter().flatten().collect()
}

/// A job kept with the number of runs it makes, as a view holds one.
pub type Tracked<T> = Option<(Job<T>, usize)>;

/// Looks at the job in `slot`: `Err((done, total))` while it runs; once it has ended, it is
/// taken out and its result given (`Ok`); `None` without a job.
pub fn poll<T: Send + 'static>(
    slot: &mut Tracked<T>,
) -> Option<Result<Result<T, JobFailed>, (usize, usize)>> {
    let (job, total) = slot.as_ref()?;
    if !job.finished() {
        let done = job.done.load(std::sync::atomic::Ordering::Relaxed);
        return Some(Err((done, *total)));
    }
    slot.take().map(|(job, _)| Ok(job.join()))
}

/// Work started by [`Job::spawn`], with its counter and cancel flag.
pub struct Job<T> {
    #[cfg(not(target_arch = "wasm32"))]
    handle: std::thread::JoinHandle<T>,
    /// The passes still to make and the result, shared with the page's pump ([`pump`]).
    #[cfg(target_arch = "wasm32")]
    inner: std::rc::Rc<Passes<T>>,
    /// Runs done so far, as the work counts them.
    pub done: Arc<AtomicUsize>,
    /// Set to ask the work to stop between runs.
    pub cancel: Arc<AtomicBool>,
}

/// Lowers the calling thread's priority, so that a frame's drawing takes the cores first and a
/// job has what is left: on Linux to `SCHED_IDLE` (a thread run only when no other wants the
/// core, and put aside at once when one does; nice 19 alone left a frame 1.4 times as long
/// while a sweep ran: bench/README.md), elsewhere, or if that is refused, to the least niceness
/// of its policy. Where neither can be had, the pool alone keeps the jobs off the drawing's
/// queue.
#[cfg(not(target_arch = "wasm32"))]
fn lower_this_threads_priority() {
    use thread_priority::{ThreadPriority, set_current_thread_priority};
    #[cfg(target_os = "linux")]
    {
        use thread_priority::{
            NormalThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy,
            thread_native_id,
        };
        let idle = ThreadSchedulePolicy::Normal(NormalThreadSchedulePolicy::Idle);
        if set_thread_priority_and_policy(thread_native_id(), ThreadPriority::Min, idle).is_ok() {
            return;
        }
    }
    let _ = set_current_thread_priority(ThreadPriority::Min);
}

/// The jobs' rayon pool: as many threads as cores, each at the jobs' lower priority and giving
/// way to the window's frames ([`Drawing`]). Made on first use; if it cannot be made, jobs share
/// rayon's global pool as before.
#[cfg(not(target_arch = "wasm32"))]
pub fn jobs_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: std::sync::OnceLock<Option<rayon::ThreadPool>> = std::sync::OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("hydrodrive-job-{i}"))
            .start_handler(|_| become_a_jobs_thread())
            .build()
            .ok()
    })
    .as_ref()
}

/// Makes the calling thread one of the jobs': the least priority, and every step of its runs
/// waiting while a frame is drawn.
#[cfg(not(target_arch = "wasm32"))]
fn become_a_jobs_thread() {
    lower_this_threads_priority();
    hydrodrive_core::solver::set_give_way(Some(Drawing::wait_for_the_frame));
}

/// The window's hold on the machine while it makes a frame: from [`Drawing::begin`] until the
/// value is dropped, the jobs' runs wait at their next integrator step (a few microseconds).
///
/// The least priority alone leaves a frame a tenth or more longer while a job runs on the other
/// core, as long as it is with any other work there at that priority (bench/README.md): so the
/// jobs stop while the UI pass runs, and go on while the frame is rendered and between frames.
/// No run waits longer than [`Drawing::LONGEST_WAIT`] for one frame.
pub struct Drawing(());

/// Whether a frame is being drawn; its lock and condition wake the runs waiting on it.
#[cfg(not(target_arch = "wasm32"))]
static DRAWING_NOW: AtomicBool = AtomicBool::new(false);
#[cfg(not(target_arch = "wasm32"))]
static FRAME_ENDS: (Mutex<()>, std::sync::Condvar) = (Mutex::new(()), std::sync::Condvar::new());

impl Drawing {
    /// The longest a job's run waits for one frame, whatever the frame takes.
    pub const LONGEST_WAIT: Duration = Duration::from_millis(100);

    /// The frame begins: the jobs wait until the value is dropped.
    pub fn begin() -> Self {
        #[cfg(not(target_arch = "wasm32"))]
        DRAWING_NOW.store(true, std::sync::atomic::Ordering::Release);
        Self(())
    }

    /// Waits while a frame is drawn, at most [`Self::LONGEST_WAIT`]; at once if none is.
    #[cfg(not(target_arch = "wasm32"))]
    fn wait_for_the_frame() {
        if !DRAWING_NOW.load(std::sync::atomic::Ordering::Acquire) {
            return;
        }
        let lock = FRAME_ENDS.0.lock().unwrap_or_else(|e| e.into_inner());
        let _ = FRAME_ENDS
            .1
            .wait_timeout_while(lock, Self::LONGEST_WAIT, |_| {
                DRAWING_NOW.load(std::sync::atomic::Ordering::Acquire)
            });
    }
}

impl Drop for Drawing {
    fn drop(&mut self) {
        #[cfg(not(target_arch = "wasm32"))]
        {
            // Under the lock, so that a run about to wait sees the frame ended or is woken.
            let _lock = FRAME_ENDS.0.lock().unwrap_or_else(|e| e.into_inner());
            DRAWING_NOW.store(false, std::sync::atomic::Ordering::Release);
            FRAME_ENDS.1.notify_all();
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
impl<T: Send + 'static> Job<T> {
    /// Starts `work` on a thread of its own at the jobs' priority, its parallel parts on the
    /// jobs' pool ([`jobs_pool`]), its runs made at once.
    pub fn spawn<V: Clone + 'static>(
        work: impl Fn(&Runs<V>, &AtomicUsize, &AtomicBool) -> T + Send + 'static,
    ) -> Self {
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (d, c) = (done.clone(), cancel.clone());
        Self {
            handle: std::thread::spawn(move || {
                become_a_jobs_thread();
                let run = move || work(&Runs::at_once(), &d, &c);
                match jobs_pool() {
                    Some(pool) => pool.install(run),
                    None => run(),
                }
            }),
            done,
            cancel,
        }
    }

    /// Whether the work has ended (its result can be taken without waiting).
    pub fn finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// The work's result, waiting for it if it has not ended.
    pub fn join(self) -> Result<T, JobFailed> {
        self.handle.join().map_err(|_| JobFailed)
    }
}

/// A browser job's passes still to make, until one gives the result.
#[cfg(target_arch = "wasm32")]
struct Passes<T> {
    next: std::cell::RefCell<Option<Box<dyn FnMut() -> Option<T>>>>,
    result: std::cell::RefCell<Option<T>>,
}

#[cfg(target_arch = "wasm32")]
impl<T> pump::Pass for Passes<T> {
    fn pass(&self) -> bool {
        if self.result.borrow().is_some() {
            return true;
        }
        let mut next = self.next.borrow_mut();
        if let Some(pass) = next.as_mut()
            && let Some(out) = pass()
        {
            *next = None;
            *self.result.borrow_mut() = Some(out);
        }
        self.result.borrow().is_some()
    }
}

#[cfg(target_arch = "wasm32")]
impl<T: 'static> Job<T> {
    /// Readies `work` to be made in passes by the page's pump, between frames (see the
    /// module's notes and [`pump`]).
    pub fn spawn<V: Clone + 'static>(
        work: impl Fn(&Runs<V>, &AtomicUsize, &AtomicBool) -> T + 'static,
    ) -> Self {
        let runs = Runs::sliced();
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (d, c) = (done.clone(), cancel.clone());
        let inner = std::rc::Rc::new(Passes {
            next: std::cell::RefCell::new(Some(Box::new(move || pass(&work, &runs, &d, &c)))),
            result: std::cell::RefCell::new(None),
        });
        let weak: std::rc::Weak<dyn pump::Pass> = std::rc::Rc::downgrade(&inner) as _;
        pump::add(weak);
        Self {
            inner,
            done,
            cancel,
        }
    }

    /// Whether the work has ended (the pump makes its passes).
    pub fn finished(&self) -> bool {
        self.inner.result.borrow().is_some()
    }

    /// The work's result (its passes made here to its end if it has not ended).
    pub fn join(self) -> Result<T, JobFailed> {
        while !pump::Pass::pass(&*self.inner) {
            start_slice(Duration::from_secs_f64(SLICE_S));
        }
        self.inner.result.borrow_mut().take().ok_or(JobFailed)
    }
}

/// In a browser: the jobs' passes made in tasks of their own between the page's frames
/// (`setTimeout`), one pass of each job per task within one slice ([`SLICE_S`]), so that a
/// frame the page draws holds none of the jobs' work, and the window draws only as often as a
/// job's progress needs ([`repaint_while_running`]). A job dropped (cancelled, replaced) drops
/// out; the window is woken when one ends.
#[cfg(target_arch = "wasm32")]
pub mod pump {
    use super::{SLICE_S, start_slice};
    use std::cell::RefCell;
    use std::rc::Weak;
    use std::time::Duration;
    use wasm_bindgen::JsCast;

    /// A job the pump makes passes of.
    pub trait Pass {
        /// Makes its next pass; whether it has ended.
        fn pass(&self) -> bool;
    }

    thread_local! {
        /// The jobs not yet ended, and whether a task is scheduled.
        static JOBS: RefCell<(Vec<Weak<dyn Pass>>, bool)> = RefCell::new((Vec::new(), false));
        /// The window to wake when a job ends.
        static WAKE: RefCell<Option<eframe::egui::Context>> = const { RefCell::new(None) };
    }

    /// Names the window to wake when a job ends (the page's, once).
    pub fn wake(ctx: &eframe::egui::Context) {
        WAKE.with(|w| *w.borrow_mut() = Some(ctx.clone()));
    }

    /// Adds a job, scheduling a task if none is.
    pub fn add(job: Weak<dyn Pass>) {
        let schedule = JOBS.with(|j| {
            let mut j = j.borrow_mut();
            j.0.push(job);
            !std::mem::replace(&mut j.1, true)
        });
        if schedule {
            next_task();
        }
    }

    fn next_task() {
        let task = wasm_bindgen::closure::Closure::once_into_js(run_task);
        let scheduled = web_sys::window().is_some_and(|w| {
            w.set_timeout_with_callback_and_timeout_and_arguments_0(task.unchecked_ref(), 0)
                .is_ok()
        });
        if !scheduled {
            JOBS.with(|j| j.borrow_mut().1 = false);
        }
    }

    /// One task: a pass of each live job within one slice; again while any is left.
    fn run_task() {
        start_slice(Duration::from_secs_f64(SLICE_S));
        let jobs: Vec<Weak<dyn Pass>> = JOBS.with(|j| j.borrow().0.clone());
        let seen = jobs.len();
        let mut ended = false;
        let mut left = Vec::new();
        for weak in jobs {
            if let Some(job) = weak.upgrade() {
                if job.pass() {
                    ended = true;
                } else {
                    left.push(weak);
                }
            }
        }
        let again = JOBS.with(|j| {
            let mut j = j.borrow_mut();
            // Jobs added during the task came after the `seen` it made passes of.
            left.extend(j.0.drain(seen..));
            j.0 = left;
            j.1 = !j.0.is_empty();
            j.1
        });
        if ended {
            WAKE.with(|w| {
                if let Some(ctx) = w.borrow().as_ref() {
                    ctx.request_repaint();
                }
            });
        }
        if again {
            next_task();
        }
    }
}

/// Shows that a job is running: egui's spinner on the desktop; in a browser nothing, since a
/// spinner repaints the window every frame and the page's frames are what the jobs' tasks
/// share the page's one thread with (the progress beside it says enough).
pub fn busy(ui: &mut eframe::egui::Ui) {
    if !cfg!(target_arch = "wasm32") {
        ui.spinner();
    }
}

/// Asks for the next frame while a job runs, soon enough for its progress (`desktop_after`;
/// in a browser every 200 ms, the pump making the passes between frames).
pub fn repaint_while_running(ctx: &eframe::egui::Context, desktop_after: Duration) {
    if cfg!(target_arch = "wasm32") {
        ctx.request_repaint_after(Duration::from_millis(200));
    } else {
        ctx.request_repaint_after(desktop_after);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::Ordering;

    /// Work of 12 runs whose result depends on every run, the runs counted as they are made.
    fn work(made: &AtomicUsize) -> impl Fn(&Runs<u64>, &AtomicUsize, &AtomicBool) -> u64 + '_ {
        move |runs, done, _| {
            let mut sum = 0u64;
            let mut x = 1u64;
            for i in 0..12u64 {
                // Each run's input is the previous runs' outcome, as in a fit.
                let Some(v) = runs.get(
                    || format!("{i}:{x}"),
                    || {
                        made.fetch_add(1, Ordering::Relaxed);
                        x * 3 + i
                    },
                ) else {
                    return u64::MAX; // a refused run: the caller throws this away
                };
                done.fetch_add(1, Ordering::Relaxed);
                x = v % 1000;
                sum += v;
            }
            sum
        }
    }

    #[test]
    fn sliced_passes_give_the_one_go_result_each_run_made_once() {
        let made_at_once = AtomicUsize::new(0);
        let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
        let one_go = work(&made_at_once)(&Runs::at_once(), &done, &cancel);
        assert_eq!(made_at_once.load(Ordering::Relaxed), 12);

        // A zero slice: one new run per pass, so 11 refused passes and a 12th that makes the last
        // run and finishes.
        let made = AtomicUsize::new(0);
        let w = work(&made);
        let runs = Runs::sliced();
        let mut passes = 0;
        let result = loop {
            passes += 1;
            assert!(passes <= 12, "a pass must make at least one new run");
            start_slice(Duration::ZERO);
            if let Some(r) = pass(&w, &runs, &done, &cancel) {
                break r;
            }
        };
        assert_eq!(result, one_go);
        assert_eq!(passes, 12);
        assert_eq!(made.load(Ordering::Relaxed), 12, "no run made twice");
        assert_eq!(runs.remembered(), 12);
        assert_eq!(done.load(Ordering::Relaxed), 12);
    }

    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn a_jobs_run_waits_while_a_frame_is_drawn_and_goes_on_when_it_ends() {
        use std::sync::atomic::Ordering;
        // No frame: the wait returns at once.
        Drawing::wait_for_the_frame();
        let drawing = Drawing::begin();
        let through = Arc::new(AtomicBool::new(false));
        let waiter = {
            let through = through.clone();
            std::thread::spawn(move || {
                Drawing::wait_for_the_frame();
                through.store(true, Ordering::SeqCst);
            })
        };
        std::thread::sleep(Duration::from_millis(30));
        assert!(
            !through.load(Ordering::SeqCst),
            "went on while the frame was drawn"
        );
        drop(drawing);
        waiter.join().expect("the waiter ends");
        assert!(through.load(Ordering::SeqCst));
    }

    #[test]
    fn a_long_slice_finishes_in_one_pass() {
        let made = AtomicUsize::new(0);
        let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
        let runs = Runs::sliced();
        start_slice(Duration::from_secs(60));
        let r = pass(&work(&made), &runs, &done, &cancel);
        assert!(r.is_some_and(|r| r != u64::MAX));
        assert_eq!(made.load(Ordering::Relaxed), 12);
    }
}
