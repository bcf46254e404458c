//! The TR400 model (robots/tr400/tr400.urdf) has the paper's singularity structure: with the
//! task (lin x base, lin y base, lin z base, ang y tool, ang z tool) the 5×5 task Jacobian is
//! singular exactly at cos q5 = 0, det J ∝ cos q5, and the degenerate output direction is
//! u5 = (0, a, 0, ±√(1−a²), 0): a combination of y0 translation and ω_y rotation.

use faer::Mat;
use ikd_model::{load_chain, Chain, ChainData, ChainSpec, Component, Task};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;
use std::path::Path;

fn tr400() -> Chain {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/tr400/tr400.urdf");
    let spec = ChainSpec {
        base: Some("base_link".into()),
        tip: Some("tool0".into()),
    };
    load_chain(&path, &spec).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn paper_task() -> Task {
    let components = [
        "lin x base",
        "lin y base",
        "lin z base",
        "ang y tool",
        "ang z tool",
    ]
    .iter()
    .map(|c| Component::parse(c).unwrap())
    .collect();
    Task::new(components).unwrap()
}

struct Tr400 {
    chain: Chain,
    task: Task,
    data: ChainData,
    geometric: Mat<f64>,
}

impl Tr400 {
    fn new() -> Self {
        let chain = tr400();
        assert_eq!(chain.dof(), 5);
        let data = ChainData::new(&chain);
        Self {
            task: paper_task(),
            data,
            geometric: Mat::zeros(6, 5),
            chain,
        }
    }

    /// The 5×5 task Jacobian at q.
    fn task_jacobian(&mut self, q: &[f64; 5]) -> Mat<f64> {
        self.chain
            .jacobian(q, &mut self.data, self.geometric.as_mut());
        let rotation = self.data.tip_pose().rotation;
        let mut j = Mat::zeros(5, 5);
        self.task
            .task_jacobian(self.geometric.as_ref(), &rotation, j.as_mut());
        j
    }

    fn sigma_min(&mut self, q: &[f64; 5]) -> f64 {
        let s = self.task_jacobian(q).singular_values().unwrap();
        s.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// q1 anywhere in its range, q2, q3, q4 in ±0.5 (the middle of the workspace).
fn random_arm(rng: &mut ChaCha8Rng) -> [f64; 4] {
    [
        rng.random_range(-2.9..=2.9),
        rng.random_range(-0.5..=0.5),
        rng.random_range(-0.5..=0.5),
        rng.random_range(-0.5..=0.5),
    ]
}

fn with_q5(arm: [f64; 4], q5: f64) -> [f64; 5] {
    [arm[0], arm[1], arm[2], arm[3], q5]
}

/// The wrist's zero: at q4 = 0 the wrist is pitched by this about y against the forearm
/// (pointing 0.25 rad above it).
const WRIST_ZERO: f64 = -0.25;

/// Guard on the geometry: at q = 0 axis 2 is 0.30 m forward of axis 1 and 0.75 m up, the upper
/// arm (0.90 m) points up, the forearm (1.00 m) forward, and the wrist (0.12 m to axis 5, then
/// the tool 0.15 m along −axis 5) is pitched by the wrist zero.
#[test]
fn home_pose() {
    let chain = tr400();
    let mut data = ChainData::new(&chain);
    let pose = chain.forward_kinematics(&[0.0; 5], &mut data);
    let (s, c) = WRIST_ZERO.sin_cos();
    let expected = Vector3::new(
        0.30 + 1.00 + 0.12 * c - 0.15 * s,
        0.0,
        0.75 + 0.90 - 0.12 * s - 0.15 * c,
    );
    assert!(
        (pose.position - expected).norm() < 1e-12,
        "{}",
        pose.position
    );
    let pitched = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), WRIST_ZERO);
    assert!((pose.rotation - pitched.matrix()).norm() < 1e-12);
    let names: Vec<&str> = chain.variables().iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5"]
    );
}

#[test]
fn singular_exactly_at_cos_q5_zero() {
    let mut robot = Tr400::new();
    let mut rng = ChaCha8Rng::seed_from_u64(400);
    let mut worst_singular: f64 = 0.0;
    let mut best_regular = f64::INFINITY;
    for _ in 0..500 {
        let arm = random_arm(&mut rng);
        // At the singularity (both signs of q5 = ±π/2).
        for q5 in [FRAC_PI_2, -FRAC_PI_2] {
            let s = robot.sigma_min(&with_q5(arm, q5));
            worst_singular = worst_singular.max(s);
            assert!(s < 1e-9, "sigma_min {s:e} at q = {:?}", with_q5(arm, q5));
        }
        // Away from it: any q5 within limits with |cos q5| > 0.05.
        let q5 = loop {
            let q5: f64 = rng.random_range(-3.0..=3.0);
            if q5.cos().abs() > 0.05 {
                break q5;
            }
        };
        let s = robot.sigma_min(&with_q5(arm, q5));
        best_regular = best_regular.min(s);
        assert!(s > 1e-3, "sigma_min {s:e} at q = {:?}", with_q5(arm, q5));
        // Right at the edge of that band too.
        for q5 in [
            0.05f64.acos(),
            -(0.05f64.acos()),
            (-0.05f64).acos(),
            -((-0.05f64).acos()),
        ] {
            let s = robot.sigma_min(&with_q5(arm, q5));
            best_regular = best_regular.min(s);
            assert!(s > 1e-3, "sigma_min {s:e} at q = {:?}", with_q5(arm, q5));
        }
    }
    println!(
        "TR400: largest sigma_min at cos q5 = 0: {worst_singular:.3e}; \
         smallest sigma_min with |cos q5| >= 0.05: {best_regular:.3e}"
    );
}

#[test]
fn determinant_is_proportional_to_cos_q5() {
    let mut robot = Tr400::new();
    let mut rng = ChaCha8Rng::seed_from_u64(401);
    let mut smallest_ratio = f64::INFINITY;
    for _ in 0..100 {
        let arm = random_arm(&mut rng);
        // det / cos q5 over q5 (away from cos q5 = 0, where the ratio is 0/0).
        let reference = {
            let j = robot.task_jacobian(&with_q5(arm, 0.0));
            j.determinant()
        };
        smallest_ratio = smallest_ratio.min(reference.abs());
        assert!(
            reference.abs() > 1e-2,
            "det/cos q5 = {reference:e} nearly vanishes at arm {arm:?}"
        );
        for k in 0..=60 {
            let q5 = -3.0 + 0.1 * k as f64;
            let c = q5.cos();
            if c.abs() < 1e-3 {
                continue;
            }
            let det = robot.task_jacobian(&with_q5(arm, q5)).determinant();
            let ratio = det / c;
            assert!(
                (ratio - reference).abs() <= 1e-9 * reference.abs().max(1.0),
                "det/cos q5 = {ratio} at q5 = {q5}, {reference} at q5 = 0 (arm {arm:?})"
            );
        }
        // Through the singularity the determinant changes sign with cos q5, and the ratio
        // is continuous there.
        for side in [FRAC_PI_2, -FRAC_PI_2] {
            let delta = 1e-4;
            let below = robot
                .task_jacobian(&with_q5(arm, side - delta))
                .determinant();
            let at = robot.task_jacobian(&with_q5(arm, side)).determinant();
            let above = robot
                .task_jacobian(&with_q5(arm, side + delta))
                .determinant();
            assert!(below.signum() != above.signum(), "no sign change at {side}");
            assert!(at.abs() < 1e-12, "det = {at:e} at q5 = {side}");
            let (rb, ra) = (below / (side - delta).cos(), above / (side + delta).cos());
            assert!(
                (rb - reference).abs() < 1e-6 * reference.abs()
                    && (ra - reference).abs() < 1e-6 * reference.abs(),
                "ratio jumps across q5 = {side}: {rb} / {ra} vs {reference}"
            );
        }
    }
    println!(
        "TR400: smallest |det/cos q5| over the sampled arm configurations: {smallest_ratio:.4}"
    );
}

#[test]
fn degenerate_direction_at_the_paper_start_configuration() {
    let mut robot = Tr400::new();
    // The paper's start q(0) = (0, −0.1, 0.1, −0.1, π/2 − 0.4) with q5 moved to π/2.
    let q = [0.0, -0.1, 0.1, -0.1, FRAC_PI_2];
    let j = robot.task_jacobian(&q);
    let svd = j.svd().unwrap();
    let s = svd.S().column_vector();
    let last = (0..5)
        .min_by(|&a, &b| s[a].partial_cmp(&s[b]).unwrap())
        .unwrap();
    assert!(s[last] < 1e-9, "sigma_min = {:e}", s[last]);
    // Only one singular value vanishes.
    for i in (0..5).filter(|&i| i != last) {
        assert!(s[i] > 1e-2, "sigma_{i} = {:e} is small too", s[i]);
    }
    let u: Vec<f64> = (0..5).map(|r| svd.U()[(r, last)]).collect();
    for r in [0, 2, 4] {
        assert!(u[r].abs() < 1e-9, "u5[{r}] = {:e}, u5 = {u:?}", u[r]);
    }
    let a = u[1];
    assert!(a.abs() < 0.3, "|a| = {} is not small, u5 = {u:?}", a.abs());
    assert!(
        (u[3].abs() - (1.0 - a * a).sqrt()).abs() < 1e-12,
        "u5 = {u:?} is not (0, a, 0, ±√(1−a²), 0)"
    );
    // Closed form: uᵀJ = 0 on the q1 column gives a·r = b·(z0·x4), where r is the tool
    // point's horizontal distance from axis 1 (here its x, q1 = 0) and z0·x4 = −sin θ (x4,
    // the wrist's x axis, is pitched by θ = q2 + q3 + q4 + the wrist zero), so
    // |a| = |z0·x4| / √(r² + (z0·x4)²).
    let (q2, q3, q4) = (q[1], q[2], q[3]);
    let theta = q2 + q3 + q4 + WRIST_ZERO;
    let r =
        0.30 + 0.90 * q2.sin() + 1.00 * (q2 + q3).cos() + 0.12 * theta.cos() - 0.15 * theta.sin();
    let tilt = -theta.sin();
    let predicted = tilt.abs() / (r * r + tilt * tilt).sqrt();
    assert!(
        (a.abs() - predicted).abs() < 1e-9,
        "|a| = {} but the closed form gives {predicted}",
        a.abs()
    );
    println!(
        "TR400 at q = {q:?}: sigma = {:?}, u5 = {u:?}, |a| = {:.6} (closed form {predicted:.6})",
        (0..5).map(|i| s[i]).collect::<Vec<_>>(),
        a.abs()
    );
}
