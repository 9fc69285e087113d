//! [`Bridge`]: Zenoh subscribers feeding a [`Recorder`] on a thread of its own.
//!
//! The subscribers' callbacks only copy the payload into an unbounded channel, so a slow
//! sink never stalls Zenoh (nor the sim or the service sharing the session); the thread
//! decodes and logs in arrival order. Until the robot to draw is known (a scene arrived, or
//! [`RecordOptions::robot`] was given, or the wait for the scene is over) traces and
//! diagnostics are held back, so the first poses are not lost.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

use pfc_proto::keys::Keys;

use super::{Kind, RecordError, RecordOptions, RecordSummary, Recorder, Sink};

/// Messages held back at most while waiting for the scene (then recorded without a robot).
const MAX_HELD: usize = 200_000;

enum Msg {
    Payload(Kind, Vec<u8>),
    /// The wait for the scene is over.
    Ready,
    Stop,
}

/// A running recording: see the [module docs](super) for how to use it.
pub struct Bridge {
    tx: mpsc::Sender<Msg>,
    thread: Option<std::thread::JoinHandle<RecordSummary>>,
    subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    progress: BridgeProgress,
}

/// Live counters of a [`Bridge`] (cheap to clone and poll).
#[derive(Clone, Debug, Default)]
pub struct BridgeProgress {
    received: Arc<AtomicU64>,
}

impl BridgeProgress {
    /// Payloads received so far (every key, good or bad).
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Acquire)
    }
}

impl Bridge {
    /// Opens `sink`, subscribes to `keys`' scene, trace, diagnostics and events on `session`,
    /// queries the sim's scene (waiting up to [`RecordOptions::scene_timeout`] for it) and
    /// starts recording.
    pub async fn start(
        session: &zenoh::Session,
        keys: &Keys,
        sink: Sink,
        opts: RecordOptions,
    ) -> Result<Self, RecordError> {
        let rec = sink.open(&opts.application_id)?;
        let robot_given = opts.robot.is_some();
        let scene_timeout = opts.scene_timeout;
        let recorder = Recorder::new(rec, opts);
        let (tx, rx) = mpsc::channel();
        let progress = BridgeProgress::default();
        let mut subscribers = Vec::new();
        for kind in [Kind::Scene, Kind::Trace, Kind::Diagnostics, Kind::Event] {
            let (tx, received) = (tx.clone(), progress.received.clone());
            let key = format!("{}/{}", keys.prefix(), kind.suffix());
            let sub = session
                .declare_subscriber(&key)
                .callback(move |sample| {
                    let bytes = sample.payload().to_bytes().into_owned();
                    let _ = tx.send(Msg::Payload(kind, bytes));
                    // Counted once it is in the channel: a caller that saw the count and then
                    // calls `finish` has it recorded (its `Stop` comes after it).
                    received.fetch_add(1, Ordering::Release);
                })
                .await
                .map_err(|e| RecordError::Zenoh(format!("subscribing to {key}: {e}")))?;
            subscribers.push(sub);
        }
        let thread = std::thread::Builder::new()
            .name("pfc-record".into())
            .spawn(move || run(recorder, rx, robot_given))
            .map_err(|e| RecordError::Thread(e.to_string()))?;
        let bridge = Self {
            tx,
            thread: Some(thread),
            subscribers,
            progress,
        };
        if let Some(scene) = query_scene(session, keys, scene_timeout).await {
            let _ = bridge.tx.send(Msg::Payload(Kind::Scene, scene));
        }
        let _ = bridge.tx.send(Msg::Ready);
        Ok(bridge)
    }

    /// Live counters.
    pub fn progress(&self) -> BridgeProgress {
        self.progress.clone()
    }

    /// Stops subscribing, records every message received until now, flushes the sink and
    /// returns what was recorded.
    ///
    /// What it guarantees: every payload whose subscriber callback ran before the
    /// subscribers were undeclared is recorded, in arrival order. In particular every payload
    /// counted by [`BridgeProgress::received`] before `finish` was called is recorded (the count is
    /// taken after the payload is queued). Payloads still on their way through Zenoh when
    /// `finish` is called are not waited for: a caller that knows what was published waits for
    /// [`BridgeProgress::received`] to reach it first (as `pfc demo` and the recording tests do, or
    /// [`Recording::settle`](super::Recording::settle) when it cannot know).
    pub async fn finish(mut self) -> Result<RecordSummary, RecordError> {
        for sub in self.subscribers.drain(..) {
            let _ = sub.undeclare().await;
        }
        let _ = self.tx.send(Msg::Stop);
        let thread = self.thread.take().expect("finished once");
        tokio::task::spawn_blocking(move || thread.join())
            .await
            .map_err(|e| RecordError::Thread(e.to_string()))?
            .map_err(|_| RecordError::Thread("it panicked".into()))
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        // Dropped without `finish`: let the thread flush and end on its own.
        let _ = self.tx.send(Msg::Stop);
    }
}

/// The sim's scene, if its queryable answers within `timeout`.
async fn query_scene(session: &zenoh::Session, keys: &Keys, timeout: Duration) -> Option<Vec<u8>> {
    let replies = session.get(keys.scene()).timeout(timeout).await.ok()?;
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            return Some(sample.payload().to_bytes().into_owned());
        }
    }
    None
}

/// The recording thread: holds traces and diagnostics back until the robot is known, then
/// records everything in arrival order until `Stop`.
fn run(mut recorder: Recorder, rx: mpsc::Receiver<Msg>, robot_given: bool) -> RecordSummary {
    let mut ready = robot_given;
    let mut held: Vec<(Kind, Vec<u8>)> = Vec::new();
    while let Ok(msg) = rx.recv() {
        match msg {
            Msg::Payload(kind, bytes) => {
                if ready || kind == Kind::Scene || kind == Kind::Event {
                    recorder.handle(kind, &bytes);
                    if !ready && recorder.has_robot() {
                        ready = true;
                    }
                } else {
                    held.push((kind, bytes));
                    if held.len() >= MAX_HELD {
                        ready = true;
                    }
                }
            }
            Msg::Ready => ready = true,
            Msg::Stop => {
                // A callback that ran while the subscribers were being undeclared queued its
                // payload after `Stop`: record it too.
                while let Ok(Msg::Payload(kind, bytes)) = rx.try_recv() {
                    held.push((kind, bytes));
                }
                break;
            }
        }
        if ready && !held.is_empty() {
            for (kind, bytes) in held.drain(..) {
                recorder.handle(kind, &bytes);
            }
        }
    }
    for (kind, bytes) in held.drain(..) {
        recorder.handle(kind, &bytes);
    }
    recorder.finish()
}
