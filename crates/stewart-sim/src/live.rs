//! The live view: the run's `/tf`, `/scene` and `/state` (the channels of
//! the MCAP file, [`crate::mcap_out::Topics`]) served over the Foxglove
//! WebSocket protocol by the Foxglove SDK's server while the run is
//! computed, paced at real time × `speed`.
//!
//! Pacing only waits between records: the records, and the MCAP file
//! written on the same context, are the same as without it.

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, WebSocketServer, WebSocketServerHandle};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Where and how fast to serve a run.
#[derive(Clone, Debug)]
pub struct LiveOptions {
    pub host: String,
    pub port: u16,
    /// simulated seconds per wall-clock second; 0 = as fast as possible
    pub speed: f64,
    /// hold the first record until a client has subscribed to `/tf`
    pub wait_for_client: bool,
}

/// The server could not start (e.g. the port is in use).
#[derive(Debug, thiserror::Error)]
#[error("cannot serve the live view on {host}:{port}: {source}")]
pub struct LiveError {
    pub host: String,
    pub port: u16,
    #[source]
    pub source: foxglove::FoxgloveError,
}

/// Notes that a client subscribed to `/tf`.
struct Subscribed(AtomicBool);

impl ServerListener for Subscribed {
    fn on_subscribe(&self, _client: Client, channel: ChannelView) {
        if channel.topic() == crate::mcap_out::TOPIC_TF {
            self.0.store(true, Ordering::SeqCst);
        }
    }
}

/// The longest sleep between two looks at the cancel flag.
const POLL: Duration = Duration::from_millis(20);

/// A running server and the pacing of the run it serves.
pub struct LiveServer {
    server: Option<WebSocketServerHandle>,
    context: Arc<Context>,
    subscribed: Arc<Subscribed>,
    options: LiveOptions,
    /// wall time and simulated time of the first record
    start: Option<(Instant, f64)>,
}

impl LiveServer {
    /// Bind the server (on a new context) and start it.
    pub fn start(options: &LiveOptions) -> Result<Self, LiveError> {
        let context = Context::new();
        let subscribed = Arc::new(Subscribed(AtomicBool::new(false)));
        let server = WebSocketServer::new()
            .name(concat!("stewart ", env!("CARGO_PKG_VERSION")))
            .bind(options.host.clone(), options.port)
            .context(&context)
            .listener(subscribed.clone())
            .start_blocking()
            .map_err(|source| LiveError { host: options.host.clone(), port: options.port, source })?;
        Ok(Self { server: Some(server), context, subscribed, options: options.clone(), start: None })
    }

    /// The context whose channels the server serves.
    pub fn context(&self) -> &Arc<Context> {
        &self.context
    }

    /// The port bound (the one asked, or the system's choice for 0).
    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, |s| s.port())
    }

    /// Wait until the record at simulated time `t` is due: `t` after the
    /// first record, divided by the speed, in wall time. The first record
    /// waits for a subscriber when asked. Returns early when `cancel` is set.
    pub fn pace(&mut self, t: f64, cancel: Option<&AtomicBool>) {
        let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
        let (wall, t0) = *self.start.get_or_insert_with(|| {
            while self.options.wait_for_client && !self.subscribed.0.load(Ordering::SeqCst) && !cancelled() {
                std::thread::sleep(POLL);
            }
            (Instant::now(), t)
        });
        if self.options.speed <= 0.0 || !self.options.speed.is_finite() {
            return;
        }
        let due = wall + Duration::from_secs_f64(((t - t0) / self.options.speed).max(0.0));
        loop {
            let now = Instant::now();
            if now >= due || cancelled() {
                return;
            }
            std::thread::sleep((due - now).min(POLL));
        }
    }

    /// Stop the server and wait for it: the clients see the channels close.
    pub fn stop(self) {
        drop(self);
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}
