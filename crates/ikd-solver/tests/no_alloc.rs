//! After set-up, a step allocates nothing: proven with a counting global allocator.

mod common;

use common::*;
use ikd_solver::StepInput;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATED: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATED.fetch_add(layout.size(), Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATED.fetch_add(new_size, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ten_thousand_steps_allocate_nothing() {
    for robot in all_robots() {
        let solver = robot.solver();
        let mut ws = solver.workspace();
        let mut rng = rng(7);
        // Inputs prepared before counting; the walk passes through the region and the limits.
        let inputs: Vec<(Vec<f64>, Vec<f64>)> = (0..100)
            .map(|_| {
                (
                    random_q(solver, &mut rng),
                    random_vec(solver.rows(), 0.05, &mut rng),
                )
            })
            .collect();
        let settings = *robot.defaults();
        let before = ALLOCATED.load(Ordering::SeqCst);
        let mut checksum = 0.0;
        for i in 0..10_000 {
            let (q, dx) = &inputs[i % inputs.len()];
            let report = solver
                .step(&mut ws, &StepInput { q, dx, dt: 0.01 }, &settings)
                .unwrap();
            checksum += report.dq[0];
        }
        let allocated = ALLOCATED.load(Ordering::SeqCst) - before;
        assert_eq!(
            allocated,
            0,
            "{}: 10⁴ steps allocated {allocated} bytes",
            robot.name()
        );
        assert!(checksum.is_finite());
    }
}
