//! `Instance::handle`, the pure request → response function: every status, no panic on any
//! input, and no allocation at all, OK or refused.

use ikd_profile::Robot;
use ikd_service::Instance;
use ikd_solver::StepInput;
use ikd_wire::codes::{overrides, status};
use ikd_wire::{StepRequest, StepResponse, PROTOCOL_VERSION};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;

/// Counts the allocations of the current thread (tests run on several threads).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

fn tr400() -> Arc<Robot> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/tr400/profile.toml"
    );
    Arc::new(Robot::from_profile(std::path::Path::new(path)).unwrap())
}

const Q: [f64; 5] = [0.0, -0.1, 0.1, -0.1, std::f64::consts::FRAC_PI_2 - 0.4];
const DX: [f64; 5] = [0.0, 0.0, 0.0, 0.0007, 0.0017];

fn request(q: &[f64; 5]) -> StepRequest {
    let mut r = StepRequest::zeroed();
    r.version = PROTOCOL_VERSION;
    r.n_joints = 5;
    r.n_rows = 5;
    r.q[..5].copy_from_slice(q);
    r.dx[..5].copy_from_slice(&DX);
    r
}

#[test]
fn an_ok_step_equals_the_solver_and_echoes_seq() {
    let robot = tr400();
    let mut instance = Instance::new("left", Arc::clone(&robot));
    let mut ws = robot.solver().workspace();
    let mut resp = StepResponse::zeroed();
    let mut q = Q;
    for seq in 0..200 {
        let mut req = request(&q);
        req.seq = 1000 + seq;
        instance.handle(&req, &mut resp);
        assert_eq!(resp.status, status::OK, "{}", resp.detail_str());
        assert_eq!(
            (resp.seq, resp.instance_seq, resp.version),
            (req.seq, seq, PROTOCOL_VERSION)
        );
        let input = StepInput {
            q: &q,
            dx: &DX,
            dt: robot.dt(),
        };
        let expected = robot
            .solver()
            .step(&mut ws, &input, robot.defaults())
            .unwrap();
        assert_eq!(&ikd_codec::report_from_response(&resp), expected);
        q.iter_mut().zip(expected.dq()).for_each(|(qj, d)| *qj += d);
    }
}

#[test]
fn every_refusal_has_its_status_and_a_detail() {
    let mut instance = Instance::new("left", tr400());
    let good = request(&Q);
    let with = |f: fn(&mut StepRequest)| {
        let mut r = good;
        f(&mut r);
        r
    };
    let cases = [
        (
            with(|r| r.version = 7),
            status::BAD_VERSION,
            "request version 7",
        ),
        (with(|r| r.mode = 99), status::UNKNOWN_MODE, "mode 99"),
        (
            with(|r| r.n_joints = 17),
            status::WRONG_JOINT_COUNT,
            "n_joints is 17",
        ),
        (
            with(|r| r.n_rows = 0),
            status::WRONG_TASK_SIZE,
            "n_rows is 0",
        ),
        (
            with(|r| r.q[3] = f64::NAN),
            status::NON_FINITE,
            "q[3] is NaN",
        ),
        (
            with(|r| {
                r.overrides = overrides::WEIGHTS;
                r.weights[2] = f64::NEG_INFINITY
            }),
            status::NON_FINITE,
            "weights[2] is -inf",
        ),
        (
            with(|r| r.dt = f64::NAN),
            status::NON_FINITE,
            "dt is not finite (NaN)",
        ),
        (
            with(|r| {
                r.overrides = overrides::EPSILON;
                r.epsilon = -0.2
            }),
            status::INVALID_SETTING,
            "epsilon must be > 0, not -0.2",
        ),
        (
            with(|r| r.dt = -0.01),
            status::INVALID_SETTING,
            "dt must be > 0 seconds, not -0.01",
        ),
        (
            with(|r| r.overrides = 1 << 20),
            status::INVALID_SETTING,
            "override bits 0x100000 are not defined",
        ),
        (
            with(|r| {
                r.overrides = overrides::WEIGHTED;
                r.weighted_mask = 1 << 5
            }),
            status::INVALID_SETTING,
            "weighted_mask 0x20 names rows beyond the task's 5",
        ),
        (
            with(|r| {
                r.overrides = overrides::WEIGHTS;
                r.weights = [1e308; 6]
            }),
            status::INVALID_SETTING,
            "weights must be small enough",
        ),
        (
            with(|r| {
                r.overrides = overrides::WEIGHTS | overrides::W_MIN;
                r.w_min = 0.5
            }),
            status::INVALID_SETTING,
            "weights and w_min exclude each other",
        ),
        (
            with(|r| r.q[1] = -2.0),
            status::OUT_OF_RANGE,
            "q[1]=-2 is outside its range [-1.2, 1.2]",
        ),
    ];
    let count = cases.len() as u64;
    let mut resp = StepResponse::zeroed();
    for (req, code, detail) in cases {
        instance.handle(&req, &mut resp);
        assert_eq!(resp.status, code, "{}", resp.detail_str());
        assert!(
            resp.detail_str().contains(detail),
            "{:?} lacks {detail:?}",
            resp.detail_str()
        );
        assert_eq!(resp.dq, [0.0; 16], "a refusal carries no result");
    }
    assert_eq!(instance.stats().requests(), count);
    assert_eq!(instance.stats().ok(), 0);
    assert_eq!(instance.stats().with_status(status::NON_FINITE), 3);
}

/// A request with several faults gets the status of the first in protocol order
/// (docs/protocol.md): the wire checks, then the solver's counts, finiteness, settings
/// (conflicts, then domains), joint ranges.
#[test]
fn the_first_fault_in_protocol_order_decides_the_status() {
    let mut instance = Instance::new("left", tr400());
    let good = request(&Q);
    let with = |f: fn(&mut StepRequest)| {
        let mut r = good;
        f(&mut r);
        r
    };
    let cases = [
        (
            with(|r| {
                r.mode = 9;
                r.n_joints = 4;
            }),
            status::UNKNOWN_MODE,
        ),
        (
            with(|r| {
                r.n_joints = 4;
                r.overrides = 1 << 20;
            }),
            status::WRONG_JOINT_COUNT,
        ),
        (
            with(|r| {
                r.overrides = 1 << 20;
                r.q[0] = f64::NAN;
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.q[0] = f64::NAN;
                r.overrides = overrides::LAMBDA | overrides::LAMBDA_MAX;
            }),
            status::NON_FINITE,
        ),
        (
            with(|r| {
                r.overrides = overrides::LAMBDA | overrides::LAMBDA_MAX | overrides::EPSILON;
                r.epsilon = f64::INFINITY;
            }),
            status::NON_FINITE,
        ),
        (
            with(|r| {
                r.overrides = overrides::LAMBDA | overrides::LAMBDA_MAX;
                r.q[1] = -2.0;
            }),
            status::INVALID_SETTING,
        ),
        (
            with(|r| {
                r.overrides = overrides::LAMBDA;
                r.lambda = -1.0;
                r.q[1] = -2.0;
            }),
            status::INVALID_SETTING,
        ),
    ];
    let mut resp = StepResponse::zeroed();
    for (i, (req, code)) in cases.into_iter().enumerate() {
        instance.handle(&req, &mut resp);
        assert_eq!(resp.status, code, "case {i}: {}", resp.detail_str());
    }
}

#[test]
fn handling_allocates_nothing() {
    let mut instance = Instance::new("left", tr400());
    let mut resp = StepResponse::zeroed();
    let good = request(&Q);
    let mut bad = good;
    bad.q[4] = 9.0;
    let mut nan = good;
    nan.dx[0] = f64::NAN;
    let mut conflict = good;
    conflict.overrides = overrides::WEIGHTS | overrides::WEIGHTED;
    let mut huge = good;
    huge.overrides = overrides::WEIGHTS;
    huge.weights = [1e308; 6];
    instance.handle(&good, &mut resp); // the first step may size lazily-built state
    let before = allocations();
    for i in 0..10_000u64 {
        let req = match i % 8 {
            0 => &bad,
            1 => &nan,
            2 => &conflict,
            3 => &huge,
            _ => &good,
        };
        instance.handle(req, &mut resp);
        assert_ne!(resp.detail[0] == 0, i % 8 < 4, "a refusal has a detail");
    }
    assert_eq!(allocations() - before, 0);
    assert_eq!(instance.stats().ok(), 1 + 5_000);
}

#[test]
fn random_bytes_never_panic() {
    let mut instance = Instance::new("left", tr400());
    let mut resp = StepResponse::zeroed();
    let mut state = 0x243f_6a88_85a3_08d3u64;
    let size = std::mem::size_of::<StepRequest>();
    for _ in 0..50_000 {
        let mut bytes = vec![0u8; size];
        for b in bytes.iter_mut() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            *b = state as u8;
        }
        // Half the requests keep the header valid so that they reach the later checks.
        let mut req: StepRequest = unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast()) };
        if state.is_multiple_of(2) {
            req.version = PROTOCOL_VERSION;
            req.n_joints = 5;
            req.n_rows = 5;
            req.mode = (state % 4) as u32;
        }
        instance.handle(&req, &mut resp);
        assert_eq!(resp.seq, req.seq);
        assert_eq!(resp.detail.last(), Some(&0), "the detail is NUL-terminated");
    }
}

/// xorshift64: deterministic variety for the request generators below.
struct Bits(u64);

impl Bits {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn chance(&mut self, one_in: u64) -> bool {
        self.below(one_in) == 0
    }
}

/// The numbers that break arithmetic: signed zeros, subnormals, the edges of f64, NaN, the
/// infinities, and the ordinary values around them.
const EDGES: [f64; 22] = [
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1e-9,
    1e-3,
    0.05,
    0.5,
    1.0,
    1.5,
    std::f64::consts::FRAC_PI_2,
    3.2,
    -2.0,
    1e10,
    1e150,
    1e300,
    5e307,
    1.7e308,
    f64::MAX,
    f64::MIN,
    f64::INFINITY,
    f64::NAN,
];

/// A valid request with some fields replaced: by an edge value, by random bits (NaN
/// payloads, any exponent), or a near-valid count or code.
fn mutated(bits: &mut Bits) -> StepRequest {
    let mut r = request(&Q);
    let number = |bits: &mut Bits, x: &mut f64| match bits.below(8) {
        0 => *x = f64::from_bits(bits.next()),
        1..=4 => *x = EDGES[bits.below(EDGES.len() as u64) as usize],
        5 => *x = -EDGES[bits.below(EDGES.len() as u64) as usize],
        _ => *x *= 1.0 + (bits.below(1000) as f64 - 500.0) * 1e-3,
    };
    for x in r.q.iter_mut().chain(&mut r.dx).chain(&mut r.weights) {
        if bits.chance(6) {
            number(bits, x);
        }
    }
    for x in [
        &mut r.dt,
        &mut r.lambda,
        &mut r.lambda_max,
        &mut r.epsilon,
        &mut r.w_min,
    ] {
        if bits.chance(3) {
            number(bits, x);
        }
    }
    r.overrides = match bits.below(8) {
        0 => bits.next() as u32,
        1..=3 => bits.below(64) as u32,
        _ => 0,
    };
    r.weighted_mask = bits.below(64) as u32;
    r.mode = bits.below(5) as u32;
    r.wake = bits.below(4) as u32;
    if bits.chance(16) {
        r.n_joints = bits.below(20) as u32;
    }
    if bits.chance(16) {
        r.n_rows = bits.below(8) as u32;
    }
    r.seq = bits.next();
    r
}

/// The response's numbers that an ok status vouches for (the condition number may be +∞,
/// its value for a rank-deficient J̃).
fn result_numbers(resp: &StepResponse) -> impl Iterator<Item = f64> + '_ {
    let (n, m) = (resp.n_joints as usize, resp.n_rows as usize);
    let k = n.min(m);
    [resp.lambda, resp.sigma_hat, resp.velocity_scale]
        .into_iter()
        .chain(resp.dq[..n].iter().copied())
        .chain(resp.singular_values[..k].iter().copied())
        .chain(resp.weights[..m].iter().copied())
        .chain(resp.achieved_dx[..m].iter().copied())
        .chain(resp.task_error[..m].iter().copied())
        .chain(resp.degenerate_direction[..m].iter().copied())
}

/// Mutated requests, as a hostile or broken client sends them: none panics, every refusal
/// has a detail, and no response with status ok carries a NaN or an infinity. Enough of them
/// pass every check (about a tenth) that the ok path is exercised too.
#[test]
fn mutated_requests_never_pass_a_non_finite_number_as_ok() {
    let mut instance = Instance::new("left", tr400());
    let mut resp = StepResponse::zeroed();
    let mut bits = Bits(0x9e37_79b9_7f4a_7c15);
    let mut ok = 0;
    let cases = 40_000;
    for case in 0..cases {
        let req = mutated(&mut bits);
        instance.handle(&req, &mut resp);
        if resp.status == status::OK {
            ok += 1;
            assert!(
                result_numbers(&resp).all(f64::is_finite),
                "case {case}: ok with a non-finite number: {req:?} -> {resp:?}"
            );
            assert!(!resp.condition_number.is_nan(), "case {case}");
        } else {
            assert_ne!(resp.detail[0], 0, "case {case}: refusal without a detail");
        }
    }
    assert!(
        ok > cases / 20,
        "only {ok} of {cases} requests reached a step"
    );
}
