//! The exported functions against a real server (in this process, on its own thread, in a
//! private namespace): a step through the C ABI allocates nothing on the calling thread, and
//! bad input of every kind is an error code with a message, never a crash.
//!
//! The allocator counts only the allocations of a thread that flagged itself, so the server
//! thread and the other tests of this binary do not count.

use crate::*;
use client::Namespace;
use ikd_service::{InstanceSpec, ServeConfig, Server};
use ikd_wire::{InstanceInfo, PoseRequest, PoseResponse, StepRequest, StepResponse};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CStr, CString};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

struct Counting;

thread_local! {
    /// `Some(n)`: this thread counts its allocations, `n` so far.
    static COUNT: Cell<Option<u64>> = const { Cell::new(None) };
}

impl Counting {
    fn note(&self) {
        let _ = COUNT.try_with(|c| c.set(c.get().map(|n| n + 1)));
    }
}

unsafe impl GlobalAlloc for Counting {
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
static GLOBAL: Counting = Counting;

/// The allocations `f` makes on this thread.
fn allocations_of<T>(f: impl FnOnce() -> T) -> (T, u64) {
    COUNT.with(|c| c.set(Some(0)));
    let out = f();
    let n = COUNT.with(|c| c.replace(None)).unwrap_or(0);
    (out, n)
}

const Q: [f64; 5] = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.4];
const DX: [f64; 5] = [0.0, 0.0, 0.0, 0.0007, 0.0017];

/// Runs `test` against a server of one `tr400` instance, with the options (and the C string
/// they point to) of its namespace.
fn with_server(label: &str, test: impl FnOnce(&ikd_options)) {
    let ns = Namespace::unique(label).unwrap();
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/tr400/profile.toml"
    );
    let robot = ikd_profile::Robot::from_profile(std::path::Path::new(profile)).unwrap();
    let mut config = ServeConfig::new(vec![InstanceSpec {
        name: "tr400".into(),
        robot: Arc::new(robot),
    }]);
    config.iceoryx = Some(ns.config().clone());
    let shutdown = AtomicBool::new(false);
    let path = CString::new(ns.config_file().to_str().unwrap()).unwrap();
    let mut options = std::mem::MaybeUninit::uninit();
    unsafe { ikd_options_default(options.as_mut_ptr()) };
    let mut options = unsafe { options.assume_init() };
    options.iceoryx_config = path.as_ptr();
    options.timeout_us = 2_000_000;
    std::thread::scope(|scope| {
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let shutdown = &shutdown;
        scope.spawn(move || {
            let server = Server::start(config);
            let _ = ready_tx.send(server.as_ref().err().map(|e| e.to_string()));
            if let Ok(server) = server {
                let _ = server.run(shutdown);
            }
        });
        let started = ready_rx.recv_timeout(Duration::from_secs(20));
        assert_eq!(started, Ok(None), "server start");
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| test(&options)));
        shutdown.store(true, Ordering::SeqCst);
        if let Err(panic) = outcome {
            std::panic::resume_unwind(panic);
        }
    });
}

fn connect(options: &ikd_options) -> *mut ikd_client {
    let mut handle = std::ptr::null_mut();
    let code = unsafe { ikd_client_connect(text("tr400").as_ptr(), options, &mut handle) };
    assert_eq!(code, ikd_error::IKD_OK, "{}", last_message());
    assert!(!handle.is_null());
    handle
}

fn text(s: &str) -> CString {
    CString::new(s).unwrap()
}

fn last_message() -> String {
    unsafe { CStr::from_ptr(ikd_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

fn message(handle: *const ikd_client) -> String {
    unsafe { CStr::from_ptr(ikd_client_error_message(handle)) }
        .to_string_lossy()
        .into_owned()
}

fn request(q: &[f64], dx: &[f64]) -> StepRequest {
    let mut req = StepRequest::zeroed();
    let code =
        unsafe { ikd_step_request_init(&mut req, q.as_ptr(), q.len(), dx.as_ptr(), dx.len()) };
    assert_eq!(code, ikd_error::IKD_OK, "{}", last_message());
    req
}

#[test]
fn a_step_through_the_c_abi_allocates_nothing() {
    with_server("ikdcalloc", |options| {
        let handle = connect(options);
        let req = request(&Q, &DX);
        let mut resp = StepResponse::zeroed();
        // Warm-up: the first steps may still set up iceoryx2's connections.
        for _ in 0..20 {
            assert_eq!(
                unsafe { ikd_client_step(handle, &req, &mut resp) },
                ikd_error::IKD_OK
            );
        }
        let (codes, allocations) = allocations_of(|| {
            (0..500)
                .map(|_| unsafe { ikd_client_step(handle, &req, &mut resp) })
                .filter(|&c| c != ikd_error::IKD_OK)
                .count()
        });
        assert_eq!(codes, 0, "every step answered: {}", message(handle));
        assert_eq!(allocations, 0, "allocations in 500 steps through the C ABI");
        assert_eq!(resp.n_joints, 5);
        assert!(resp.dq[..5].iter().any(|&v| v != 0.0));
        unsafe { ikd_client_destroy(handle) };
    });
}

#[test]
fn bad_input_is_an_error_code_with_a_message() {
    with_server("ikdcbad", |options| {
        let handle = connect(options);
        let mut resp = StepResponse::zeroed();
        let step = |req: &StepRequest, resp: &mut StepResponse| unsafe {
            ikd_client_step(handle, req, resp)
        };
        let wrong_count = request(&Q[..4], &DX);
        assert_eq!(
            step(&wrong_count, &mut resp),
            ikd_error::IKD_ERR_WRONG_JOINT_COUNT
        );
        assert!(message(handle).contains("joint"), "{}", message(handle));
        let mut nan = Q;
        nan[2] = f64::NAN;
        assert_eq!(
            step(&request(&nan, &DX), &mut resp),
            ikd_error::IKD_ERR_NON_FINITE
        );
        let mut conflicting = request(&Q, &DX);
        conflicting.overrides = IKD_OVERRIDE_LAMBDA | IKD_OVERRIDE_LAMBDA_MAX;
        assert_eq!(
            step(&conflicting, &mut resp),
            ikd_error::IKD_ERR_INVALID_SETTING
        );
        let req = request(&Q, &DX);
        let null = unsafe { ikd_client_step(handle, std::ptr::null(), &mut resp) };
        assert_eq!(null, ikd_error::IKD_ERR_NULL);
        assert!(message(handle).contains("request"), "{}", message(handle));
        let null = unsafe { ikd_client_step(handle, &req, std::ptr::null_mut()) };
        assert_eq!(null, ikd_error::IKD_ERR_NULL);
        let misaligned = unsafe { (&raw const req).cast::<u8>().add(1).cast::<StepRequest>() };
        let code = unsafe { ikd_client_step(handle, misaligned, &mut resp) };
        assert_eq!(code, ikd_error::IKD_ERR_NULL);
        let no_handle = unsafe { ikd_client_step(std::ptr::null_mut(), &req, &mut resp) };
        assert_eq!(no_handle, ikd_error::IKD_ERR_NULL);
        assert!(last_message().contains("handle"), "{}", last_message());
        // The handle still steps after all of that.
        assert_eq!(step(&req, &mut resp), ikd_error::IKD_OK);

        let mut info = InstanceInfo::zeroed();
        assert_eq!(
            unsafe { ikd_client_describe(handle, &mut info) },
            ikd_error::IKD_OK
        );
        assert_eq!((info.n_joints, info.n_rows, info.rate_hz), (5, 5, 100.0));
        assert_eq!(info.name_str(), "tr400");
        let label = unsafe { CStr::from_ptr(ikd_task_label(info.task[4])) };
        assert_eq!(label.to_str(), Ok("ang z tool"));
        assert!(ikd_task_label(0).is_null());
        let mut count = 0;
        let listed = unsafe { ikd_list_instances(options, std::ptr::null_mut(), 0, &mut count) };
        assert_eq!((listed, count), (ikd_error::IKD_OK, 1));

        // A pose solve for the pose a step's q reaches (any reachable pose converges).
        let (position, rotation) = ([1.374309, 0.0, 1.545746], tip_rotation_at_q());
        let mut pose = PoseRequest::zeroed();
        let init = unsafe {
            ikd_pose_request_init(
                &mut pose,
                position.as_ptr(),
                rotation.as_ptr(),
                Q.as_ptr(),
                5,
            )
        };
        assert_eq!(init, ikd_error::IKD_OK, "{}", last_message());
        let mut answer = PoseResponse::zeroed();
        let solved = unsafe { ikd_client_ik(handle, &pose, &mut answer) };
        assert_eq!(solved, ikd_error::IKD_OK, "{}", message(handle));
        assert_eq!(answer.n_joints, 5);
        pose.position[0] = f64::INFINITY;
        let refused = unsafe { ikd_client_ik(handle, &pose, &mut answer) };
        assert_eq!(
            refused,
            ikd_error::IKD_ERR_NON_FINITE,
            "{}",
            message(handle)
        );
        unsafe { ikd_client_destroy(handle) };
    });
}

/// The TR400's tip rotation at `Q` (`ikd fk tr400 --q 0,-0.1,0.1,-0.1,1.1708`).
fn tip_rotation_at_q() -> [f64; 9] {
    [
        0.365806, -0.865221, -0.342898, 0.921062, 0.389415, 0.0, 0.133530, -0.315830, 0.939373,
    ]
}

#[test]
fn calls_without_a_server_or_with_bad_arguments_fail_cleanly() {
    let ns = Namespace::unique("ikdcnone").unwrap();
    let path = CString::new(ns.config_file().to_str().unwrap()).unwrap();
    let mut options = std::mem::MaybeUninit::uninit();
    unsafe { ikd_options_default(options.as_mut_ptr()) };
    let mut options = unsafe { options.assume_init() };
    assert_eq!(
        (options.timeout_us, options.wait),
        (500_000, IKD_WAIT_HYBRID)
    );
    options.iceoryx_config = path.as_ptr();
    let mut handle = std::ptr::dangling_mut();
    let connect = |name: &str, options: &ikd_options, out: *mut *mut ikd_client| unsafe {
        ikd_client_connect(text(name).as_ptr(), options, out)
    };
    assert_eq!(
        connect("tr400", &options, &mut handle),
        ikd_error::IKD_ERR_NO_SERVER
    );
    assert!(handle.is_null(), "no handle on failure");
    assert!(last_message().contains("no server"), "{}", last_message());
    assert_eq!(
        connect("not/a name", &options, &mut handle),
        ikd_error::IKD_ERR_NO_SERVER
    );
    assert!(last_message().contains("invalid"), "{}", last_message());
    assert_eq!(
        connect("tr400", &options, std::ptr::null_mut()),
        ikd_error::IKD_ERR_NULL
    );
    let not_utf8 = CString::new(b"tr\xff".to_vec()).unwrap();
    let code = unsafe { ikd_client_connect(not_utf8.as_ptr(), &options, &mut handle) };
    assert_eq!(code, ikd_error::IKD_ERR_INVALID_ARGUMENT);
    let mut bad = options;
    bad.wait = 7;
    assert_eq!(
        connect("tr400", &bad, &mut handle),
        ikd_error::IKD_ERR_INVALID_ARGUMENT
    );
    bad = options;
    bad.timeout_us = 0;
    assert_eq!(
        connect("tr400", &bad, &mut handle),
        ikd_error::IKD_ERR_INVALID_ARGUMENT
    );
    bad = options;
    let missing = text("/nonexistent/iceoryx2.toml");
    bad.iceoryx_config = missing.as_ptr();
    assert_eq!(
        connect("tr400", &bad, &mut handle),
        ikd_error::IKD_ERR_CONFIG
    );
    let big = [0.0; 17];
    let mut req = StepRequest::zeroed();
    let too_large =
        unsafe { ikd_step_request_init(&mut req, big.as_ptr(), 17, DX.as_ptr(), DX.len()) };
    assert_eq!(too_large, ikd_error::IKD_ERR_TOO_LARGE);
    let null_q = unsafe { ikd_step_request_init(&mut req, std::ptr::null(), 5, DX.as_ptr(), 5) };
    assert_eq!(null_q, ikd_error::IKD_ERR_NULL);
    let mut pose = PoseRequest::zeroed();
    let seed_too_large =
        unsafe { ikd_pose_request_init(&mut pose, big.as_ptr(), big.as_ptr(), big.as_ptr(), 17) };
    assert_eq!(seed_too_large, ikd_error::IKD_ERR_TOO_LARGE);
    let mut count = 0;
    let listed = unsafe { ikd_list_instances(&options, std::ptr::null_mut(), 4, &mut count) };
    assert_eq!(listed, ikd_error::IKD_ERR_NULL, "out NULL with a capacity");
    // Functions taking a handle accept NULL without crashing.
    unsafe { ikd_client_destroy(std::ptr::null_mut()) };
    assert_eq!(
        unsafe { CStr::from_ptr(ikd_client_error_message(std::ptr::null())) }.to_str(),
        Ok("")
    );
    unsafe { ikd_options_default(std::ptr::null_mut()) };
}

#[test]
fn a_handle_refuses_calls_from_another_thread() {
    with_server("ikdcthread", |options| {
        let handle = connect(options);
        let req = request(&Q, &DX);
        let address = handle as usize;
        std::thread::spawn(move || {
            let handle = address as *mut ikd_client;
            let mut resp = StepResponse::zeroed();
            let code = unsafe { ikd_client_step(handle, &req, &mut resp) };
            assert_eq!(code, ikd_error::IKD_ERR_WRONG_THREAD);
            assert!(last_message().contains("thread"), "{}", last_message());
            // Not freed from here either (it would drop single-threaded state elsewhere).
            unsafe { ikd_client_destroy(handle) };
            assert!(last_message().contains("thread"), "{}", last_message());
        })
        .join()
        .unwrap();
        let mut resp = StepResponse::zeroed();
        assert_eq!(
            unsafe { ikd_client_step(handle, &req, &mut resp) },
            ikd_error::IKD_OK,
            "{}",
            message(handle)
        );
        unsafe { ikd_client_destroy(handle) };
    });
}
