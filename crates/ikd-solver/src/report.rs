use crate::settings::add_finite_probes;
use crate::{MAX_JOINTS, MAX_TASK_ROWS};

/// What one step computed. Fixed-size arrays (n ≤ 16, m ≤ 6) so a report is plain data that
/// is reused without allocation and copies straight into a wire response; the accessors give
/// the meaningful prefixes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Joint count n.
    pub joints: usize,
    /// Task rows m.
    pub rows: usize,
    /// The joint increment, after velocity scaling and position clipping.
    pub dq: [f64; MAX_JOINTS],
    /// Its task part and its null-space part (0 without objectives), after velocity scaling
    /// and before clipping: dq = dq_task + dq_null unless `clipped`.
    pub dq_task: [f64; MAX_JOINTS],
    pub dq_null: [f64; MAX_JOINTS],
    /// The joint weights used (1 without any).
    pub joint_weights: [f64; MAX_JOINTS],
    /// Singular values of the (weighted) task Jacobian J̃ = W J, largest first; min(m, n) of them.
    pub singular_values: [f64; MAX_TASK_ROWS],
    /// The damping λ used.
    pub lambda: f64,
    /// The diagonal of W used.
    pub weights: [f64; MAX_TASK_ROWS],
    /// The estimate σ̂ of the smallest singular value.
    pub sigma_hat: f64,
    /// Whether σ̂ < ε and the step used the region policy.
    pub in_singular_region: bool,
    /// J δq: the task increment the step actually achieves.
    pub achieved_dx: [f64; MAX_TASK_ROWS],
    /// δx − J δq: what the step gives up, per task component.
    pub task_error: [f64; MAX_TASK_ROWS],
    /// ũₘ, the output singular vector of the smallest singular value of J̃ (sign fixed so that
    /// its largest-magnitude entry is positive).
    pub degenerate_direction: [f64; MAX_TASK_ROWS],
    /// σ̃₁ / σ̃ₘ (infinite when σ̃ₘ = 0).
    pub condition_number: f64,
    /// Whether δq was scaled down to respect joint speed limits, and by what factor.
    pub scaled: bool,
    pub velocity_scale: f64,
    /// Whether δq was clipped to keep q + δq in range, and which joints (bit j = joint j).
    pub clipped: bool,
    pub clipped_joints: u32,
}

impl StepReport {
    pub(crate) fn empty(joints: usize, rows: usize) -> Self {
        Self {
            joints,
            rows,
            dq: [0.0; MAX_JOINTS],
            dq_task: [0.0; MAX_JOINTS],
            dq_null: [0.0; MAX_JOINTS],
            joint_weights: [1.0; MAX_JOINTS],
            singular_values: [0.0; MAX_TASK_ROWS],
            lambda: 0.0,
            weights: [1.0; MAX_TASK_ROWS],
            sigma_hat: 0.0,
            in_singular_region: false,
            achieved_dx: [0.0; MAX_TASK_ROWS],
            task_error: [0.0; MAX_TASK_ROWS],
            degenerate_direction: [0.0; MAX_TASK_ROWS],
            condition_number: 0.0,
            scaled: false,
            velocity_scale: 1.0,
            clipped: false,
            clipped_joints: 0,
        }
    }

    /// Number of singular values, min(m, n).
    pub fn rank_bound(&self) -> usize {
        self.joints.min(self.rows)
    }
    pub fn dq(&self) -> &[f64] {
        &self.dq[..self.joints]
    }
    pub fn dq_task(&self) -> &[f64] {
        &self.dq_task[..self.joints]
    }
    pub fn dq_null(&self) -> &[f64] {
        &self.dq_null[..self.joints]
    }
    pub fn joint_weights(&self) -> &[f64] {
        &self.joint_weights[..self.joints]
    }
    pub fn singular_values(&self) -> &[f64] {
        &self.singular_values[..self.rank_bound()]
    }
    pub fn weights(&self) -> &[f64] {
        &self.weights[..self.rows]
    }
    pub fn achieved_dx(&self) -> &[f64] {
        &self.achieved_dx[..self.rows]
    }
    pub fn task_error(&self) -> &[f64] {
        &self.task_error[..self.rows]
    }
    pub fn degenerate_direction(&self) -> &[f64] {
        &self.degenerate_direction[..self.rows]
    }

    /// The first quantity of the report that is NaN or infinite, if any: finite input can
    /// still overflow inside a step (dx or W near f64's limit, a mimic joint whose
    /// multiplier · q overflows), and such a report must not pass for a result. The condition
    /// number is not checked: +∞ is its value for a rank-deficient J̃.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        if self.finite_probe() == 0.0 {
            return None;
        }
        let scalars = [
            ("lambda", self.lambda),
            ("sigma_hat", self.sigma_hat),
            ("velocity_scale", self.velocity_scale),
        ];
        let arrays: [(&'static str, &[f64]); 8] = [
            ("dq", self.dq()),
            ("dq_task", self.dq_task()),
            ("dq_null", self.dq_null()),
            ("singular_values", self.singular_values()),
            ("weights", self.weights()),
            ("achieved_dx", self.achieved_dx()),
            ("task_error", self.task_error()),
            ("degenerate_direction", self.degenerate_direction()),
        ];
        arrays
            .into_iter()
            .find(|(_, values)| !values.iter().all(|x| x.is_finite()))
            .map(|(name, _)| name)
            .or_else(|| {
                scalars
                    .into_iter()
                    .find(|(_, x)| !x.is_finite())
                    .map(|(name, _)| name)
            })
    }

    /// Σ x·0 over every quantity [`StepReport::first_non_finite`] checks, whole arrays (the
    /// entries past n or m are 0 or 1, finite): 0, or NaN if one is not finite. Summed lane by
    /// lane across arrays of one length and then pairwise, so that no addition waits on more
    /// than a few others: one running sum over the report's 75 values was a chain of 75
    /// dependent additions, most of the check's time.
    fn finite_probe(&self) -> f64 {
        let mut lanes = [0.0; MAX_JOINTS];
        for array in [&self.dq, &self.dq_task, &self.dq_null] {
            add_finite_probes(&mut lanes, array);
        }
        for array in [
            &self.singular_values,
            &self.weights,
            &self.achieved_dx,
            &self.task_error,
            &self.degenerate_direction,
        ] {
            add_finite_probes(&mut lanes, array);
        }
        add_finite_probes(
            &mut lanes,
            &[self.lambda, self.sigma_hat, self.velocity_scale],
        );
        let mut width = MAX_JOINTS;
        while width > 1 {
            width /= 2;
            let (low, high) = lanes.split_at_mut(width);
            low.iter_mut().zip(&*high).for_each(|(l, h)| *l += h);
        }
        lanes[0]
    }
}
