//! The Cholesky floor: a DLS step without an SVD, the lower bound any exact step is judged
//! against. It runs ikd's own first stage (`Solver::evaluate`: FK, Jacobian, task rows) and
//! ikd's own speed and range limits, and in between δq = J̃ᵀ(J̃J̃ᵀ + λ²I)⁻¹W₀δx with J̃ = W₀J
//! through the Cholesky (L D Lᵀ) factorisation of the m×m normal matrix on fixed-size arrays
//! (`ikd_solver::normal`, which pose IK's iterations use where it is well conditioned). It
//! has none of the exact step's results (no singular values or vectors, no σ̂, no degenerate
//! direction) and for small λ it is inexact: the normal matrix squares J's condition number.

use ikd_profile::Robot;
use ikd_solver::normal::NormalEquations;
use ikd_solver::{LambdaRule, StepInput, Workspace, MAX_JOINTS, MAX_TASK_ROWS};

/// What a timed floor step does, recorded with the results.
pub const METHOD: &str = "ikd's Solver::evaluate (FK, geometric Jacobian, task rows), J~ = W0 J, \
    N = J~ J~^T + lambda^2 I (m x m, lambda = the profile's lambda_max, on which the cost does \
    not depend), Cholesky in its L D L^T form and two triangular solves for y = N^-1 W0 dx, dq = J~^T y \
    (ikd_solver::normal), then ikd's joint speed and range limits; fixed-size arrays, no SVD";

/// The floor step of one robot, with its own workspace for the first stage.
pub struct CholeskyFloor<'r> {
    robot: &'r Robot,
    ws: Workspace,
    weights: [f64; MAX_TASK_ROWS],
    lambda: f64,
    normal: NormalEquations,
    dq: [f64; MAX_JOINTS],
}

impl<'r> CholeskyFloor<'r> {
    pub fn new(robot: &'r Robot) -> Self {
        let settings = robot.defaults();
        let lambda = match settings.lambda {
            LambdaRule::Fixed(l) => l,
            LambdaRule::Region { lambda_max } => lambda_max,
        };
        Self {
            robot,
            ws: robot.solver().workspace(),
            weights: settings.base_weights(robot.solver().rows()),
            lambda,
            normal: NormalEquations::default(),
            dq: [0.0; MAX_JOINTS],
        }
    }

    /// One floor step at `q` for `dx` over `dt`; returns δq. A normal matrix that is not
    /// positive definite (possible only with λ = 0) leaves δq non-finite, as an unguarded
    /// floor would.
    pub fn step(&mut self, q: &[f64], dx: &[f64], dt: f64) -> &[f64] {
        let solver = self.robot.solver();
        let (m, n) = (solver.rows(), solver.joints());
        solver.evaluate(&mut self.ws, &StepInput { q, dx, dt });
        self.normal
            .set(self.ws.task_jacobian(), &self.weights[..m], None);
        let mut y = [f64::NAN; MAX_TASK_ROWS];
        if self.normal.factor(self.lambda) {
            for ((y, w), dx) in y.iter_mut().zip(&self.weights).zip(dx) {
                *y = w * dx;
            }
            self.normal.solve(&mut y[..m]);
        }
        self.normal.transpose_times(&y[..m], &mut self.dq[..n]);
        let limits = solver.limits();
        limits.scale_to_velocity(&mut self.dq[..n], dt);
        limits.clip_to_range(q, &mut self.dq[..n]);
        &self.dq[..n]
    }
}
