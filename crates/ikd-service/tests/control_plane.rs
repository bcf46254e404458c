//! Attaching a client happens on the server's control thread, never on the serving thread:
//! while one client steps without pause, others attach and detach over and over, and the
//! steady client's steps go on being answered while each newcomer's boards are opened.
//!
//! The server logs `client attached` with `open_us` (how long opening the boards took) on the
//! thread that opened them; a `tracing` subscriber of this test binary (its own, so nothing
//! else sees it) records each such event with its thread and time.

mod support;

use ikd_client::{step_request, Client, ClientOptions, Namespace, WaitStrategy};
use ikd_service::{InstanceSpec, ServeConfig};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use support::{tr400, Running, SERVING_THREAD};
use tracing::field::{Field, Visit};
use tracing::{span, Event, Level, Metadata, Subscriber};

/// How many clients attach and detach while the steady one steps.
const ATTACH_CYCLES: usize = 25;

/// A `client attached` event: on which thread, when, and how long its boards took to open.
#[derive(Debug, Clone)]
struct AttachLog {
    thread: String,
    at: Instant,
    open: Duration,
}

static ATTACHES: Mutex<Vec<AttachLog>> = Mutex::new(Vec::new());

/// Records the `client attached` events; ignores everything else.
struct Recorder;

#[derive(Default)]
struct Fields {
    message: String,
    open_us: Option<u64>,
}

impl Visit for Fields {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.message = format!("{value:?}");
        }
    }

    fn record_u64(&mut self, field: &Field, value: u64) {
        if field.name() == "open_us" {
            self.open_us = Some(value);
        }
    }
}

impl Subscriber for Recorder {
    fn enabled(&self, metadata: &Metadata<'_>) -> bool {
        *metadata.level() <= Level::INFO
    }

    fn max_level_hint(&self) -> Option<tracing::level_filters::LevelFilter> {
        Some(tracing::level_filters::LevelFilter::INFO)
    }

    fn new_span(&self, _: &span::Attributes<'_>) -> span::Id {
        span::Id::from_u64(1)
    }

    fn record(&self, _: &span::Id, _: &span::Record<'_>) {}

    fn record_follows_from(&self, _: &span::Id, _: &span::Id) {}

    fn event(&self, event: &Event<'_>) {
        let mut fields = Fields::default();
        event.record(&mut fields);
        if let ("client attached", Some(open_us)) = (fields.message.as_str(), fields.open_us) {
            let thread = std::thread::current();
            ATTACHES.lock().unwrap().push(AttachLog {
                thread: thread.name().unwrap_or("?").to_string(),
                at: Instant::now(),
                open: Duration::from_micros(open_us),
            });
        }
    }

    fn enter(&self, _: &span::Id) {}

    fn exit(&self, _: &span::Id) {}
}

const Q: [f64; 5] = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.4];
const DX: [f64; 5] = [0.0, 0.0, 0.0, 0.0007, 0.0017];

/// One step of the steady client: when it was sent and when its answer came.
#[derive(Debug, Clone, Copy)]
struct Step {
    sent: Instant,
    answered: Instant,
}

/// Every board opening of an attach runs on the control thread, none on the serving thread;
/// and the steady client's steps are answered while boards are opened: in the attaches' open
/// windows (each `open_us` long, ending at its `client attached` event) at least four times
/// as many of its steps were answered as there were windows. With the boards opened on the
/// serving thread, 15–16 steps were answered in 25 windows (answers written just before an
/// open and read by the client inside it); with the control thread, 450–1,300 (2-vCPU VM,
/// opens of 0.5–1.3 ms, alone and beside two CPU hogs).
///
/// The steady client sleeps on the response event rather than spinning: on two cores a
/// spinning client, the serving thread's poll window and the control thread opening boards
/// are three busy threads, and the scheduler then starves the step ping-pong in exactly the
/// windows measured (24 answers in 25 windows, with nothing held up by the server).
#[test]
fn attaching_clients_never_hold_up_the_steps_of_a_served_one() {
    tracing::subscriber::set_global_default(Recorder).unwrap();
    let ns = Namespace::unique("ikdctl").unwrap();
    let mut config = ServeConfig::new(vec![InstanceSpec {
        name: "left".into(),
        robot: tr400(),
    }]);
    config.iceoryx = Some(ns.config().clone());
    // Departed clients are let go of within 50 ms, so the cycles never reach max_clients.
    config.cleanup_interval = Duration::from_millis(50);
    let server = Running::start(config);
    let options = |wait| ClientOptions {
        timeout: Duration::from_secs(5),
        wait,
        iceoryx: Some(ns.config().clone()),
    };
    let stop = AtomicBool::new(false);
    let (connected_tx, connected_rx) = std::sync::mpsc::channel();
    let steps = std::thread::scope(|scope| {
        let stepping = scope.spawn(|| {
            let mut steady = Client::connect("left", options(WaitStrategy::Event)).unwrap();
            connected_tx.send(()).unwrap();
            let req = step_request(&Q, &DX).unwrap();
            let mut steps = Vec::with_capacity(1 << 20);
            while !stop.load(Ordering::Relaxed) {
                let sent = Instant::now();
                steady.step(&req).unwrap();
                steps.push(Step {
                    sent,
                    answered: Instant::now(),
                });
            }
            steps
        });
        connected_rx.recv().unwrap();
        for i in 0..ATTACH_CYCLES {
            let wait = [WaitStrategy::Event, WaitStrategy::default()][i % 2];
            let mut client = Client::connect("left", options(wait)).unwrap();
            client.step(&step_request(&Q, &DX).unwrap()).unwrap();
            drop(client);
            std::thread::sleep(Duration::from_millis(2));
        }
        stop.store(true, Ordering::Relaxed);
        stepping.join().unwrap()
    });
    let reports = server.stop();
    assert_eq!(
        reports[0].stats.ok(),
        steps.len() as u64 + ATTACH_CYCLES as u64
    );

    let attaches = ATTACHES.lock().unwrap().clone();
    // The steady client's attach happened before its steps: it is the first event.
    assert_eq!(attaches.len(), ATTACH_CYCLES + 1, "{attaches:?}");
    let windows: Vec<(Instant, Instant)> = attaches[1..]
        .iter()
        .map(|a| (a.at - a.open, a.at))
        .collect();
    let answered_while_opening = steps
        .iter()
        .filter(|s| {
            windows
                .iter()
                .any(|&(from, to)| s.answered > from && s.answered < to)
        })
        .count();
    let opens: Vec<u128> = attaches[1..].iter().map(|a| a.open.as_micros()).collect();
    let max_rtt = steps
        .iter()
        .map(|s| s.answered - s.sent)
        .max()
        .unwrap_or_default();
    eprintln!(
        "{} steady steps, {answered_while_opening} answered while boards were opened; \
         open_us of the attaches: {opens:?}; the steady client's longest round trip: {max_rtt:?}",
        steps.len()
    );
    for attach in &attaches {
        assert_eq!(attach.thread, "ikd-control", "boards opened on {attach:?}");
        assert_ne!(attach.thread, SERVING_THREAD);
    }
    assert!(
        answered_while_opening >= 4 * windows.len(),
        "only {answered_while_opening} steady steps answered during {} board openings \
         (open_us {opens:?})",
        windows.len()
    );
}
