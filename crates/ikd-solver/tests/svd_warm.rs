//! The warm-started Jacobi SVD against faer's SVD, the reference: on smooth matrix paths of
//! every supported shape, on the awkward cases (rank-deficient, exactly singular, zero,
//! repeated and crossing singular values, sign flips, jumps, extreme scales), and as a property
//! over long random trajectories of every robot, through singularities, where the whole
//! `Solver::step` with the warm method must give faer's δq.
//!
//! Tolerances. Singular values: `|σᵢ − σᵢ*| ≤ 1e-12 · max(σᵢ*, σ₁*/100)`, i.e. 1e-12 relative
//! for every σᵢ ≥ σ₁/100 and 1e-14·σ₁ absolute below. A relative bound cannot hold for a
//! singular value that is zero up to rounding (the TR400 at q5 = π/2 has σ₅ ~ 1e-17): both SVDs
//! are backward stable, so by Weyl's inequality each is within ~k·ε·σ₁ ≈ 1e-15·σ₁ of the
//! truth, and that absolute floor is all two correct results can share. Factors: U and V
//! orthonormal and U Σ Vᵀ = A to 1e-14 (relative to σ₁). δq: 1e-10 relative.

mod common;

use common::*;
use faer::{Mat, MatRef};
use ikd_model::{ChainData, ChainSpec};
use ikd_profile::Robot;
use ikd_solver::{
    LambdaRule, Mode, Solver, StepInput, StepReport, StepSettings, Svd, SvdMethod, SvdStats,
    WeightRule,
};
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, TestCaseError};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

/// Largest |σᵢ − σᵢ*| allowed (see the module comment).
fn sigma_tolerance(reference: f64, largest: f64) -> f64 {
    1e-12 * reference.max(largest / 100.0)
}

/// Orthonormality of U and V, and U Σ Vᵀ = A, relative to σ₁.
const FACTOR_TOLERANCE: f64 = 1e-14;

/// Checks `svd` as a thin SVD of `a`, and its singular values against `reference`'s.
fn check_svd(svd: &Svd, reference: &Svd, a: MatRef<'_, f64>, context: &str) {
    let (m, n) = (a.nrows(), a.ncols());
    let k = m.min(n);
    let (u, s, v) = (svd.u(), svd.s(), svd.v());
    assert_eq!(
        (u.nrows(), u.ncols(), s.nrows(), v.nrows(), v.ncols()),
        (m, k, k, n, k)
    );
    let largest = reference.s()[0];
    for i in 0..k {
        assert!(s[i] >= 0.0, "{context}: σ{i} = {} < 0", s[i]);
        if i > 0 {
            assert!(s[i] <= s[i - 1], "{context}: σ not sorted: {s:?}");
        }
        let expected = reference.s()[i];
        assert!(
            (s[i] - expected).abs() <= sigma_tolerance(expected, largest),
            "{context}: σ{i} = {:e}, faer {expected:e} (Δ = {:e})",
            s[i],
            s[i] - expected
        );
    }
    let scale = largest.max(f64::MIN_POSITIVE);
    for (name, x) in [("U", u), ("V", v)] {
        let gram = x.transpose() * x;
        for i in 0..k {
            for j in 0..k {
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (gram[(i, j)] - expected).abs() <= FACTOR_TOLERANCE,
                    "{context}: {name}ᵀ{name}[{i},{j}] = {:e}",
                    gram[(i, j)]
                );
            }
        }
    }
    let rebuilt = u * Mat::from_fn(k, k, |i, j| if i == j { s[i] } else { 0.0 }) * v.transpose();
    for r in 0..m {
        for c in 0..n {
            assert!(
                (rebuilt[(r, c)] - a[(r, c)]).abs() <= FACTOR_TOLERANCE * scale,
                "{context}: UΣVᵀ[{r},{c}] = {:e}, A = {:e}",
                rebuilt[(r, c)],
                a[(r, c)]
            );
        }
    }
}

/// Decomposes `a` with both methods and checks the warm one.
fn compare(warm: &mut Svd, faer: &mut Svd, a: MatRef<'_, f64>, context: &str) {
    warm.compute(a).unwrap();
    faer.compute(a).unwrap();
    check_svd(warm, faer, a, context);
}

fn random_matrix(m: usize, n: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    Mat::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0))
}

/// The warm SVD in both builds of its kernel that matter on this CPU: the one it selects (with
/// FMA where it has it, other bits than the portable build's) and the portable one. Each is
/// checked against faer on its own.
fn warm_svds(m: usize, n: usize) -> [Svd; 2] {
    let mut portable = Svd::new(m, n, SvdMethod::Warm);
    portable.use_portable_kernel();
    [Svd::new(m, n, SvdMethod::Warm), portable]
}

/// Every shape the warm kernel takes: min(m, n) ≤ 6, max(m, n) ≤ 16, wide and tall.
fn shapes() -> Vec<(usize, usize)> {
    let mut shapes = Vec::new();
    for short in 1..=6 {
        for long in short..=16 {
            shapes.push((short, long));
            if long != short {
                shapes.push((long, short));
            }
        }
    }
    shapes
}

#[test]
fn warm_equals_faer_along_smooth_paths_of_every_shape() {
    let mut rng = rng(11);
    for (m, n) in shapes() {
        for mut warm in warm_svds(m, n) {
            let mut faer = Svd::new(m, n, SvdMethod::Faer);
            // A(t) = A₀ + t A₁ + t² A₂: singular values and vectors move smoothly, and cross.
            let [a0, a1, a2] = [(); 3].map(|_| random_matrix(m, n, &mut rng));
            for step in 0..200 {
                let t = step as f64 * 0.01;
                let a = &a0 + &a1 * t + &a2 * (t * t);
                compare(
                    &mut warm,
                    &mut faer,
                    a.as_ref(),
                    &format!("{m}×{n} step {step}"),
                );
            }
            let stats = warm.stats();
            assert_eq!(stats.cold, 1, "{m}×{n}: {stats:?}");
            assert_eq!(stats.fallbacks, 0, "{m}×{n}: {stats:?}");
            assert!(
                stats.sweeps <= 5 * stats.warm,
                "{m}×{n}: {:.2} sweeps per step",
                stats.sweeps as f64 / stats.warm as f64
            );
        }
    }
}

/// `U diag(σ) Vᵀ` with random orthogonal U (m×k), V (n×k).
fn with_singular_values(m: usize, n: usize, sigma: &[f64], rng: &mut ChaCha8Rng) -> Mat<f64> {
    let k = m.min(n);
    let u = random_matrix(m, m, rng).qr().compute_Q();
    let v = random_matrix(n, n, rng).qr().compute_Q();
    let s = Mat::from_fn(k, k, |i, j| if i == j { sigma[i] } else { 0.0 });
    u.subcols(0, k) * s * v.subcols(0, k).transpose()
}

#[test]
fn rank_deficient_zero_and_repeated_singular_values() {
    let mut rng = rng(12);
    for (m, n) in [
        (5, 5),
        (6, 6),
        (6, 7),
        (6, 16),
        (7, 6),
        (16, 6),
        (3, 5),
        (5, 3),
    ] {
        let k = m.min(n);
        for mut warm in warm_svds(m, n) {
            let mut faer = Svd::new(m, n, SvdMethod::Faer);
            let mut cases: Vec<(String, Mat<f64>)> = vec![
                ("zero".into(), Mat::zeros(m, n)),
                (
                    "identity-like".into(),
                    Mat::from_fn(m, n, |r, c| f64::from(u8::from(r == c))),
                ),
            ];
            for zeros in 1..k {
                let mut sigma: Vec<f64> = (0..k).map(|i| 2.0 - i as f64 * 0.1).collect();
                sigma[k - zeros..].fill(0.0);
                cases.push((
                    format!("rank {}", k - zeros),
                    with_singular_values(m, n, &sigma, &mut rng),
                ));
            }
            cases.push((
                "all σ equal".into(),
                with_singular_values(m, n, &vec![1.5; k], &mut rng),
            ));
            let mut pairs: Vec<f64> = (0..k).map(|i| 3.0 - (i / 2) as f64).collect();
            pairs.sort_by(|a, b| b.total_cmp(a));
            cases.push((
                "σ in equal pairs".into(),
                with_singular_values(m, n, &pairs, &mut rng),
            ));
            let mut zero_row = random_matrix(m, n, &mut rng);
            zero_row.row_mut(0).fill(0.0);
            cases.push(("zero row".into(), zero_row));
            let mut zero_col = random_matrix(m, n, &mut rng);
            zero_col.col_mut(n - 1).fill(0.0);
            cases.push(("zero column".into(), zero_col));
            // Each case is reached from the previous one (a jump) and then held and perturbed by
            // a tiny smooth drift, so that the warm start meets it from a close neighbour.
            let drift = random_matrix(m, n, &mut rng);
            for (name, a) in &cases {
                for step in 0..5 {
                    let moved = a + &drift * (1e-9 * step as f64);
                    let a = if step == 4 { a.clone() } else { moved };
                    compare(
                        &mut warm,
                        &mut faer,
                        a.as_ref(),
                        &format!("{m}×{n} {name} #{step}"),
                    );
                }
            }
            assert!(warm.stats().warm > 0, "{m}×{n}: {:?}", warm.stats());
        }
    }
}

#[test]
fn crossing_singular_values_swap_their_vectors() {
    let mut rng = rng(13);
    for (m, n) in [(5, 5), (6, 6), (6, 7), (7, 6)] {
        let k = m.min(n);
        let u = random_matrix(m, m, &mut rng).qr().compute_Q();
        let v = random_matrix(n, n, &mut rng).qr().compute_Q();
        for mut warm in warm_svds(m, n) {
            let mut faer = Svd::new(m, n, SvdMethod::Faer);
            // σ₁(t) falls from 3 to 1 while σ₂(t) rises from 1 to 3: they cross at t = 1/2, where
            // the vectors of the two largest singular values must swap places.
            let mut first_u = None;
            for step in 0..=100 {
                let t = step as f64 / 100.0;
                let mut sigma: Vec<f64> = (0..k).map(|i| 0.5 - 0.05 * i as f64).collect();
                sigma[0] = 3.0 - 2.0 * t;
                sigma[1] = 1.0 + 2.0 * t;
                let s = Mat::from_fn(k, k, |i, j| if i == j { sigma[i] } else { 0.0 });
                let a = u.subcols(0, k) * s * v.subcols(0, k).transpose();
                compare(
                    &mut warm,
                    &mut faer,
                    a.as_ref(),
                    &format!("{m}×{n} t = {t}"),
                );
                let u1 = warm.u().col(0).to_owned();
                if step == 0 {
                    first_u = Some(u1);
                } else if step == 100 {
                    // The final top vector is the initial second one, not the initial top one.
                    let first = first_u.as_ref().unwrap();
                    assert!(
                        (first.transpose() * &u1).abs() < 1e-10,
                        "{m}×{n}: top vector did not swap"
                    );
                    assert!((u.col(1).transpose() * &u1).abs() > 1.0 - 1e-10);
                }
            }
            assert_eq!(warm.stats().fallbacks, 0, "{m}×{n}: {:?}", warm.stats());
        }
    }
}

#[test]
fn sign_flips_and_permutations_between_steps() {
    let mut rng = rng(14);
    for (m, n) in [(5, 5), (6, 6), (6, 7), (7, 6), (3, 12)] {
        for mut warm in warm_svds(m, n) {
            let mut faer = Svd::new(m, n, SvdMethod::Faer);
            let a = random_matrix(m, n, &mut rng);
            let drift = random_matrix(m, n, &mut rng);
            for step in 0..60 {
                let mut b = &a + &drift * (0.002 * step as f64);
                match step % 4 {
                    // −A: every singular vector pair changes sign.
                    1 => b = -b,
                    // Rows swapped (U's rows permuted) or columns swapped (V's rows permuted).
                    2 => {
                        let first = b.row(0).to_owned();
                        let last = b.row(m - 1).to_owned();
                        b.row_mut(0).copy_from(&last);
                        b.row_mut(m - 1).copy_from(&first);
                    }
                    3 => {
                        let first = b.col(0).to_owned();
                        let last = b.col(n - 1).to_owned();
                        b.col_mut(0).copy_from(&last);
                        b.col_mut(n - 1).copy_from(&first);
                    }
                    _ => {}
                }
                compare(
                    &mut warm,
                    &mut faer,
                    b.as_ref(),
                    &format!("{m}×{n} step {step}"),
                );
            }
        }
    }
}

#[test]
fn jumps_are_exact_and_fall_back_when_the_sweep_bound_is_reached() {
    let mut rng = rng(15);
    let mut total = SvdStats::default();
    for (m, n) in [(5, 5), (6, 6), (6, 7), (6, 16), (16, 6)] {
        for mut warm in warm_svds(m, n) {
            let mut faer = Svd::new(m, n, SvdMethod::Faer);
            for step in 0..300 {
                // Ill-conditioned random matrices, a new one every step.
                let scales: Vec<f64> = (0..m)
                    .map(|_| 10f64.powf(rng.random_range(-6.0..0.0)))
                    .collect();
                let a = Mat::from_fn(m, n, |r, _| scales[r] * rng.random_range(-1.0..1.0));
                compare(
                    &mut warm,
                    &mut faer,
                    a.as_ref(),
                    &format!("{m}×{n} jump {step}"),
                );
            }
            total = total + warm.stats();
        }
    }
    // Each jump either converges within the sweep bound (and was checked above) or falls back;
    // five shapes, two builds.
    assert_eq!(total.cold, 2 * 5);
    assert_eq!(total.warm + total.fallbacks, 2 * 5 * 299);
    assert!(total.fallbacks > 0, "{total:?}");
}

#[test]
fn a_start_from_identity_is_exact_and_depends_on_the_matrix_alone() {
    let mut rng = rng(18);
    for (m, n) in shapes() {
        for mut warm in warm_svds(m, n) {
            let mut faer = Svd::new(m, n, SvdMethod::Faer);
            let first = random_matrix(m, n, &mut rng);
            let mut answers = Vec::new();
            // The same matrix after two unrelated histories: the same factors, bit for bit.
            for step in 0..2 {
                let other = random_matrix(m, n, &mut rng);
                warm.compute(other.as_ref()).unwrap();
                warm.start_from_identity();
                let before = warm.stats();
                compare(
                    &mut warm,
                    &mut faer,
                    first.as_ref(),
                    &format!("{m}×{n} from I, {step}"),
                );
                // By Jacobi, within its sweep bound.
                let after = warm.stats();
                let context = format!("{m}×{n}: {before:?} → {after:?}");
                assert_eq!(after.warm, before.warm + 1, "{context}");
                assert_eq!(after.fallbacks, before.fallbacks, "{context}");
                answers.push((
                    warm.u().to_owned(),
                    warm.s().to_owned(),
                    warm.v().to_owned(),
                ));
            }
            assert_eq!(answers[0], answers[1], "{m}×{n}");
        }
    }
}

#[test]
fn extreme_scales() {
    let mut rng = rng(16);
    for (m, n) in [(6, 6), (6, 7), (7, 6)] {
        let a = random_matrix(m, n, &mut rng);
        let drift = random_matrix(m, n, &mut rng);
        // (Not beyond: at 1e-300 faer's own result loses its accuracy to subnormal numbers.)
        for scale in [1e-150, 1e-20, 1e20, 1e150] {
            for mut warm in warm_svds(m, n) {
                let mut faer = Svd::new(m, n, SvdMethod::Faer);
                for step in 0..10 {
                    let b = (&a + &drift * (0.01 * step as f64)) * scale;
                    compare(
                        &mut warm,
                        &mut faer,
                        b.as_ref(),
                        &format!("{m}×{n} ×{scale:e}"),
                    );
                }
                assert_eq!(warm.stats().fallbacks, 0, "×{scale:e}: {:?}", warm.stats());
            }
        }
        // Entries near overflow: the kernel declines them and the answer is faer's, here its
        // NoConvergence error (faer does not take such matrices either).
        let mut warm = Svd::new(m, n, SvdMethod::Warm);
        let mut faer = Svd::new(m, n, SvdMethod::Faer);
        warm.compute(a.as_ref()).unwrap();
        let huge = &a * 1e305;
        assert_eq!(warm.compute(huge.as_ref()), faer.compute(huge.as_ref()));
        assert_eq!((warm.stats().cold, warm.stats().fallbacks), (1, 1));
    }
}

#[test]
fn shapes_beyond_the_kernel_always_use_faer() {
    let mut rng = rng(17);
    for (m, n) in [(7, 8), (6, 17), (17, 6)] {
        let mut warm = Svd::new(m, n, SvdMethod::Warm);
        let mut faer = Svd::new(m, n, SvdMethod::Faer);
        for _ in 0..3 {
            compare(
                &mut warm,
                &mut faer,
                random_matrix(m, n, &mut rng).as_ref(),
                "large",
            );
        }
        assert_eq!(
            warm.stats(),
            SvdStats {
                cold: 3,
                ..SvdStats::default()
            }
        );
    }
}

#[test]
fn the_same_matrix_again_keeps_its_factors_bit_for_bit() {
    let mut rng = rng(18);
    for (m, n) in [(5, 5), (6, 7), (7, 6)] {
        let mut warm = Svd::new(m, n, SvdMethod::Warm);
        let a = random_matrix(m, n, &mut rng);
        let b = &a + random_matrix(m, n, &mut rng) * 1e-3;
        // After faer's cold start, and after a warm decomposition.
        for x in [&a, &b] {
            warm.compute(x.as_ref()).unwrap();
            let (u, s, v) = (
                warm.u().to_owned(),
                warm.s().to_owned(),
                warm.v().to_owned(),
            );
            let sweeps = warm.stats().sweeps;
            warm.compute(x.as_ref()).unwrap();
            assert!(
                warm.u() == u.as_ref() && warm.s() == s.as_ref() && warm.v() == v.as_ref(),
                "{m}×{n}"
            );
            assert_eq!(warm.stats().sweeps, sweeps, "{m}×{n}: decomposed again");
        }
    }
}

#[test]
fn workspace_defaults_to_warm_and_switches() {
    let robot = profile("tr400");
    let solver = robot.solver();
    let mut ws = solver.workspace();
    assert_eq!(ws.svd_method(), SvdMethod::Warm);
    let dx = [0.001; 5];
    let mut reports = Vec::new();
    for q5 in [0.3, 0.31, 0.31] {
        let q = [0.0, -0.1, 0.1, -0.1, q5];
        let input = StepInput {
            q: &q,
            dx: &dx,
            dt: 0.01,
        };
        reports.push(*solver.step(&mut ws, &input, robot.defaults()).unwrap());
    }
    // One cold start, then warm; the repeated configuration gives the same step exactly.
    let stats = ws.svd_stats();
    assert_eq!((stats.cold, stats.warm, stats.fallbacks), (1, 2, 0));
    assert_eq!(reports[1], reports[2]);
    ws.set_svd_method(SvdMethod::Faer);
    assert_eq!(ws.svd_method(), SvdMethod::Faer);
    let q = [0.0, -0.1, 0.1, -0.1, 0.31];
    let input = StepInput {
        q: &q,
        dx: &dx,
        dt: 0.01,
    };
    let faer = *solver.step(&mut ws, &input, robot.defaults()).unwrap();
    assert_eq!((ws.svd_stats().cold, ws.svd_stats().warm), (2, 2));
    check_steps(&reports[2], &faer, ws.task_jacobian(), "tr400 q5 = 0.31");
}

// --- Robot trajectories -------------------------------------------------------------------

/// Every robot the solver serves: the profiles and fixtures of `all_robots`, and the
/// IRB 2000 from its bare URDF (full base task) while it has no profile.
fn robots() -> Vec<Robot> {
    let mut robots = all_robots();
    if !robots.iter().any(|r| r.name() == "irb2000") {
        let urdf = repo().join("robots/irb2000/irb2000.urdf");
        robots.push(Robot::from_urdf(&urdf, &ChainSpec::default()).unwrap());
    }
    robots
}

fn robot_named(name: &str) -> Robot {
    robots()
        .into_iter()
        .find(|r| r.name() == name)
        .unwrap_or_else(|| panic!("no robot {name}"))
}

/// The joint and the value where a robot's wrist is singular, which trajectories are made to
/// pass through and sometimes to stop exactly at.
fn singular_joint(robot: &Robot) -> Option<(usize, f64)> {
    match robot.name() {
        "tr400" => Some((4, FRAC_PI_2)),
        "irb2000" => Some((4, 0.0)),
        _ => None,
    }
}

/// Settings that make every step go through the weighted second decomposition near
/// singularities: region damping and a region weight on the last task row.
fn weighted_region(solver: &Solver) -> StepSettings {
    let mut variable = [false; 6];
    variable[solver.rows() - 1] = true;
    StepSettings {
        mode: Mode::Wdls,
        lambda: LambdaRule::Region { lambda_max: 0.05 },
        weights: WeightRule::Region {
            w_min: 0.05,
            variable,
        },
        epsilon: 0.1,
        sigma_hat: ikd_solver::SigmaHat::Exact,
        rank_tolerance: StepSettings::DEFAULT_RANK_TOLERANCE,
        redundancy: ikd_solver::Redundancy::NONE,
    }
}

/// A smooth joint path: `c_j + a_j sin(ω_j t + φ_j)` within each joint's range; the
/// singular joint (if any) swings through its singular value and, with a dead zone, dwells
/// exactly at it for a while on each pass (continuous, as a robot stopping at a singular pose);
/// `c` is redrawn at random steps: jumps to a new configuration.
struct Trajectory {
    centre: Vec<f64>,
    amplitude: Vec<f64>,
    omega: Vec<f64>,
    phase: Vec<f64>,
    singular: Option<(usize, f64)>,
    /// Fraction of the singular joint's sine wave spent exactly at the singular value.
    dwell: f64,
    jump_probability: f64,
}

impl Trajectory {
    fn new(solver: &Solver, singular: Option<(usize, f64)>, rng: &mut ChaCha8Rng) -> Self {
        let n = solver.joints();
        let mut t = Trajectory {
            centre: vec![0.0; n],
            amplitude: (0..n).map(|_| rng.random_range(0.05..0.6)).collect(),
            omega: (0..n).map(|_| rng.random_range(0.2..2.5)).collect(),
            phase: (0..n).map(|_| rng.random_range(0.0..2.0 * PI)).collect(),
            singular,
            dwell: if rng.random_bool(0.5) {
                rng.random_range(0.02..0.3)
            } else {
                0.0
            },
            jump_probability: if rng.random_bool(0.5) { 0.0 } else { 0.003 },
        };
        t.redraw_centre(solver, rng);
        t
    }

    fn redraw_centre(&mut self, solver: &Solver, rng: &mut ChaCha8Rng) {
        for (j, limit) in solver.limits().joints().iter().enumerate() {
            let (lo, hi) = limit.position.unwrap_or((-PI, PI));
            self.amplitude[j] = self.amplitude[j].min(0.2 * (hi - lo));
            let pad = self.amplitude[j] + 0.05 * (hi - lo);
            self.centre[j] = rng.random_range(lo + pad..hi - pad);
        }
        if let Some((joint, value)) = self.singular {
            self.centre[joint] = value;
            self.amplitude[joint] = self.amplitude[joint].min(0.4);
        }
    }

    fn at(&self, step: usize, dt: f64) -> Vec<f64> {
        let t = step as f64 * dt;
        (0..self.centre.len())
            .map(|j| {
                let wave = (self.omega[j] * t + self.phase[j]).sin();
                if self.singular.is_some_and(|(joint, _)| joint == j) {
                    // Exactly the singular value (centre + 0) while |wave| < dwell.
                    let outside = (wave.abs() - self.dwell).max(0.0) / (1.0 - self.dwell);
                    self.centre[j] + self.amplitude[j] * outside.copysign(wave)
                } else {
                    self.centre[j] + self.amplitude[j] * wave
                }
            })
            .collect()
    }
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().map(|x| x.abs()).fold(0.0, f64::max)
}

/// The same step with both methods: equal δq (1e-10 relative), λ², W and singular values.
/// `task_jacobian` is J, the matrix both steps weighted.
fn check_steps(
    warm: &StepReport,
    faer: &StepReport,
    task_jacobian: MatRef<'_, f64>,
    context: &str,
) {
    let scale = max_abs(faer.dq());
    assert!(
        max_abs_diff(warm.dq(), faer.dq()) <= 1e-10 * scale,
        "{context}: δq {:?} vs faer {:?}",
        warm.dq(),
        faer.dq()
    );
    // λ² (what δq depends on), not λ: λ = λmax √(1 − (σ̂/ε)²) has an infinite slope at the
    // region's boundary, where an ε-sized difference in σ̂ = σₘ is a large relative one in λ.
    // λ² = λmax²(1 − (σ̂/ε)²) has slope 2λmax²σ̂/ε² ≤ 0.05 in these settings, so σ̂'s rounding
    // (~1e-16 here) moves it by less than 1e-15.
    let (lw, lf) = (warm.lambda.powi(2), faer.lambda.powi(2));
    assert!(
        (lw - lf).abs() <= 1e-15,
        "{context}: λ² {lw:e} vs faer {lf:e}"
    );
    assert!(
        max_abs_diff(warm.weights(), faer.weights()) <= 1e-10,
        "{context}: W"
    );
    // The reported σ are those of W(σ̂)J, and W is not the same matrix on both sides: the weight
    // law w = w_min + (1 − w_min)(1 − √depth) has an infinite slope at the region's boundary too,
    // so just inside it σ̂'s rounding moves W by up to ~1e-12 (|dw/dσ̂| ~ 1e4 at depth 4e-7).
    // By Weyl's inequality the singular values of W_a J and W_b J differ by at most
    // ‖(W_a − W_b)J‖₂ ≤ ‖(W_a − W_b)J‖_F, which is added to the SVDs' own tolerance (and is 0
    // when the two W are equal).
    let weights_apart = weighting_difference(warm.weights(), faer.weights(), task_jacobian);
    let largest = faer.singular_values()[0];
    for (s, expected) in warm.singular_values().iter().zip(faer.singular_values()) {
        assert!(
            (s - expected).abs() <= sigma_tolerance(*expected, largest) + weights_apart,
            "{context}: σ {:?} vs faer {:?}",
            warm.singular_values(),
            faer.singular_values()
        );
    }
}

/// ‖(W_a − W_b) J‖_F for the row weights `a` and `b` of J.
fn weighting_difference(a: &[f64], b: &[f64], task_jacobian: MatRef<'_, f64>) -> f64 {
    let mut squares = 0.0;
    for r in 0..task_jacobian.nrows() {
        for c in 0..task_jacobian.ncols() {
            squares += ((a[r] - b[r]) * task_jacobian[(r, c)]).powi(2);
        }
    }
    squares.sqrt()
}

/// One trajectory of one robot: every step with both methods (and the bare SVD of J with both),
/// compared. Returns the warm side's statistics and how many fallbacks happened at steps that
/// were neither the first nor a jump (where the warm start has nothing close to start from).
fn run_trajectory(
    robot: &Robot,
    seed: u64,
    steps: usize,
    dt: f64,
    weighted: bool,
) -> (SvdStats, u64) {
    let solver = robot.solver();
    let (m, n) = (solver.rows(), solver.joints());
    let settings = if weighted {
        weighted_region(solver)
    } else {
        *robot.defaults()
    };
    let mut rng = rng(seed);
    let mut path = Trajectory::new(solver, singular_joint(robot), &mut rng);
    let mut warm_ws = solver.workspace();
    let mut faer_ws = solver.workspace();
    faer_ws.set_svd_method(SvdMethod::Faer);
    let mut warm_svd = Svd::new(m, n, SvdMethod::Warm);
    let mut faer_svd = Svd::new(m, n, SvdMethod::Faer);
    let mut unexpected = 0;
    for step in 0..steps {
        let jump = rng.random_bool(path.jump_probability);
        if jump {
            path.redraw_centre(solver, &mut rng);
        }
        let q = path.at(step, dt);
        let dx = random_vec(m, 0.01, &mut rng);
        let input = StepInput { q: &q, dx: &dx, dt };
        let context = format!("{} seed {seed} step {step} q {q:?}", robot.name());
        let before = warm_ws.svd_stats().fallbacks + warm_svd.stats().fallbacks;
        let warm = *solver.step(&mut warm_ws, &input, &settings).unwrap();
        let faer = *solver.step(&mut faer_ws, &input, &settings).unwrap();
        check_steps(&warm, &faer, warm_ws.task_jacobian(), &context);
        compare(
            &mut warm_svd,
            &mut faer_svd,
            warm_ws.task_jacobian(),
            &context,
        );
        let after = warm_ws.svd_stats().fallbacks + warm_svd.stats().fallbacks;
        if step > 0 && !jump {
            unexpected += after - before;
        }
    }
    (warm_ws.svd_stats() + warm_svd.stats(), unexpected)
}

/// Along long random trajectories of `robot`, through its singularities, with holds exactly at
/// them and occasional jumps, the warm method gives faer's SVD and faer's δq. Except at the
/// first step and at jumps, the warm start never needs the fallback: not through
/// singularities, holds, crossings or region entries.
fn trajectories_agree(
    robot: &str,
    seed: u64,
    steps: usize,
    fast: bool,
    weighted: bool,
) -> Result<(), TestCaseError> {
    let robot = robot_named(robot);
    let dt = if fast { 0.001 } else { 0.01 };
    let (stats, unexpected) = run_trajectory(&robot, seed, steps, dt, weighted);
    prop_assert!(stats.warm > 0);
    prop_assert_eq!(unexpected, 0, "{}: {:?}", robot.name(), stats);
    Ok(())
}

/// The tests each robot gets, in a module named after it: the trajectory property and the
/// fallback rates, one test per robot so that the robots run in parallel.
macro_rules! per_robot {
    ($($module:ident => $robot:literal),* $(,)?) => {
        /// Every robot of `robots()`, as the modules below name them.
        const PER_ROBOT: &[&str] = &[$($robot),*];

        $(mod $module {
            use super::*;

            #[test]
            fn fallback_rates() {
                fallback_rates_of($robot);
            }

            proptest! {
                // The failures proptest has found are kept beside this file and re-run first.
                // (Its default place is found from the crate's lib.rs or main.rs, which an
                // integration test has not.)
                #![proptest_config(ProptestConfig {
                    cases: 24,
                    failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
                        "tests/svd_warm.proptest-regressions"
                    ))),
                    ..ProptestConfig::default()
                })]

                #[test]
                fn trajectories_warm_equals_faer(
                    seed in any::<u64>(),
                    steps in 500usize..2500,
                    fast in any::<bool>(),
                    weighted in any::<bool>(),
                ) {
                    trajectories_agree($robot, seed, steps, fast, weighted)?;
                }
            }
        })*
    };
}

per_robot! {
    tr400 => "tr400",
    tr400_alpha => "tr400-alpha",
    tr400_v0 => "tr400-v0",
    irb2000 => "irb2000",
    arm7_continuous => "arm7_continuous",
    fixed_tool => "fixed_tool",
    panda => "panda",
}

#[test]
fn every_robot_has_its_tests() {
    let all = robots();
    let mut names: Vec<&str> = all.iter().map(|r| r.name()).collect();
    names.sort();
    let mut covered = PER_ROBOT.to_vec();
    covered.sort();
    assert_eq!(names, covered);
}

/// A case the property found: the TR400, weighted, at step 1136 just inside the region, where
/// the two methods' W differ by 2.4e-12 and so do the singular values of W(σ̂)J (the warm SVD's
/// are the exact ones to 1e-16, checked with 50-digit arithmetic).
#[test]
fn weighted_steps_just_inside_the_region_agree_up_to_their_weights() {
    let robot = robot_named("tr400");
    let (stats, unexpected) = run_trajectory(&robot, 13244479403403146638, 1137, 0.001, true);
    assert!(stats.warm > 0);
    assert_eq!(unexpected, 0, "{stats:?}");
}

/// Largest entry of |XᵀX − I| for a matrix X with orthonormal columns expected.
fn orthonormality_defect(x: MatRef<'_, f64>) -> f64 {
    let mut largest = 0.0f64;
    for i in 0..x.ncols() {
        for j in 0..=i {
            let dot: f64 = (0..x.nrows()).map(|r| x[(r, i)] * x[(r, j)]).sum();
            largest = largest.max((dot - if i == j { 1.0 } else { 0.0 }).abs());
        }
    }
    largest
}

/// The warm start carries Q from one decomposition to the next, and rounding moves QᵀQ away
/// from I a little in every solve: the kernel re-orthonormalises it once in a few solves
/// (measured here: 11–17.5 ε at worst with every 4th, 17–23.5 ε with every 8th). Over 10⁵ steps of the robots' paths,
/// through singularities, dwells at them and a few jumps, U and V must stay orthonormal to
/// `FACTOR_TOLERANCE` at every step, and σ must equal faer's wherever it is compared: the
/// kernel's re-orthonormalisation has to hold the drift for good, not just for the length of
/// the other tests' runs.
#[test]
fn factors_stay_orthonormal_over_long_runs() {
    const STEPS: usize = 100_000;
    let robots = robots();
    let per_robot = STEPS.div_ceil(robots.len());
    let (mut rng, mut jumps) = (rng(23), 0);
    for robot in &robots {
        let solver = robot.solver();
        let (m, n) = (solver.rows(), solver.joints());
        let mut path = Trajectory::new(solver, singular_joint(robot), &mut rng);
        path.jump_probability = 2e-4;
        path.dwell = 0.1;
        let mut data = ChainData::new(solver.chain());
        let mut geometric = Mat::zeros(6, n);
        let mut jacobian = Mat::zeros(m, n);
        for mut warm in warm_svds(m, n) {
            let mut faer = Svd::new(m, n, SvdMethod::Faer);
            let mut worst = 0.0f64;
            for step in 0..per_robot {
                if rng.random_bool(path.jump_probability) {
                    path.redraw_centre(solver, &mut rng);
                    jumps += 1;
                }
                let q = path.at(step, 0.01);
                solver.chain().jacobian(&q, &mut data, geometric.as_mut());
                let rotation = data.tip_pose().rotation;
                solver
                    .task()
                    .task_jacobian(geometric.as_ref(), &rotation, jacobian.as_mut());
                let context = format!("{} step {step} q {q:?}", robot.name());
                if step % 1000 == 0 {
                    compare(&mut warm, &mut faer, jacobian.as_ref(), &context);
                } else {
                    warm.compute(jacobian.as_ref()).unwrap();
                }
                let defect = orthonormality_defect(warm.u()).max(orthonormality_defect(warm.v()));
                assert!(
                    defect <= FACTOR_TOLERANCE,
                    "{context}: |XᵀX − I| = {defect:e}"
                );
                worst = worst.max(defect);
            }
            let stats = warm.stats();
            assert!(
                stats.warm > per_robot as u64 * 9 / 10,
                "{}: {stats:?}",
                robot.name()
            );
            println!(
                "{}: {per_robot} steps, largest |UᵀU − I|, |VᵀV − I| = {:.1} ε; {stats:?}",
                robot.name(),
                worst / f64::EPSILON
            );
        }
    }
    assert!(jumps > 0, "the runs are to include jumps");
}

/// Cold starts, fallbacks and sweeps on fixed trajectories (seeded, so the same every run on
/// one CPU), printed for the record (`cargo test --test svd_warm -- --nocapture fallback_rates`)
/// and bounded, which protects what makes the warm start worth having:
/// - each SVD instance starts cold once, at its first decomposition, and never again (two per
///   run: the workspace's W₀J, and the comparison's; W(σ̂)J starts from W₀J's vectors);
/// - the warm start falls back to faer rarely: measured at most 0.025 % of the decompositions
///   (at jumps to new configurations), bounded at 0.1 %;
/// - a warm decomposition costs few sweeps (its cost grows with them): measured 1.85–2.35 on
///   average with the second-order extrapolation (2.86–3.10 with a first-order one), bounded
///   at 3.
fn fallback_rates_of(robot: &str) {
    const SEEDS: u64 = 4;
    let robot = robot_named(robot);
    for (dt, weighted) in [(0.01, false), (0.001, false), (0.01, true)] {
        let mut total = SvdStats::default();
        for seed in 0..SEEDS {
            total = total + run_trajectory(&robot, 100 + seed, 2000, dt, weighted).0;
        }
        let decompositions = total.cold + total.warm + total.fallbacks;
        let sweeps_per_warm = total.sweeps as f64 / total.warm as f64;
        let fallback_rate = total.fallbacks as f64 / decompositions as f64;
        let case = format!(
            "{:<16} dt {dt:<5} {:<8}",
            robot.name(),
            if weighted { "weighted" } else { "defaults" }
        );
        println!(
            "{case}: {decompositions} SVDs, {sweeps_per_warm:.2} sweeps per warm one, \
             {} cold starts, {} fallbacks ({:.3} %)",
            total.cold,
            total.fallbacks,
            100.0 * fallback_rate
        );
        assert_eq!(total.cold, 2 * SEEDS, "{case}: {total:?}");
        assert!(fallback_rate <= 1e-3, "{case}: {total:?}");
        assert!(sweeps_per_warm <= 3.0, "{case}: {total:?}");
    }
}
