//! The restarts' seed table: joint positions spread over the ranges, each with its tip pose,
//! drawn once per solver. A pose solve whose first attempt is abandoned restarts from the
//! entries whose tips are nearest the target, before it falls back to random joint positions.
//!
//! Why: an attempt from the middle of the ranges fails mostly where the target's nearest IK
//! branch lies across a joint limit. A restart at uniform random joint positions lands in a
//! branch that reaches the target within limits only one time in five on a six-joint arm
//! (IRB 2000, 2026-12-25); an entry whose tip is already near the target is, by construction,
//! within the limits and usually a few converging iterations from it.

use super::random::SplitMix64;
use super::RESTART_MARGIN;
use crate::Solver;
use ikd_model::{ChainData, Pose, Task, MAX_TASK_ROWS};

/// Entries in a table. The scan for the nearest costs about 10 ns per entry; an abandoned
/// attempt costs ten or more iterations of about 1 µs.
pub const SEED_TABLE_SIZE: usize = 512;
/// Restarts taken from the table, nearest first, before random joint positions.
pub const TABLE_RESTARTS: usize = 8;
/// The table's random sequence: fixed, so every machine draws the same table.
const TABLE_SEED: u64 = 0x7AB1_E5EE_D500_0001;

/// Joint positions and their tip poses (position and unit quaternion).
#[derive(Debug, Clone)]
pub(crate) struct SeedTable {
    joints: usize,
    /// Entry i's joint positions at `q[i * joints..(i + 1) * joints]`.
    q: Vec<f64>,
    /// Entry i's tip position and rotation quaternion `[x, y, z, w, qx, qy, qz]`.
    poses: Vec<[f64; 7]>,
}

/// The indices of the entries nearest a target, nearest first.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Nearest {
    indices: [u32; TABLE_RESTARTS],
    len: usize,
}

impl Nearest {
    /// The k-th nearest entry's index, if the table has that many.
    pub(crate) fn get(&self, k: usize) -> Option<usize> {
        self.indices[..self.len].get(k).map(|&i| i as usize)
    }
}

impl SeedTable {
    /// [`SEED_TABLE_SIZE`] uniform random joint positions, [`RESTART_MARGIN`] inside each
    /// range (where the limit barrier is gentle), and their tip poses.
    pub(crate) fn new(solver: &Solver) -> Self {
        let n = solver.joints();
        let mut random = SplitMix64::from_words([TABLE_SEED]);
        let mut data = ChainData::new(solver.chain());
        // A chain without joints (which no URDF loader returns) has nothing to restart from.
        let entries = if n == 0 { 0 } else { SEED_TABLE_SIZE };
        let mut q = vec![0.0; entries * n];
        let mut poses = Vec::with_capacity(entries);
        for entry in q.chunks_exact_mut(n.max(1)) {
            solver.random_q(&mut random, RESTART_MARGIN, entry);
            let pose = solver.chain().forward_kinematics(entry, &mut data);
            let [w, x, y, z] = pose.quaternion();
            let p = pose.position;
            poses.push([p.x, p.y, p.z, w, x, y, z]);
        }
        Self {
            joints: n,
            q,
            poses,
        }
    }

    /// Entry `index`'s joint positions.
    pub(crate) fn q(&self, index: usize) -> &[f64] {
        &self.q[index * self.joints..(index + 1) * self.joints]
    }

    /// The [`TABLE_RESTARTS`] entries whose tips are nearest `target` in the task's
    /// components: the norm of the error twist, its angular part the chord 2 sin(θ/2) a
    /// instead of θ a (no trigonometry, the same order for θ up to π), projected on the task
    /// at the target's rotation.
    pub(crate) fn nearest(&self, task: &Task, target: &Pose, out: &mut Nearest) {
        let metric = task_metric(task, target);
        let best = if metric.is_identity() {
            // The whole twist: |2 v|² = 4 (1 − w²) for the unit quaternion r = (w, v).
            self.scan(target, |linear, [w, ..]| {
                linear.iter().map(|x| x * x).sum::<f64>() + 4.0 * (1.0 - w * w)
            })
        } else {
            self.scan(target, |linear, [w, x, y, z]| {
                let chord = 2.0f64.copysign(w);
                metric.linear.of(linear) + metric.angular.of([chord * x, chord * y, chord * z])
            })
        };
        out.len = best.iter().filter(|(d, _)| d.is_finite()).count();
        for (slot, (_, index)) in out.indices.iter_mut().zip(best) {
            *slot = index;
        }
    }

    /// The [`TABLE_RESTARTS`] entries of least `distance(p* − pₑ, r)`, nearest first, r being
    /// the quaternion q* ⊗ conj(qₑ) of the rotation from the entry's tip to the target's.
    #[inline(always)]
    fn scan(
        &self,
        target: &Pose,
        distance: impl Fn([f64; 3], [f64; 4]) -> f64,
    ) -> [(f64, u32); TABLE_RESTARTS] {
        let [tw, tx, ty, tz] = target.quaternion();
        let t = target.position;
        let mut best = [(f64::INFINITY, 0u32); TABLE_RESTARTS];
        for (index, e) in self.poses.iter().enumerate() {
            let [ex, ey, ez, ew, eqx, eqy, eqz] = *e;
            let r = [
                tw * ew + tx * eqx + ty * eqy + tz * eqz,
                ew * tx - tw * eqx - (ty * eqz - tz * eqy),
                ew * ty - tw * eqy - (tz * eqx - tx * eqz),
                ew * tz - tw * eqz - (tx * eqy - ty * eqx),
            ];
            let distance = distance([t.x - ex, t.y - ey, t.z - ez], r);
            if distance < best[TABLE_RESTARTS - 1].0 {
                let mut k = TABLE_RESTARTS - 1;
                while k > 0 && best[k - 1].0 > distance {
                    best[k] = best[k - 1];
                    k -= 1;
                }
                best[k] = (distance, index as u32);
            }
        }
        best
    }
}

/// G = PᵀP for the task's projection P of a base-axes twist at the target's rotation (m × 6),
/// so that |P t|² = tᵀ G t: the projection's frames resolved once per scan instead of per
/// entry. Each task component reads either the linear or the angular block of the twist, so
/// G is block-diagonal.
struct TaskMetric {
    linear: Quadratic,
    angular: Quadratic,
}

/// A symmetric 3 × 3 quadratic form: its diagonal and its (0,1), (0,2), (1,2) entries doubled.
struct Quadratic {
    diagonal: [f64; 3],
    doubled: [f64; 3],
}

impl TaskMetric {
    /// Whether the task holds every component of the twist (P orthogonal: G = I).
    fn is_identity(&self) -> bool {
        [&self.linear, &self.angular].iter().all(|q| {
            q.diagonal.iter().all(|d| (d - 1.0).abs() < 1e-12)
                && q.doubled.iter().all(|d| d.abs() < 1e-12)
        })
    }
}

impl Quadratic {
    #[inline(always)]
    fn of(&self, [x, y, z]: [f64; 3]) -> f64 {
        let [a, b, c] = self.diagonal;
        let [xy, xz, yz] = self.doubled;
        a * x * x + b * y * y + c * z * z + xy * x * y + xz * x * z + yz * y * z
    }
}

fn task_metric(task: &Task, target: &Pose) -> TaskMetric {
    let m = task.rows();
    // Column j of P: the projection of the j-th unit twist.
    let mut projection = [[0.0; MAX_TASK_ROWS]; 6];
    for (j, column) in projection.iter_mut().enumerate() {
        let mut unit = [0.0; 6];
        unit[j] = 1.0;
        task.project_twist(&unit, &target.rotation, &mut column[..m]);
    }
    let g = |i: usize, j: usize| -> f64 {
        projection[i][..m]
            .iter()
            .zip(&projection[j][..m])
            .map(|(a, b)| a * b)
            .sum()
    };
    let block = |o: usize| Quadratic {
        diagonal: [g(o, o), g(o + 1, o + 1), g(o + 2, o + 2)],
        doubled: [2.0 * g(o, o + 1), 2.0 * g(o, o + 2), 2.0 * g(o + 1, o + 2)],
    };
    TaskMetric {
        linear: block(0),
        angular: block(3),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{test_solver as solver, tr400_task};

    /// The distance by another road: rotation matrices, `Pose::error_to`'s θ a scaled to the
    /// chord 2 sin(θ/2) a, projected by `Task::project_twist` at the target's rotation.
    fn reference_distance(task: &Task, entry: &Pose, target: &Pose) -> f64 {
        let mut twist = entry.error_to(target);
        let theta = twist[3..].iter().map(|x| x * x).sum::<f64>().sqrt();
        if theta > 0.0 {
            let scale = 2.0 * (0.5 * theta).sin() / theta;
            twist[3..].iter_mut().for_each(|x| *x *= scale);
        }
        let mut components = [0.0; MAX_TASK_ROWS];
        task.project_twist(&twist, &target.rotation, &mut components[..task.rows()]);
        components.iter().map(|c| c * c).sum()
    }

    /// The entries' tip poses from their joint positions, by FK.
    fn entry_pose(solver: &Solver, table: &SeedTable, index: usize) -> Pose {
        let mut data = ChainData::new(solver.chain());
        solver.chain().forward_kinematics(table.q(index), &mut data)
    }

    fn nearest_indices(solver: &Solver, table: &SeedTable, target: &Pose) -> Vec<usize> {
        let mut nearest = Nearest::default();
        table.nearest(solver.task(), target, &mut nearest);
        (0..TABLE_RESTARTS).map_while(|k| nearest.get(k)).collect()
    }

    #[test]
    fn the_nearest_entries_are_those_of_least_task_distance() {
        for solver in [
            solver("irb2000", Task::full_base()),
            solver("tr400", tr400_task()),
        ] {
            let table = SeedTable::new(&solver);
            let poses: Vec<Pose> = (0..SEED_TABLE_SIZE)
                .map(|i| entry_pose(&solver, &table, i))
                .collect();
            let mut random = SplitMix64::from_words([11]);
            let mut q = [0.0; crate::MAX_JOINTS];
            let q = &mut q[..solver.joints()];
            for _ in 0..20 {
                solver.random_q(&mut random, 0.0, q);
                let target = solver
                    .chain()
                    .forward_kinematics(q, &mut ChainData::new(solver.chain()));
                let found = nearest_indices(&solver, &table, &target);
                assert_eq!(found.len(), TABLE_RESTARTS);
                let mut expected: Vec<(f64, usize)> = poses
                    .iter()
                    .enumerate()
                    .map(|(i, p)| (reference_distance(solver.task(), p, &target), i))
                    .collect();
                expected.sort_by(|a, b| a.0.total_cmp(&b.0));
                for (k, &index) in found.iter().enumerate() {
                    // Equal up to round-off: the k-th found is as near as the k-th expected.
                    let distance = reference_distance(solver.task(), &poses[index], &target);
                    assert!(
                        (distance - expected[k].0).abs() <= 1e-9 * (1.0 + expected[k].0),
                        "rank {k}: entry {index} at {distance}, expected {:?}",
                        expected[k]
                    );
                }
            }
        }
    }

    #[test]
    fn a_rotation_the_task_leaves_free_does_not_move_an_entry_away() {
        let solver = solver("tr400", tr400_task());
        let table = SeedTable::new(&solver);
        for index in [0, 17, 300] {
            let mut target = entry_pose(&solver, &table, index);
            assert_eq!(nearest_indices(&solver, &table, &target)[0], index);
            // About the tool's x axis, which the TR400's task leaves free.
            let (s, c) = 1.2f64.sin_cos();
            let y = target.rotation.column(1).into_owned();
            let z = target.rotation.column(2).into_owned();
            target.rotation.set_column(1, &(y * c + z * s));
            target.rotation.set_column(2, &(z * c - y * s));
            assert_eq!(nearest_indices(&solver, &table, &target)[0], index);
        }
    }

    #[test]
    fn the_table_is_within_the_ranges_and_the_same_every_time() {
        let solver = solver("irb2000", Task::full_base());
        let (a, b) = (SeedTable::new(&solver), SeedTable::new(&solver));
        assert_eq!(a.q, b.q);
        for i in 0..SEED_TABLE_SIZE {
            solver.limits().check_position(a.q(i)).unwrap();
        }
    }
}
