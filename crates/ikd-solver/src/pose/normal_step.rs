//! Pose IK's iteration step through the normal equations ([`crate::normal`]) instead of the
//! SVD, where that gives the same δq: the SVD is half an iteration's instructions (a one-sided
//! Jacobi of W₀J and, in the region, of W(σ̂)J), the factorisations a few hundred.
//!
//! Two things have to be known without the SVD. σ̂: an exact σ̂ (the smallest singular value of
//! W₀JD) is certified at or above ε when W₀JD (W₀JD)ᵀ − ε²I has a Cholesky factorisation, and
//! then λ and W are the outside ones whatever its value; below ε its value sets λ and W, and
//! it is the square root of the Gram matrix's smallest eigenvalue
//! ([`NormalEquations::smallest_eigenvalue`](crate::normal::NormalEquations::smallest_eigenvalue)).
//! A structural σ̂ (|cos qⱼ|) needs no decomposition. And the
//! conditioning: the normal equations square the condition number, so they are used only
//! where the smallest eigenvalue of Ã Ãᵀ + λ²I is certified above its trace over
//! [`NORMAL_CONDITION_LIMIT`] (implied by the certificate of σ̂ ≥ ε, or by another shifted
//! factorisation). Elsewhere — near a singularity with little damping, joints taken out of a
//! square Jacobian, a task with more rows than joints — the iteration runs the SVD as before.

use super::PoseWorkspace;
use crate::{Policy, SigmaHat, Solver, StepSettings, MAX_JOINTS, MAX_TASK_ROWS};

/// The largest condition number of Ã Ãᵀ + λ²I with which an iteration solves the normal
/// equations: their solution is then within about 1e-8 (relative) of the SVD form's, well
/// inside what a search step needs (the iterations' SVD itself converges to 1e-5,
/// [`super::SVD_TOLERANCE`]).
pub const NORMAL_CONDITION_LIMIT: f64 = 1e8;

impl Solver {
    /// The iteration's δq for δx = `ws.error` at `ws.accepted` (J evaluated there, locked
    /// joints' columns zeroed) into `ws.step`'s report (`dq_task`, `dq_null`, `dq`), as
    /// [`Solver::solve`] would write it from the SVD of the same matrix with the policy
    /// faded by `fade`. Returns false, having written nothing, where the SVD has to decide.
    pub(super) fn step_by_normal_equations(
        &self,
        ws: &mut PoseWorkspace,
        settings: &StepSettings,
        fade: f64,
    ) -> bool {
        let (m, n) = (self.rows(), self.joints());
        if m > n {
            return false;
        }
        let jacobian = ws.step.task_jacobian.as_ref();
        let scale = settings.redundancy.joint_scale(n);
        let normal = &mut ws.normal;
        normal.set(jacobian, &settings.base_weights(m)[..m], scale.as_ref());
        let epsilon_squared = settings.epsilon * settings.epsilon;
        // σ̂, and a lower bound on the smallest eigenvalue of Ã Ãᵀ known from it.
        let (sigma_hat, mut known_floor) = match settings.sigma_hat {
            SigmaHat::Exact if normal.singular_values_exceed(epsilon_squared) => {
                (f64::INFINITY, epsilon_squared)
            }
            SigmaHat::Exact => {
                let smallest = normal.smallest_eigenvalue(epsilon_squared);
                (smallest.sqrt(), smallest)
            }
            structural => (structural.estimate(&ws.accepted[..n], || f64::NAN), 0.0),
        };
        let policy = Policy::choose(settings, sigma_hat, m).faded(settings, m, fade);
        if policy.reweighted {
            normal.set(jacobian, &policy.weights[..m], scale.as_ref());
            known_floor = 0.0;
        }
        let damping = policy.lambda * policy.lambda;
        let needed = (normal.trace() + m as f64 * damping) / NORMAL_CONDITION_LIMIT;
        if known_floor + damping < needed && !normal.singular_values_exceed(needed - damping) {
            return false;
        }
        if !normal.factor(policy.lambda) {
            return false;
        }
        let report = &mut ws.step.report;
        let mut y = [0.0; MAX_TASK_ROWS];
        for ((y, w), e) in y[..m].iter_mut().zip(&policy.weights).zip(&ws.error[..m]) {
            *y = w * e;
        }
        normal.solve(&mut y[..m]);
        report.dq_task = [0.0; MAX_JOINTS];
        normal.transpose_times(&y[..m], &mut report.dq_task[..n]);
        let scale_by_d = |x: &mut [f64]| {
            if let Some(d) = &scale {
                x.iter_mut().zip(d).for_each(|(x, d)| *x *= d);
            }
        };
        scale_by_d(&mut report.dq_task[..n]);
        report.dq_null = [0.0; MAX_JOINTS];
        let redundancy = &settings.redundancy;
        if redundancy.has_objective() {
            // z − Ãᵀ(ÃÃᵀ + λ²I)⁻¹Ã z in D's coordinates, as the SVD form's Σ σ̃ᵢgᵢ ṽᵢṽᵢᵀ.
            let z = &mut report.dq_null[..n];
            redundancy.objective_step(&ws.accepted[..n], self.limits(), 1.0, z);
            scale_by_d(z);
            let mut projected = [0.0; MAX_TASK_ROWS];
            normal.times(z, &mut projected);
            normal.solve(&mut projected[..m]);
            let mut back = [0.0; MAX_JOINTS];
            normal.transpose_times(&projected[..m], &mut back[..n]);
            z.iter_mut().zip(&back).for_each(|(z, b)| *z -= b);
            scale_by_d(z);
        }
        for ((d, t), z) in report.dq[..n]
            .iter_mut()
            .zip(&report.dq_task)
            .zip(&report.dq_null)
        {
            *d = t + z;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{test_solver, tr400_settings, tr400_task};
    use crate::{LambdaRule, Mode, Posture, Redundancy, StepInput, WeightRule};
    use ikd_model::Task;
    use std::f64::consts::PI;

    fn region_dls(epsilon: f64, lambda_max: f64) -> StepSettings {
        StepSettings {
            mode: Mode::Dls,
            lambda: LambdaRule::Region { lambda_max },
            weights: WeightRule::Fixed([1.0; MAX_TASK_ROWS]),
            epsilon,
            sigma_hat: SigmaHat::Exact,
            rank_tolerance: StepSettings::DEFAULT_RANK_TOLERANCE,
            redundancy: Redundancy::NONE,
        }
    }

    /// A small deterministic sequence in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn unit(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Over random joint positions (some pushed towards `singular`, the joint whose zero is
    /// a singularity) and errors, wherever the normal equations are taken their δq (task and
    /// null-space parts) equals the exact SVD form's for the same faded policy; and they are
    /// taken often both inside and outside the singular region.
    fn compare(solver: &Solver, settings: &StepSettings, singular: Option<usize>) {
        let (m, n) = (solver.rows(), solver.joints());
        let mut ws = solver.pose_workspace();
        let mut random = Lcg(7);
        let (mut inside, mut outside) = (0, 0);
        for trial in 0..400 {
            for (j, limit) in solver.limits().joints().iter().enumerate() {
                let (lower, upper) = limit.position.unwrap_or((-PI, PI));
                ws.accepted[j] = lower + random.unit() * (upper - lower);
            }
            if let (Some(j), true) = (singular, trial % 2 == 0) {
                ws.accepted[j] = (random.unit() - 0.5) * 0.1;
            }
            for e in &mut ws.error[..m] {
                *e = random.unit() - 0.5;
            }
            let fade = [1.0, 0.5, 0.05][trial % 3];
            ws.error_norm = fade * settings.epsilon;
            let input = StepInput {
                q: &ws.accepted[..n],
                dx: &ws.error[..m],
                dt: 1.0,
            };
            solver.evaluate(&mut ws.step, &input);
            if !solver.step_by_normal_equations(&mut ws, settings, fade) {
                continue;
            }
            let normal = ws.step.report;
            solver
                .step_by_svd(&mut ws, settings, fade, f64::EPSILON)
                .unwrap();
            let exact = ws.step.report;
            // σ_min of W₀JD by faer (W₀ = I here).
            let scale = settings
                .redundancy
                .joint_scale(n)
                .unwrap_or([1.0; MAX_JOINTS]);
            let j = &ws.step.task_jacobian;
            let weighted = faer::Mat::from_fn(m, n, |r, c| j[(r, c)] * scale[c]);
            let sigma = *weighted.singular_values().unwrap().last().unwrap();
            match settings.sigma_hat.estimate(&ws.accepted[..n], || sigma) < settings.epsilon {
                true => inside += 1,
                false => outside += 1,
            }
            for (what, a, b) in [
                ("dq_task", &normal.dq_task, &exact.dq_task),
                ("dq_null", &normal.dq_null, &exact.dq_null),
                ("dq", &normal.dq, &exact.dq),
            ] {
                let size = b[..n].iter().fold(1.0f64, |l, x| l.max(x.abs()));
                for j in 0..n {
                    assert!(
                        (a[j] - b[j]).abs() <= 1e-7 * size,
                        "{what}[{j}]: {} against {} (trial {trial}, σ_min {sigma:.3e})",
                        a[j],
                        b[j]
                    );
                }
            }
        }
        assert!(
            inside > 20 && outside > 100,
            "{inside} inside, {outside} outside"
        );
    }

    #[test]
    fn the_normal_equations_give_the_svd_forms_step_on_a_six_joint_arm() {
        let solver = test_solver("irb2000", Task::full_base());
        compare(&solver, &region_dls(0.05, 0.05), Some(4));
    }

    #[test]
    fn the_normal_equations_give_the_svd_forms_step_with_null_space_objectives_and_joint_weights() {
        let solver = test_solver("panda", Task::full_base());
        let mut settings = region_dls(0.05, 0.05);
        let mut weights = [1.0; MAX_JOINTS];
        weights[..7].copy_from_slice(&[1.0, 2.0, 0.5, 1.0, 3.0, 1.0, 0.7]);
        settings.redundancy = Redundancy {
            joint_weights: Some(weights),
            limit_avoidance: 1.0,
            posture: Some(Posture {
                q_rest: solver.limits().middle(),
                gain: 1.0,
            }),
        };
        compare(&solver, &settings, Some(3));
    }

    #[test]
    fn the_normal_equations_give_the_svd_forms_step_with_a_structural_estimate_and_weights() {
        let solver = test_solver("tr400", tr400_task());
        compare(&solver, &tr400_settings(), Some(4));
    }

    /// Where the step is ill conditioned (a square Jacobian with a zeroed column, no damping
    /// left after the fade) or the Jacobian is not finite, the normal equations decline and
    /// the SVD decides.
    #[test]
    fn an_ill_conditioned_step_is_left_to_the_svd() {
        let solver = test_solver("irb2000", Task::full_base());
        let settings = region_dls(0.05, 0.05);
        let mut ws = solver.pose_workspace();
        let q = [0.1, 0.2, -0.3, 0.4, 0.5, 0.6];
        ws.accepted[..6].copy_from_slice(&q);
        let input = StepInput {
            q: &q,
            dx: &[0.0; 6],
            dt: 1.0,
        };
        solver.evaluate(&mut ws.step, &input);
        ws.error[..6].copy_from_slice(&[0.01; 6]);
        assert!(solver.step_by_normal_equations(&mut ws, &settings, 1.0));
        ws.step.task_jacobian.col_as_slice_mut(2).fill(0.0);
        assert!(solver.step_by_normal_equations(&mut ws, &settings, 1.0));
        assert!(!solver.step_by_normal_equations(&mut ws, &settings, 0.0));
        // Nor does it take a non-finite Jacobian: the SVD path refuses it as an overflow.
        // An infinite entry of a one-row task passes the σ̂ certificate (an infinite pivot);
        // the conditioning certificate (trace / 1e8 = ∞) refuses it.
        let one_row = test_solver(
            "irb2000",
            Task::new(vec![ikd_model::Component::parse("lin x base").unwrap()]).unwrap(),
        );
        for solver in [&solver, &one_row] {
            let mut ws = solver.pose_workspace();
            for bad in [f64::INFINITY, f64::NAN] {
                solver.evaluate(&mut ws.step, &input);
                ws.step.task_jacobian.col_as_slice_mut(1)[0] = bad;
                assert!(!solver.step_by_normal_equations(&mut ws, &settings, 1.0));
            }
        }
    }
}
