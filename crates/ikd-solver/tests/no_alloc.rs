//! After set-up, a step allocates nothing, whether run by `Solver::step` or stage by stage:
//! proven with a counting global allocator.
//!
//! The count is per thread: the test harness's own thread allocates while a test runs (it
//! books the running test in a map), which is no allocation of the step's.

mod common;

use common::*;
use ikd_solver::{Solver, StepReport, StepSettings, SvdMethod, Workspace};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Bytes this thread has asked for (const-initialised and without a destructor, so
    /// reading it from the allocator allocates nothing itself).
    static ALLOCATED: Cell<usize> = const { Cell::new(0) };
}

fn count(bytes: usize) {
    ALLOCATED.with(|a| a.set(a.get() + bytes));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Both SVD methods: the warm one (whose factors stay in the Jacobi kernel, its AVX build on
/// a CPU that has it) and faer's every step (factors in faer's matrices).
#[test]
fn ten_thousand_steps_allocate_nothing() {
    ten_thousand_allocate_nothing("steps", step);
}

/// The same for the public stages called one by one, as the benchmark calls them.
#[test]
fn ten_thousand_staged_steps_allocate_nothing() {
    ten_thousand_allocate_nothing("staged steps", staged_step);
}

type StepFn = fn(&Solver, &mut Workspace, &[f64], &[f64], &StepSettings) -> StepReport;

/// 10⁴ runs of `run` on every robot with both SVD methods allocate no byte.
fn ten_thousand_allocate_nothing(what: &str, run: StepFn) {
    for robot in all_robots() {
        for method in [SvdMethod::Warm, SvdMethod::Faer] {
            let solver = robot.solver();
            let mut ws = solver.workspace();
            ws.set_svd_method(method);
            let mut rng = rng(7);
            // Inputs prepared before counting; the walk passes through the region and the
            // limits.
            let inputs: Vec<(Vec<f64>, Vec<f64>)> = (0..100)
                .map(|_| random_input(solver, 0.05, &mut rng))
                .collect();
            let settings = *robot.defaults();
            let before = ALLOCATED.with(Cell::get);
            let mut checksum = 0.0;
            for i in 0..10_000 {
                let (q, dx) = &inputs[i % inputs.len()];
                let report = run(solver, &mut ws, q, dx, &settings);
                checksum += report.dq[0];
            }
            let allocated = ALLOCATED.with(Cell::get) - before;
            assert_eq!(
                allocated,
                0,
                "{} ({method:?}): 10⁴ {what} allocated {allocated} bytes",
                robot.name()
            );
            assert!(checksum.is_finite());
        }
    }
}

/// Pose solves allocate nothing after set-up either: every robot, targets reached and
/// targets out of reach (which spend their restarts).
#[test]
fn pose_solves_allocate_nothing() {
    use ikd_model::ChainData;
    use ikd_solver::{PoseOptions, PoseRequest};
    for robot in all_robots() {
        let solver = robot.solver();
        let mut ws = solver.pose_workspace();
        let mut data = ChainData::new(solver.chain());
        let mut rng = rng(9);
        let mut targets: Vec<_> = (0..50)
            .map(|_| {
                solver
                    .chain()
                    .forward_kinematics(&random_q(solver, &mut rng), &mut data)
            })
            .collect();
        let mut far = targets[0];
        far.position.x += 100.0;
        targets.push(far);
        let options = PoseOptions {
            max_restarts: 5,
            ..PoseOptions::DEFAULT
        };
        let settings = *robot.defaults();
        let before = ALLOCATED.with(Cell::get);
        let mut converged = 0;
        for target in &targets {
            let request = PoseRequest {
                target,
                seed: None,
                options,
            };
            converged += usize::from(
                solver
                    .solve_pose(&mut ws, &request, &settings)
                    .unwrap()
                    .converged(),
            );
        }
        let allocated = ALLOCATED.with(Cell::get) - before;
        assert_eq!(
            allocated,
            0,
            "{}: 51 pose solves allocated {allocated} bytes",
            robot.name()
        );
        assert!(converged > 0);
    }
}
