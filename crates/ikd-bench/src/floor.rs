//! The Cholesky floor: a DLS step without an SVD, the lower bound any exact step is judged
//! against. It runs ikd's own first stage (`Solver::evaluate`: FK, Jacobian, task rows) and
//! ikd's own speed and range limits, and in between δq = J̃ᵀ(J̃J̃ᵀ + λ²I)⁻¹W δx with J̃ = W₀J
//! through a Cholesky factorisation of the m×m normal matrix on fixed-size arrays. It has none
//! of the exact step's results (no singular values or vectors, no σ̂, no degenerate
//! direction) and for small λ it is inexact: the normal matrix squares J's condition number.
//!
//! Written here rather than taken from a library because the point is the floor: nalgebra's
//! and faer's factorisations of a dynamic 6×6 cost more than the arithmetic (allocation or
//! scratch management, generic dispatch); a fixed-size loop nest is what a hand-tuned
//! controller would run.

use ikd_profile::Robot;
use ikd_solver::{LambdaRule, StepInput, Workspace, MAX_JOINTS, MAX_TASK_ROWS};

/// What a timed floor step does, recorded with the results.
pub const METHOD: &str = "ikd's Solver::evaluate (FK, geometric Jacobian, task rows), J~ = W0 J, \
    N = J~ J~^T + lambda^2 I (m x m, lambda = the profile's lambda_max, on which the cost does \
    not depend), Cholesky N = L L^T and two triangular solves for y = N^-1 W0 dx, dq = J~^T y, \
    then ikd's joint speed and range limits; fixed-size arrays, no SVD";

/// The floor step of one robot, with its own workspace for the first stage.
pub struct CholeskyFloor<'r> {
    robot: &'r Robot,
    ws: Workspace,
    weights: [f64; MAX_TASK_ROWS],
    lambda: f64,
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
            dq: [0.0; MAX_JOINTS],
        }
    }

    /// One floor step at `q` for `dx` over `dt`; returns δq.
    pub fn step(&mut self, q: &[f64], dx: &[f64], dt: f64) -> &[f64] {
        let solver = self.robot.solver();
        let (m, n) = (solver.rows(), solver.joints());
        solver.evaluate(&mut self.ws, &StepInput { q, dx, dt });
        let j = self.ws.task_jacobian();
        let mut a = [[0.0; MAX_JOINTS]; MAX_TASK_ROWS];
        for (r, row) in a.iter_mut().enumerate().take(m) {
            for (c, x) in row.iter_mut().enumerate().take(n) {
                *x = self.weights[r] * j[(r, c)];
            }
        }
        let mut y = [0.0; MAX_TASK_ROWS];
        for (r, y) in y.iter_mut().enumerate().take(m) {
            *y = self.weights[r] * dx[r];
        }
        let mut normal = [[0.0; MAX_TASK_ROWS]; MAX_TASK_ROWS];
        for r in 0..m {
            for c in 0..=r {
                let dot: f64 = a[r][..n].iter().zip(&a[c][..n]).map(|(x, y)| x * y).sum();
                normal[r][c] = dot
                    + if r == c {
                        self.lambda * self.lambda
                    } else {
                        0.0
                    };
            }
        }
        cholesky_solve(&mut normal, m, &mut y);
        self.dq = [0.0; MAX_JOINTS];
        for (row, y) in a.iter().zip(&y).take(m) {
            for (d, x) in self.dq[..n].iter_mut().zip(row) {
                *d += x * y;
            }
        }
        let limits = solver.limits();
        limits.scale_to_velocity(&mut self.dq[..n], dt);
        limits.clip_to_range(q, &mut self.dq[..n]);
        &self.dq[..n]
    }
}

/// Solves N y = b in place for the symmetric positive definite N whose lower triangle
/// (first `m` rows) is given, overwriting it with L (N = L Lᵀ). A non-positive pivot (N
/// singular to working precision, possible only with λ = 0) leaves non-finite values, as an
/// unguarded floor would.
fn cholesky_solve(
    n: &mut [[f64; MAX_TASK_ROWS]; MAX_TASK_ROWS],
    m: usize,
    b: &mut [f64; MAX_TASK_ROWS],
) {
    for j in 0..m {
        let pivot = (n[j][j] - n[j][..j].iter().map(|x| x * x).sum::<f64>()).sqrt();
        n[j][j] = pivot;
        for i in j + 1..m {
            let dot: f64 = n[i][..j].iter().zip(&n[j][..j]).map(|(x, y)| x * y).sum();
            n[i][j] = (n[i][j] - dot) / pivot;
        }
    }
    for i in 0..m {
        let dot: f64 = n[i][..i].iter().zip(&b[..i]).map(|(x, y)| x * y).sum();
        b[i] = (b[i] - dot) / n[i][i];
    }
    for i in (0..m).rev() {
        let dot: f64 = (i + 1..m).map(|k| n[k][i] * b[k]).sum();
        b[i] = (b[i] - dot) / n[i][i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;

    /// N = A Aᵀ + I for a fixed A, solved against faer's LU of the same N.
    #[test]
    fn cholesky_solve_matches_faer() {
        for m in 1..=MAX_TASK_ROWS {
            let a = faer::Mat::<f64>::from_fn(m, 7, |r, c| ((r * 7 + c) as f64 * 0.37).sin());
            let full = &a * a.transpose() + faer::Mat::<f64>::identity(m, m);
            let mut lower = [[0.0; MAX_TASK_ROWS]; MAX_TASK_ROWS];
            for r in 0..m {
                for c in 0..=r {
                    lower[r][c] = full[(r, c)];
                }
            }
            let mut b = [0.0; MAX_TASK_ROWS];
            for (i, x) in b.iter_mut().enumerate().take(m) {
                *x = 1.0 + i as f64;
            }
            let rhs = faer::Mat::<f64>::from_fn(m, 1, |r, _| b[r]);
            let expected = full.partial_piv_lu().solve(&rhs);
            cholesky_solve(&mut lower, m, &mut b);
            for r in 0..m {
                assert!((b[r] - expected[(r, 0)]).abs() < 1e-12, "m = {m}, row {r}");
            }
        }
    }
}
