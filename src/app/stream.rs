//! "Stream to Rerun": sends what the explorer shows to a Rerun viewer, on a thread of its own,
//! so a viewer that is slow, goes away or never answers costs a status line, never a frozen UI.
//!
//! Each restart (live) or recomputed start-up (transient) becomes a recording of its own, named
//! after the preset and numbered; a pinned run goes into the current recording under
//! `pins/<label>/`. Samples go out as whole columns, as in the file writer.

use crate::record::rerun::{self as rr, RunRecord};
use hydrodrive_core::params::Params;
use hydrodrive_core::stages::Stages;
use hydrodrive_core::trace::Trace;
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Messages queued for the streaming thread before the UI starts dropping them.
const QUEUE: usize = 256;
/// How often the thread checks that the viewer still takes data.
const HEALTH_EVERY: Duration = Duration::from_secs(2);

pub enum StreamMsg {
    /// A new run starts: a new recording.
    Begin {
        name: String,
        params: Box<Params>,
        trace: Box<Trace>,
        stages: Option<Stages>,
    },
    /// More samples of the current run.
    Samples(Box<Trace>),
    /// A run kept for comparison, logged beside the current one.
    Pin {
        label: String,
        params: Box<Params>,
        trace: Box<Trace>,
    },
}

/// What the streaming thread says, for the status line.
#[derive(Clone, Debug, PartialEq)]
pub enum StreamState {
    Connecting,
    Streaming {
        recordings: usize,
    },
    /// It stopped; the text says why, in plain words.
    Stopped(String),
}

pub struct Streamer {
    tx: Option<SyncSender<StreamMsg>>,
    state: Arc<Mutex<StreamState>>,
    dropped: usize,
    url: String,
}

impl Streamer {
    /// Starts streaming to `url`, starting a viewer first if none listens there and the
    /// `rerun` program is on the PATH.
    pub fn start(url: &str) -> Self {
        let (tx, rx) = sync_channel(QUEUE);
        let state = Arc::new(Mutex::new(StreamState::Connecting));
        let st = Arc::clone(&state);
        let target = url.to_owned();
        let spawned = std::thread::Builder::new()
            .name("hydrodrive-rerun".into())
            .spawn(move || stream_loop(&target, &rx, &st));
        if let Err(e) = spawned {
            set(
                &state,
                StreamState::Stopped(format!("cannot start the streaming thread: {e}")),
            );
        }
        Self {
            tx: Some(tx),
            state,
            dropped: 0,
            url: url.to_owned(),
        }
    }

    pub fn url(&self) -> &str {
        &self.url
    }

    /// Queues a message; never blocks. A full queue drops the message and counts it.
    pub fn send(&mut self, msg: StreamMsg) {
        let Some(tx) = &self.tx else { return };
        match tx.try_send(msg) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => self.dropped += 1,
            Err(TrySendError::Disconnected(_)) => self.tx = None,
        }
    }

    pub fn state(&self) -> StreamState {
        self.state.lock().map_or_else(
            |_| StreamState::Stopped("the streaming thread failed".into()),
            |s| s.clone(),
        )
    }

    /// The status line: what the stream is doing, in words.
    pub fn status_text(&self) -> String {
        let dropped = if self.dropped > 0 {
            format!(
                " ({} updates dropped: the viewer is not keeping up)",
                self.dropped
            )
        } else {
            String::new()
        };
        match self.state() {
            StreamState::Connecting => format!("Rerun: connecting to {}…", self.url),
            StreamState::Streaming { recordings } => format!(
                "Rerun: streaming to {} ({recordings} recordings){dropped}",
                self.url
            ),
            StreamState::Stopped(why) => format!("Rerun: stopped: {why}"),
        }
    }
}

fn set(state: &Mutex<StreamState>, s: StreamState) {
    if let Ok(mut g) = state.lock() {
        *g = s;
    }
}

/// Finds a viewer at `url`, or starts one; `Err` says why there is none.
fn reach_viewer(url: &str) -> Result<(), rr::RerunError> {
    if rr::viewer_listening(url, Duration::from_millis(500)) {
        return Ok(());
    }
    let port = rr::viewer_address(url)
        .and_then(|a| a.rsplit(':').next().and_then(|p| p.parse::<u16>().ok()))
        .unwrap_or(rerun::DEFAULT_SERVER_PORT);
    let local = rr::viewer_address(url)
        .is_some_and(|a| a.starts_with("127.0.0.1") || a.starts_with("localhost"));
    if !local {
        return Err(rr::RerunError::NotAnswering {
            url: url.to_owned(),
        });
    }
    let opts = rerun::SpawnOptions {
        port,
        ..Default::default()
    };
    rerun::spawn(&opts).map_err(|e| rr::RerunError::NotStarted {
        url: url.to_owned(),
        reason: e.to_string().lines().next().unwrap_or_default().to_owned(),
    })?;
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(10) {
        if rr::viewer_listening(url, Duration::from_millis(300)) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    Err(rr::RerunError::StartedSilent {
        url: url.to_owned(),
    })
}

fn stream_loop(url: &str, rx: &Receiver<StreamMsg>, state: &Mutex<StreamState>) {
    if let Err(why) = reach_viewer(url) {
        set(state, StreamState::Stopped(why.to_string()));
        return;
    }
    let mut current: Option<rerun::RecordingStream> = None;
    let mut recordings = 0usize;
    let mut last_check = Instant::now();
    set(state, StreamState::Streaming { recordings });
    let fail = |rec: Option<rerun::RecordingStream>, why: String| {
        // A stream whose viewer stopped answering can block when dropped: let it go.
        std::mem::forget(rec);
        set(state, StreamState::Stopped(why));
    };
    loop {
        let msg = match rx.recv_timeout(HEALTH_EVERY) {
            Ok(m) => Some(m),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => None,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                if let Some(rec) = current.take()
                    && rec.flush_with_timeout(Duration::from_secs(2)).is_err()
                {
                    std::mem::forget(rec);
                }
                return;
            }
        };
        let result: Result<(), rr::RerunError> = match msg {
            None => Ok(()),
            Some(StreamMsg::Begin {
                name,
                params,
                trace,
                stages,
            }) => {
                recordings += 1;
                let rec = rerun::RecordingStreamBuilder::new(rr::APP_ID)
                    .recording_name(format!("{name} #{recordings}"))
                    .with_blueprint(rr::blueprint(&[String::new()]))
                    .connect_grpc_opts(url)
                    .map_err(rr::RerunError::from);
                match rec {
                    Ok(rec) => {
                        let run = RunRecord {
                            prefix: String::new(),
                            trace: &trace,
                            stages: stages.as_ref(),
                            params: &params,
                        };
                        let logged = rr::log_runs(&rec, std::slice::from_ref(&run));
                        if let Some(old) = current.replace(rec)
                            && old.flush_with_timeout(Duration::from_secs(1)).is_err()
                        {
                            std::mem::forget(old);
                        }
                        set(state, StreamState::Streaming { recordings });
                        logged
                    }
                    Err(e) => Err(e),
                }
            }
            Some(StreamMsg::Samples(trace)) => match &current {
                Some(rec) => rr::log_samples(rec, "", &trace, 0),
                None => Ok(()),
            },
            Some(StreamMsg::Pin {
                label,
                params,
                trace,
            }) => match &current {
                Some(rec) => {
                    let safe: String = label
                        .chars()
                        .map(|c| {
                            if c.is_alphanumeric() || "=._-".contains(c) {
                                c
                            } else {
                                '_'
                            }
                        })
                        .collect();
                    let run = RunRecord {
                        prefix: format!("pins/{safe}/"),
                        trace: &trace,
                        stages: None,
                        params: &params,
                    };
                    rr::log_runs(rec, std::slice::from_ref(&run))
                }
                None => Ok(()),
            },
        };
        if let Err(why) = result {
            fail(current.take(), why.to_string());
            return;
        }
        if last_check.elapsed() >= HEALTH_EVERY {
            last_check = Instant::now();
            if let Some(rec) = &current
                && let Err(e) = rec.flush_with_timeout(rr::VIEWER_TIMEOUT)
            {
                fail(
                    current.take(),
                    format!("the viewer at {url} stopped taking data ({e})"),
                );
                return;
            }
        }
    }
}
