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
use stewart_core::ParameterError;

crate::options! {
    /// Where and how fast to serve a run live: the flags that go with
    /// `stewart simulate --live`, and the keys of Python's
    /// `simulate(live={...})`.
    pub struct LiveConfig {
        /// port of the live server (0: any free port, printed on stderr)
        port: u64 = 8765, unit "-";
        /// address the live server binds to
        host: String = "127.0.0.1".into(), unit "";
        /// live pacing: simulated seconds per wall-clock second (0: as fast as possible)
        speed: f64 = 1.0, unit "-";
        /// hold the run until a client has subscribed to /tf
        wait_for_client: bool = false, unit "";
    }
}

/// Slowest live pacing: a simulated second in about 12 days of wall time.
pub const MIN_SPEED: f64 = 1e-6;

impl LiveConfig {
    /// Check the values; the error names the option.
    pub fn validate(&self) -> Result<(), ParameterError> {
        if self.port > u64::from(u16::MAX) {
            return Err(ParameterError::new("port", self.port, "must be a TCP port, 0 to 65535"));
        }
        if self.host.trim().is_empty() {
            return Err(ParameterError::new("host", &self.host, "must be an address or a host name"));
        }
        if !(self.speed.is_finite() && (self.speed == 0.0 || self.speed >= MIN_SPEED)) {
            return Err(ParameterError::new(
                "speed",
                self.speed,
                format!("must be 0 (as fast as possible) or a finite number >= {MIN_SPEED:e}"),
            ));
        }
        Ok(())
    }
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

/// How long a stopping server keeps its clients' connections, so that the
/// messages still in their queues go out: stopping drops them, and an
/// unpaced run (`speed` 0) ends a few milliseconds after its first record.
const LINGER: Duration = Duration::from_millis(250);

/// A running server and the pacing of the run it serves.
pub struct LiveServer {
    server: Option<WebSocketServerHandle>,
    context: Arc<Context>,
    subscribed: Arc<Subscribed>,
    options: LiveConfig,
    /// wall time and simulated time of the first record
    start: Option<(Instant, f64)>,
}

impl LiveServer {
    /// Bind the server (on a new context) and start it; `options` must
    /// have passed [`LiveConfig::validate`].
    pub fn start(options: &LiveConfig) -> Result<Self, LiveError> {
        let port = u16::try_from(options.port).unwrap_or(u16::MAX);
        let context = Context::new();
        let subscribed = Arc::new(Subscribed(AtomicBool::new(false)));
        let server = WebSocketServer::new()
            .name(concat!("stewart ", env!("CARGO_PKG_VERSION")))
            .bind(options.host.clone(), port)
            .context(&context)
            .listener(subscribed.clone())
            .start_blocking()
            .map_err(|source| LiveError { host: options.host.clone(), port, source })?;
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
    /// waits for a subscriber when asked. While it waits, `tick(t)` is
    /// called every 20 ms (the caller's progress hook, which may poll for
    /// signals and set `cancel`); it returns early when `cancel` is set.
    pub fn pace(&mut self, t: f64, cancel: Option<&AtomicBool>, tick: &mut dyn FnMut(f64)) {
        let mut cancelled = || {
            tick(t);
            cancel.is_some_and(|c| c.load(Ordering::Relaxed))
        };
        let (wall, t0) = match self.start {
            Some(start) => start,
            None => {
                while self.options.wait_for_client && !self.subscribed.0.load(Ordering::SeqCst) && !cancelled() {
                    std::thread::sleep(POLL);
                }
                *self.start.insert((Instant::now(), t))
            }
        };
        if self.options.speed <= 0.0 || !self.options.speed.is_finite() {
            return;
        }
        // a time beyond what the clock can hold is never due: the wait ends on `cancel`
        let after = Duration::try_from_secs_f64(((t - t0) / self.options.speed).max(0.0)).ok();
        let due = after.and_then(|d| wall.checked_add(d));
        loop {
            let now = Instant::now();
            if due.is_some_and(|due| now >= due) || cancelled() {
                return;
            }
            std::thread::sleep(due.map_or(POLL, |due| (due - now).min(POLL)));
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
            if s.client_count() > 0 {
                std::thread::sleep(LINGER);
            }
            s.stop().wait_blocking();
        }
    }
}
