//! A step allocates nothing, on the server or in the client: not `Instance::handle` alone
//! (tests/handle.rs) but everything the server thread does while answering steps (the board
//! reads and writes, the request-ready drain and sleep, the response-ready wake-ups, the
//! loop's own bookkeeping and the periodic sweep of every endpoint), and everything the
//! client library does for a step (board write, notification, polling or sleeping). An
//! allocation there is a call into the allocator, and a possible latency spike, on every step
//! of every robot.
//!
//! The server's control thread (attaching clients, discovery) is counted too, apart: it must
//! not allocate while steps are served either. Discovery still goes over iceoryx2
//! request-response, which allocates twice per request in 0.10 (see
//! `ICEORYX2_ALLOCATIONS_PER_REQUEST`): the second test holds the control thread to exactly
//! that, and the serving thread to none, while discovery is answered between steps. (Steps
//! left request-response for blackboards in protocol version 2 for this reason.) The third
//! holds the serving and control threads to none while pose solves run beside the steps, and
//! the pose threads (intake and workers, which also go over request-response) to exactly
//! iceoryx2's two per pose request: the solves themselves allocate nothing.
//!
//! A real `Server` runs on its own thread in a private namespace and real `Client`s step it
//! from the test thread; the global allocator counts only the allocations of a thread that
//! flagged itself (the server's, and the test thread's around each client step) and of the
//! server's control and pose threads (known by their names, `ikd-control` and `ikd-pose…`).
//! This file is its own test binary, so the allocator sees nothing else; its tests run one at
//! a time, so that only one server's named threads run.

use iceoryx2::port::client::Client as ClientPort;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, request_response};
use ikd_client::{step_request, Client, ClientError, ClientOptions, Namespace, WaitStrategy};
use ikd_profile::Robot;
use ikd_service::{InstanceReport, InstanceSpec, ServeConfig, Server};
use ikd_wire::codes::{status, wake};
use ikd_wire::{DiscoveryRequest, DiscoveryResponse, Endpoint, StepRequest, PROTOCOL_VERSION};
use std::alloc::{GlobalAlloc, Layout, System};
use std::backtrace::Backtrace;
use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::Path as StdPath;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The allocations of one server thread. Each test has its own (the tests of this binary run
/// in parallel, each with its own server thread).
struct Counter {
    allocations: AtomicU64,
    /// Open between the two snapshots: only allocations inside the window get a backtrace.
    window_open: AtomicBool,
    traces: Mutex<Vec<Backtrace>>,
}

/// How many backtraces a failure shows by default: the first allocations of the window.
const FIRST_TRACES: usize = 4;
/// With this environment variable set, every allocation of the window is traced and a failure
/// lists each distinct call site with its count (slow: a debugging aid, off in CI).
const TRACE_ALL_ENV: &str = "IKD_ALLOC_TRACE_ALL";
/// The most traces kept with `IKD_ALLOC_TRACE_ALL`.
const MAX_TRACES: usize = 100_000;

impl Counter {
    const fn new() -> Self {
        Self {
            allocations: AtomicU64::new(0),
            window_open: AtomicBool::new(false),
            traces: Mutex::new(Vec::new()),
        }
    }

    fn count(&self) -> u64 {
        self.allocations.load(Ordering::SeqCst)
    }

    fn note(&self) {
        self.allocations.fetch_add(1, Ordering::SeqCst);
        if !self.window_open.load(Ordering::SeqCst) {
            return;
        }
        CAPTURING.with(|c| c.set(true));
        if let Ok(mut traces) = self.traces.lock() {
            let keep = if trace_all() {
                MAX_TRACES
            } else {
                FIRST_TRACES
            };
            if traces.len() < keep {
                traces.push(Backtrace::force_capture());
            }
        }
        CAPTURING.with(|c| c.set(false));
    }

    /// The traced allocations: each distinct backtrace once, with how often it occurred,
    /// most frequent first.
    fn report(&self) -> String {
        let traces = self.traces.lock().unwrap();
        let mut sites: BTreeMap<String, usize> = BTreeMap::new();
        for trace in traces.iter() {
            *sites.entry(trace.to_string()).or_default() += 1;
        }
        let mut sites: Vec<_> = sites.into_iter().collect();
        sites.sort_by_key(|site| std::cmp::Reverse(site.1));
        let hint = if trace_all() {
            String::new()
        } else {
            format!(" (only the first {FIRST_TRACES} are traced; {TRACE_ALL_ENV}=1 traces all)")
        };
        let mut out = format!("{} traced allocations{hint}:", traces.len());
        for (trace, n) in sites {
            out += &format!("\n---- {n} × ----\n{trace}");
        }
        out
    }
}

fn trace_all() -> bool {
    static ALL: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ALL.get_or_init(|| std::env::var_os(TRACE_ALL_ENV).is_some())
}

/// Counts, per test, the allocations made on that test's server thread, and on its test
/// thread while a client steps.
struct ServerThreadCounting;

thread_local! {
    /// The counter this thread's allocations go to: set once at the start of a server thread,
    /// and around each counted client step on a test thread.
    static THREAD_COUNTER: Cell<Option<&'static Counter>> = const { Cell::new(None) };
    /// Set while this thread captures a backtrace, whose own allocations are not the loop's.
    static CAPTURING: Cell<bool> = const { Cell::new(false) };
    /// Which of the server's named threads this is: unknown (0), the control thread (1), a
    /// pose thread (2), another (3).
    static NAMED: Cell<u8> = const { Cell::new(0) };
}

/// The name the server gives its control thread.
const CONTROL_THREAD: &[u8] = b"ikd-control";
/// The names of the server's pose threads start so (`ikd-pose`, `ikd-pose-<k>`).
const POSE_THREADS: &[u8] = b"ikd-pose";

/// Where the allocations of the control thread and of the pose threads go (null: nowhere).
static CONTROL_COUNTER: AtomicPtr<Counter> = AtomicPtr::new(std::ptr::null_mut());
static POSE_COUNTER: AtomicPtr<Counter> = AtomicPtr::new(std::ptr::null_mut());

/// One test at a time: the control and pose threads are known by their names, which every
/// server's share.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The counter of the calling thread if it is the server's control or a pose thread, known by
/// its name (asked of the kernel once per thread: `std::thread::current` may allocate).
fn named_thread_counter() -> Option<&'static Counter> {
    let kind = NAMED
        .try_with(|known| {
            if known.get() == 0 {
                let mut name = [0u8; 16];
                // SAFETY: PR_GET_NAME writes at most 16 bytes, NUL-terminated, into `name`.
                let rc = unsafe { libc::prctl(libc::PR_GET_NAME, name.as_mut_ptr(), 0, 0, 0) };
                let len = name.iter().position(|&b| b == 0).unwrap_or(name.len());
                let name = &name[..len];
                known.set(match rc {
                    0 if name == CONTROL_THREAD => 1,
                    0 if name.starts_with(POSE_THREADS) => 2,
                    _ => 3,
                });
            }
            known.get()
        })
        .unwrap_or(3);
    let counter = match kind {
        1 => &CONTROL_COUNTER,
        2 => &POSE_COUNTER,
        _ => return None,
    };
    // SAFETY: the counters hold null or a `&'static Counter`.
    unsafe { counter.load(Ordering::SeqCst).as_ref() }
}

impl ServerThreadCounting {
    fn note(&self) {
        let counter = THREAD_COUNTER
            .try_with(Cell::get)
            .ok()
            .flatten()
            .or_else(named_thread_counter);
        let capturing = CAPTURING.try_with(Cell::get).unwrap_or(true);
        if let (Some(counter), false) = (counter, capturing) {
            counter.note();
        }
    }
}

unsafe impl GlobalAlloc for ServerThreadCounting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        self.note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        self.note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        self.note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: ServerThreadCounting = ServerThreadCounting;

fn tr400() -> Arc<Robot> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/tr400/profile.toml"
    );
    Arc::new(Robot::from_profile(StdPath::new(path)).unwrap())
}

/// Sets the shutdown flag when dropped, so a failing test stops its server thread (the scope
/// the thread runs in waits for it) instead of hanging.
struct StopOnDrop<'a>(&'a AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

const Q: [f64; 5] = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.4];
const DX: [f64; 5] = [0.0, 0.0, 0.0, 0.0007, 0.0017];

/// What one step sends, and what the server must answer.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Ok,
    NotFinite,
    WrongJointCount,
}

/// The request mix: mostly good steps, one in eight refused for a NaN, one in eight for a
/// joint count the robot does not have.
fn kind(i: usize) -> Kind {
    match i % 8 {
        3 => Kind::NotFinite,
        6 => Kind::WrongJointCount,
        _ => Kind::Ok,
    }
}

/// One client per wait strategy, stepped in turn, so the server answers polled requests (no
/// wake-up) as well as tagged wake-ups to sleeping and to spinning-then-sleeping clients.
struct Clients {
    clients: Vec<Client>,
    /// The current joint position, moved by every OK step (a path along the scenario's
    /// direction and back, so it stays far inside the joint ranges).
    q: [f64; 5],
    steps: usize,
    ok: u64,
    refused: u64,
    /// Where the test thread's allocations during an OK step go, once counting starts. (A
    /// refused step's error carries the server's detail as a `String`: it allocates by design.)
    counted: Option<&'static Counter>,
}

/// Runs `f` with this thread's allocations counted by `counter`.
fn counted<T>(counter: Option<&'static Counter>, f: impl FnOnce() -> T) -> T {
    THREAD_COUNTER.with(|c| c.set(counter));
    let result = f();
    THREAD_COUNTER.with(|c| c.set(None));
    result
}

impl Clients {
    fn connect(ns: &Namespace) -> Self {
        let clients = [
            WaitStrategy::Spin,
            WaitStrategy::Event,
            WaitStrategy::default(),
        ]
        .into_iter()
        .map(|wait| {
            let options = ClientOptions {
                timeout: Duration::from_secs(5),
                wait,
                iceoryx: Some(ns.config().clone()),
            };
            Client::connect("left", options).unwrap()
        })
        .collect();
        Self {
            clients,
            q: Q,
            steps: 0,
            ok: 0,
            refused: 0,
            counted: None,
        }
    }

    /// One step of the mix, checked: good steps succeed, bad ones get their status.
    fn step(&mut self) {
        let i = self.steps;
        self.steps += 1;
        // Blocks of 50 steps per client: each wait strategy meets the server both spinning
        // (right after the previous request) and asleep (after the other clients' turns).
        let client = &mut self.clients[(i / 50) % 3];
        let sign = if (i / 400).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        let dx = DX.map(|d| d * sign);
        let mut req: StepRequest = step_request(&self.q, &dx).unwrap();
        match kind(i) {
            Kind::Ok => {
                let resp = counted(self.counted, || client.step(&req)).unwrap();
                for (qj, dqj) in self.q.iter_mut().zip(&resp.dq) {
                    *qj += dqj;
                }
                self.ok += 1;
            }
            bad => {
                let expected = if bad == Kind::NotFinite {
                    req.q[2] = f64::NAN;
                    status::NON_FINITE
                } else {
                    req.n_joints = 6;
                    status::WRONG_JOINT_COUNT
                };
                match client.step(&req) {
                    Err(ClientError::Rejected { status, .. }) => assert_eq!(status, expected),
                    other => panic!("step {i}: expected status {expected}, got {other:?}"),
                }
                self.refused += 1;
            }
        }
    }

    /// A discovery request through the client library, which opens a fresh discovery
    /// connection for each (so the server also connects a new client port).
    fn describe(&self) {
        let d = self.clients[0].describe().unwrap();
        assert_eq!((d.name.as_str(), d.profile.as_str()), ("left", "tr400"));
    }
}

/// A discovery client that keeps its port open, speaking the wire protocol directly (the
/// client library opens a new port per request): the server answers it without connecting
/// anything new, as it answers a step.
struct Discovery {
    port: ClientPort<ipc::Service, DiscoveryRequest, (), DiscoveryResponse, ()>,
    notifier: Notifier<ipc::Service>,
    request_id: EventId,
    seq: u64,
    _rpc: request_response::PortFactory<ipc::Service, DiscoveryRequest, (), DiscoveryResponse, ()>,
    _request_ready: event::PortFactory<ipc::Service>,
    /// Dropped last: the ports above belong to it.
    _node: Node<ipc::Service>,
}

impl Discovery {
    fn open(ns: &Namespace) -> Self {
        let names = Endpoint::discovery();
        let node = NodeBuilder::new()
            .config(ns.config())
            .create::<ipc::Service>()
            .unwrap();
        let rpc = node
            .service_builder(&ServiceName::new(&names.rpc).unwrap())
            .request_response::<DiscoveryRequest, DiscoveryResponse>()
            .open()
            .unwrap();
        let request_ready = node
            .service_builder(&ServiceName::new(&names.request_ready).unwrap())
            .event()
            .open()
            .unwrap();
        Self {
            port: rpc.client_builder().create().unwrap(),
            notifier: request_ready.notifier_builder().create().unwrap(),
            request_id: EventId::new(names.request_id),
            seq: 0,
            _rpc: rpc,
            _request_ready: request_ready,
            _node: node,
        }
    }

    /// Asks for the directory and polls for the answer. Unannounced (no request-ready
    /// notification), only the server's periodic sweep can answer it.
    fn ask(&mut self, announced: bool) {
        self.seq += 1;
        let pending = self
            .port
            .send_copy(DiscoveryRequest {
                version: PROTOCOL_VERSION,
                wake: wake::NONE,
                seq: self.seq,
                reply_tag: 0,
            })
            .unwrap();
        assert_eq!(pending.number_of_server_connections(), 1);
        if announced {
            self.notifier
                .notify_with_custom_event_id(self.request_id)
                .unwrap();
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        let response = loop {
            if let Some(response) = pending.receive().unwrap() {
                break *response.payload();
            }
            assert!(
                Instant::now() < deadline,
                "discovery {} unanswered",
                self.seq
            );
            std::thread::yield_now();
        };
        assert_eq!(
            (response.status, response.seq, response.n_instances),
            (status::OK, self.seq, 1)
        );
    }
}

const WARM_UP_STEPS: usize = 2_000;
const MEASURED_STEPS: usize = 12_000;
/// Discovery requests in the window of the discovery test, through the persistent port,
/// spread over it; every other one unannounced, for the sweep to answer.
const DISCOVERIES: usize = 20;

/// The configuration of a server of one TR400 instance in `ns`. Dead-node cleanup and the
/// latency summary are periodic housekeeping, not the request path: they are pushed beyond
/// the test. The sweep keeps its default period (every 10 ms): it runs throughout serving,
/// so it must be allocation-free too.
fn server_config(ns: &Namespace) -> ServeConfig {
    let mut config = ServeConfig::new(vec![InstanceSpec {
        name: "left".into(),
        robot: tr400(),
    }]);
    config.iceoryx = Some(ns.config().clone());
    config.cleanup_interval = Duration::from_secs(3600);
    config.summary_interval = Duration::from_secs(3600);
    assert_eq!(config.sweep_interval, Duration::from_millis(10));
    config
}

/// What was allocated while the measured mix was answered.
struct Window {
    /// By the server thread.
    server: u64,
    /// By the server's control thread.
    control: u64,
    /// By the server's pose threads (intake and workers).
    pose: u64,
    /// By the test thread inside the OK steps of the clients.
    client: u64,
    /// OK steps (each counted on the client side).
    ok_steps: u64,
}

/// The counters of a test: the server thread's, its control thread's, its pose threads' and
/// the test thread's.
struct Counters {
    server: &'static Counter,
    control: &'static Counter,
    pose: &'static Counter,
    client: &'static Counter,
}

impl Counters {
    fn all(&self) -> [&'static Counter; 4] {
        [self.server, self.control, self.pose, self.client]
    }
}

/// Warms up (connecting, stepping, discovering: all of which may allocate), then counts the
/// allocations over `MEASURED_STEPS` steps of every kind and wait strategy with `discoveries`
/// discovery requests through a persistent port spread among them, and `poses` pose solves
/// asked one after the other by a client on another thread meanwhile; checks the server's own
/// totals against what was sent.
fn measure(label: &str, counters: Counters, discoveries: usize, poses: usize) -> Window {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    for (named, counter) in [
        (&CONTROL_COUNTER, counters.control),
        (&POSE_COUNTER, counters.pose),
    ] {
        named.store(std::ptr::from_ref(counter).cast_mut(), Ordering::SeqCst);
    }
    let ns = Namespace::unique(label).unwrap();
    let config = server_config(&ns);
    let shutdown = AtomicBool::new(false);
    let (posed, go) = (AtomicU64::new(0), AtomicBool::new(false));
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        let server = scope.spawn(|| {
            THREAD_COUNTER.with(|c| c.set(Some(counters.server)));
            let server = Server::start(config);
            let _ = ready_tx.send(server.as_ref().err().map(|e| e.to_string()));
            server?.run(&shutdown)
        });
        let stop = StopOnDrop(&shutdown);
        let started = ready_rx.recv_timeout(Duration::from_secs(20));
        assert_eq!(started, Ok(None), "server start");

        let mut clients = Clients::connect(&ns);
        let mut discovery = Discovery::open(&ns);
        // Connected (and one solve answered) before the warm-up: a newcomer's listener makes
        // the serving thread's notifier update its connections (allocating) at its next
        // wake-up, and its first request the pose thread's server port.
        let poser = (poses > 0).then(|| {
            let (ns, posed, go, shutdown) = (&ns, &posed, &go, &shutdown);
            scope.spawn(move || pose(ns, poses, (posed, go, shutdown)))
        });
        while poses > 0 && posed.load(Ordering::SeqCst) == 0 {
            std::thread::sleep(Duration::from_millis(1));
        }
        for _ in 0..WARM_UP_STEPS {
            clients.step();
        }
        discovery.ask(true);
        discovery.ask(false);
        clients.describe();

        let ok_before = clients.ok;
        let before = counters.all().map(Counter::count);
        for counter in counters.all() {
            counter.window_open.store(true, Ordering::SeqCst);
        }
        clients.counted = Some(counters.client);
        go.store(true, Ordering::SeqCst);
        for i in 0..MEASURED_STEPS {
            if discoveries > 0 && i % (MEASURED_STEPS / discoveries) == 0 {
                discovery.ask((i / (MEASURED_STEPS / discoveries)).is_multiple_of(2));
            }
            clients.step();
        }
        clients.counted = None;
        // Every pose solve of the window answered before it closes; the posing client stays
        // until the server stops (its listener's departure would make the serving thread's
        // notifier update its connections, allocating, at its next wake-up).
        let all_posed = poses as u64 + u64::from(poses > 0);
        while posed.load(Ordering::SeqCst) < all_posed {
            assert!(
                !poser.as_ref().is_some_and(|p| p.is_finished()),
                "the poser failed"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        for counter in counters.all() {
            counter.window_open.store(false, Ordering::SeqCst);
        }
        let after = counters.all().map(Counter::count);
        let window = Window {
            server: after[0] - before[0],
            control: after[1] - before[1],
            pose: after[2] - before[2],
            client: after[3] - before[3],
            ok_steps: clients.ok - ok_before,
        };
        assert_eq!(
            posed.load(Ordering::SeqCst),
            poses as u64 + u64::from(poses > 0)
        );
        drop(stop);
        let reports: Vec<InstanceReport> = server.join().unwrap().unwrap();
        assert_eq!(reports[0].stats.ok(), clients.ok);
        assert_eq!(reports[0].stats.requests(), clients.ok + clients.refused);
        window
    })
}

/// One pose solve, then `poses` more once `go` is set, one after the other (each answer
/// counted in `posed`); then waits for `stop` (given up if `stop` comes first).
fn pose(ns: &Namespace, poses: usize, (posed, go, stop): (&AtomicU64, &AtomicBool, &AtomicBool)) {
    let options = ClientOptions {
        timeout: Duration::from_secs(5),
        wait: WaitStrategy::default(),
        iceoryx: Some(ns.config().clone()),
    };
    let mut client = Client::connect("left", options).unwrap();
    let robot = tr400();
    let chain = robot.chain();
    let target = chain.forward_kinematics(&Q, &mut ikd_model::ChainData::new(chain));
    let p = target.position;
    let req = ikd_client::pose_request([p.x, p.y, p.z], target.rotation_rows(), None).unwrap();
    let solve = |client: &mut Client| {
        let resp = client.ik(&req).unwrap();
        assert_eq!((resp.status, resp.converged), (status::OK, 1));
        posed.fetch_add(1, Ordering::SeqCst);
    };
    solve(&mut client);
    while !go.load(Ordering::SeqCst) {
        if stop.load(Ordering::Relaxed) {
            return;
        }
        std::thread::sleep(Duration::from_micros(100));
    }
    for _ in 0..poses {
        solve(&mut client);
    }
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The allocation claim of docs/performance.md: nothing on the server thread allocates while
/// it serves steps, whatever the request, the wait strategy or the client, and nothing in the
/// client library allocates for a step.
#[test]
fn a_step_allocates_nothing_in_the_server_or_the_client() {
    static SERVER: Counter = Counter::new();
    static CONTROL: Counter = Counter::new();
    static POSE: Counter = Counter::new();
    static CLIENT: Counter = Counter::new();
    let counters = Counters {
        server: &SERVER,
        control: &CONTROL,
        pose: &POSE,
        client: &CLIENT,
    };
    let window = measure("ikdalloc", counters, 0, 0);
    assert_eq!(
        window.server,
        0,
        "the server thread allocated {} times while answering {MEASURED_STEPS} steps; {}",
        window.server,
        SERVER.report()
    );
    assert_eq!(
        window.control,
        0,
        "the control thread allocated {} times while {MEASURED_STEPS} steps were answered; {}",
        window.control,
        CONTROL.report()
    );
    assert!(window.ok_steps > MEASURED_STEPS as u64 / 2);
    assert_eq!(
        window.client,
        0,
        "the clients allocated {} times in {} OK steps; {}",
        window.client,
        window.ok_steps,
        CLIENT.report()
    );
}

/// What iceoryx2 0.10 itself allocates per request-response request served: one `Arc` in
/// `Server::receive`, one `Rc` in `ActiveRequest::loan_uninit` (upstream issue
/// eclipse-iceoryx/iceoryx2#101). Discovery is served that way.
const ICEORYX2_ALLOCATIONS_PER_REQUEST: u64 = 2;

/// Discovery between steps costs the serving thread nothing (the control thread answers it),
/// and the control thread exactly iceoryx2's two allocations per request, never more (an
/// ikd-side allocation in answering it, or in its sweep) and never fewer (then iceoryx2
/// stopped allocating: discovery can be held to zero too).
#[test]
fn discovery_costs_the_server_only_iceoryx2s_allocations() {
    static SERVER: Counter = Counter::new();
    static CONTROL: Counter = Counter::new();
    static POSE: Counter = Counter::new();
    static CLIENT: Counter = Counter::new();
    let counters = Counters {
        server: &SERVER,
        control: &CONTROL,
        pose: &POSE,
        client: &CLIENT,
    };
    let window = measure("ikdallocd", counters, DISCOVERIES, 0);
    assert_eq!(
        window.server,
        0,
        "the server thread allocated {} times while answering {MEASURED_STEPS} steps, with \
         {DISCOVERIES} discovery requests answered meanwhile; {}",
        window.server,
        SERVER.report()
    );
    assert_eq!(
        window.control,
        ICEORYX2_ALLOCATIONS_PER_REQUEST * DISCOVERIES as u64,
        "the control thread allocated {} times while answering {DISCOVERIES} discovery \
         requests; {}",
        window.control,
        CONTROL.report()
    );
}

/// Pose solves in the window of the pose test, asked one after the other while the steps run.
const POSES: usize = 20;

/// Pose solves beside the steps cost the serving thread and the control thread nothing (they
/// arrive on a service only the pose threads listen to, and are solved there), and the pose
/// threads exactly iceoryx2's two allocations per request: nothing per solve of ikd's own (the
/// workers keep a workspace per instance), never fewer (then iceoryx2 stopped allocating).
#[test]
fn pose_solves_cost_the_serving_thread_nothing() {
    static SERVER: Counter = Counter::new();
    static CONTROL: Counter = Counter::new();
    static POSE: Counter = Counter::new();
    static CLIENT: Counter = Counter::new();
    let counters = Counters {
        server: &SERVER,
        control: &CONTROL,
        pose: &POSE,
        client: &CLIENT,
    };
    let window = measure("ikdallocp", counters, 0, POSES);
    assert_eq!(
        window.server,
        0,
        "the server thread allocated {} times while answering {MEASURED_STEPS} steps with \
         {POSES} pose solves meanwhile; {}",
        window.server,
        SERVER.report()
    );
    assert_eq!(
        window.control,
        0,
        "the control thread allocated {} times while pose solves ran; {}",
        window.control,
        CONTROL.report()
    );
    assert_eq!(
        window.pose,
        ICEORYX2_ALLOCATIONS_PER_REQUEST * POSES as u64,
        "the pose threads allocated {} times for {POSES} pose solves; {}",
        window.pose,
        POSE.report()
    );
}
