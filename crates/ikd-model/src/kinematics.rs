use crate::{trig, Axis, Chain, ChainJoint, JointKind};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Pose of the tip in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position: Vector3<f64>,
    /// Rotation base ← tip.
    pub rotation: Matrix3<f64>,
}

impl Pose {
    const IDENTITY: Self = Self {
        position: Vector3::new(0.0, 0.0, 0.0),
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
    };

    /// `self * offset`. The pose is kept as a plain matrix and vector because composing them
    /// (36 multiplications at most, 9 without a rotation) is cheaper than composing
    /// quaternion isometries, and a joint axis in base coordinates is then a column to read.
    #[inline(always)]
    fn then(&mut self, offset: &Offset) {
        self.position += self.rotation * offset.translation;
        if let Some(rotation) = &offset.rotation {
            self.rotation *= rotation;
        }
    }

    /// Moves the frame by a joint's `motion` about or along its e_K and returns e_K in base
    /// coordinates (which the motion leaves unchanged); I and J are the other two axes in
    /// cyclic order, the columns a rotation about e_K mixes. The axis is a type parameter so
    /// that every column index is a constant and the matrix stays in registers.
    #[inline(always)]
    fn advance<const K: usize, const I: usize, const J: usize>(
        &mut self,
        motion: JointMotion,
    ) -> Vector3<f64> {
        let axis = self.rotation.column(K).into_owned();
        match motion {
            JointMotion::Translation(distance) => self.position += axis * distance,
            JointMotion::Rotation { sin, cos } => {
                let (ci, cj) = (self.rotation.column(I), self.rotation.column(J));
                let (ci, cj) = (ci * cos + cj * sin, cj * cos - ci * sin);
                self.rotation.set_column(I, &ci);
                self.rotation.set_column(J, &cj);
            }
        }
        axis
    }
}

/// A joint's motion at the evaluated q, along or about its e_k.
#[derive(Debug, Clone, Copy)]
enum JointMotion {
    Translation(f64),
    Rotation { sin: f64, cos: f64 },
}

/// A fixed transform in evaluation form: the rotation is `None` when it is exactly the identity
/// (URDF `rpy="0 0 0"`, the common case), so that it costs nothing.
#[derive(Debug, Clone, PartialEq)]
struct Offset {
    rotation: Option<Matrix3<f64>>,
    translation: Vector3<f64>,
}

impl Offset {
    /// `carry * isometry * then`, with `carry` and `then` pure rotations.
    fn new(carry: &Matrix3<f64>, isometry: &Isometry3<f64>, then: &Matrix3<f64>) -> Self {
        let rotation = carry * isometry.rotation.to_rotation_matrix().matrix() * then;
        Self {
            rotation: (rotation != Matrix3::identity()).then_some(rotation),
            translation: carry * isometry.translation.vector,
        }
    }
}

/// One moving joint in evaluation form. Its frame is rotated, if need be, so that the joint
/// moves about or along a coordinate axis: the rotation by q is then built from (sin, cos)
/// alone, the translation is one column times q, and the base-coordinates axis is a column
/// of the running rotation, with no Rodrigues formula or quaternion. The axis sign is folded
/// into `multiplier` and `offset` (a motion by θ about −e equals one by −θ about e).
#[derive(Debug, Clone, PartialEq)]
struct Link {
    /// From the previous link's evaluation frame, after its motion (or from the base), to
    /// this one's at zero motion; fixed joints in between are folded in.
    origin: Offset,
    /// The coordinate axis e_k the joint moves about or along.
    axis: Axis,
    prismatic: bool,
    variable: usize,
    /// Whether this is the first link driven by `variable`: it sets the Jacobian column and
    /// the later ones (mimic joints, or the primary after a mimic) add to it, so the column
    /// needs no clearing first.
    first: bool,
    /// The joint's position (angle or distance) along e_k = `multiplier * q[variable] + offset`.
    multiplier: f64,
    offset: f64,
}

/// How a [`Chain`] is evaluated: its moving joints as [`Link`]s and the fixed transform from
/// the last one to the tip. Built once with the chain; read by every evaluation.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layout {
    links: Vec<Link>,
    tip: Offset,
}

impl Layout {
    /// Lays out the chain's joints and tip offset. A joint on a coordinate axis keeps its URDF
    /// frame; one on any other axis a moves to the frame B = [u, a × u, a], in which a is e_z:
    /// B joins its origin and Bᵀ the next one (or the tip offset), so poses are unchanged.
    pub(crate) fn new(joints: &[ChainJoint], tip_offset: &Isometry3<f64>) -> Self {
        // The rotation from the previous link's evaluation frame to its URDF frame.
        let mut carry = Matrix3::identity();
        let links = joints
            .iter()
            .enumerate()
            .map(|(index, joint)| {
                let axis = joint.axis.into_inner();
                let on_axis = (0..3).find(|&k| (0..3).all(|r| r == k || axis[r] == 0.0));
                let (k, sign, basis) = match on_axis {
                    Some(k) => (k, axis[k].signum(), Matrix3::identity()),
                    // Any other axis becomes e_z of the frame [u, axis × u, axis].
                    None => {
                        let u = axis.cross(&Vector3::ith(axis.iamin(), 1.0)).normalize();
                        (2, 1.0, Matrix3::from_columns(&[u, axis.cross(&u), axis]))
                    }
                };
                let link = Link {
                    origin: Offset::new(&carry, &joint.origin, &basis),
                    axis: [Axis::X, Axis::Y, Axis::Z][k],
                    prismatic: joint.kind == JointKind::Prismatic,
                    variable: joint.variable,
                    first: joints[..index].iter().all(|j| j.variable != joint.variable),
                    multiplier: sign * joint.multiplier,
                    offset: sign * joint.offset,
                };
                carry = basis.transpose();
                link
            })
            .collect();
        Self {
            links,
            tip: Offset::new(&carry, tip_offset, &Matrix3::identity()),
        }
    }
}

/// Per-evaluation scratch for one [`Chain`]: each joint's position, its sine and cosine, its
/// axis and origin in base coordinates, and the tip pose of the last evaluation. Sized once by
/// [`ChainData::new`]; reused every step.
#[derive(Debug, Clone)]
pub struct ChainData {
    /// Each link's angle or distance along its e_k, then its sine and cosine (computed for
    /// prismatic joints too, unused): all links' together, padded to whole vector groups
    /// (see [`crate::trig`]).
    positions: Vec<f64>,
    sines: Vec<f64>,
    cosines: Vec<f64>,
    /// Each link's e_k in base coordinates (the URDF axis up to the sign in its multiplier).
    axes: Vec<Vector3<f64>>,
    origins: Vec<Vector3<f64>>,
    tip: Pose,
}

impl ChainData {
    pub fn new(chain: &Chain) -> Self {
        let k = chain.layout.links.len();
        let padded = k.next_multiple_of(trig::LANES);
        Self {
            positions: vec![0.0; padded],
            sines: vec![0.0; padded],
            cosines: vec![0.0; padded],
            axes: vec![Vector3::zeros(); k],
            origins: vec![Vector3::zeros(); k],
            tip: Pose::IDENTITY,
        }
    }

    /// The tip pose computed by the last [`Chain::forward_kinematics`] or
    /// [`Chain::jacobian`] call.
    pub fn tip_pose(&self) -> Pose {
        self.tip
    }

    /// The same pose as an isometry (built on demand: evaluations keep the matrix form).
    pub fn tip_isometry(&self) -> Isometry3<f64> {
        let rotation = Rotation3::from_matrix_unchecked(self.tip.rotation);
        Isometry3::from_parts(
            Translation3::from(self.tip.position),
            UnitQuaternion::from_rotation_matrix(&rotation),
        )
    }
}

impl Chain {
    /// Forward kinematics: walks the chain, stores each joint's motion, axis and origin (base
    /// coordinates) in `data` and returns the tip pose. `q.len()` must equal [`Chain::dof`].
    pub fn forward_kinematics(&self, q: &[f64], data: &mut ChainData) -> Pose {
        assert_eq!(q.len(), self.dof(), "q has the wrong length for this chain");
        assert_eq!(
            data.axes.len(),
            self.layout.links.len(),
            "the ChainData was made for another chain"
        );
        // Every sine and cosine first, all at once: they depend on q alone, and out of the
        // pose loop they neither interrupt it nor make it spill the pose around them.
        for (link, position) in self.layout.links.iter().zip(&mut data.positions) {
            *position = link.multiplier * q[link.variable] + link.offset;
        }
        trig::sin_cos(&data.positions, &mut data.sines, &mut data.cosines);
        let mut frame = Pose::IDENTITY;
        let motions = data
            .positions
            .iter()
            .zip(&data.sines)
            .zip(&data.cosines)
            .zip(&self.layout.links)
            .map(|(((&position, &sin), &cos), link)| {
                if link.prismatic {
                    JointMotion::Translation(position)
                } else {
                    JointMotion::Rotation { sin, cos }
                }
            });
        let scratch = motions.zip(&mut data.axes).zip(&mut data.origins);
        for (link, ((motion, axis), origin)) in self.layout.links.iter().zip(scratch) {
            frame.then(&link.origin);
            *origin = frame.position;
            *axis = match link.axis {
                Axis::X => frame.advance::<0, 1, 2>(motion),
                Axis::Y => frame.advance::<1, 2, 0>(motion),
                Axis::Z => frame.advance::<2, 0, 1>(motion),
            };
        }
        frame.then(&self.layout.tip);
        data.tip = frame;
        frame
    }

    /// The 6×n geometric Jacobian at `q`, rows `[vx vy vz wx wy wz]` in base axes with the tip
    /// origin as reference point, written into `out`. Also runs forward kinematics, so
    /// `data.tip_pose()` is valid afterwards. A mimic joint adds `multiplier ×` its column to
    /// its primary's column. `out`'s columns are contiguous (an owned matrix's are).
    pub fn jacobian(&self, q: &[f64], data: &mut ChainData, mut out: faer::MatMut<'_, f64>) {
        assert_eq!(out.nrows(), 6);
        assert_eq!(out.ncols(), self.dof());
        let tip = self.forward_kinematics(q, data).position;
        let scratch = data.axes.iter().zip(&data.origins);
        for (link, (axis, origin)) in self.layout.links.iter().zip(scratch) {
            let z = *axis * link.multiplier;
            let (linear, angular) = if link.prismatic {
                (z, Vector3::zeros())
            } else {
                (z.cross(&(tip - origin)), z)
            };
            // As a slice: indexing a faer column checks and strides every entry.
            let column = out
                .as_mut()
                .col_mut(link.variable)
                .try_as_col_major_mut()
                .expect("an owned matrix has contiguous columns")
                .as_slice_mut();
            let values = [
                linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
            ];
            if link.first {
                column.copy_from_slice(&values);
            } else {
                column
                    .iter_mut()
                    .zip(values)
                    .for_each(|(c, value)| *c += value);
            }
        }
    }

    /// Expresses a 6×n base-axes Jacobian in tip axes (both 3-row blocks rotated by Rᵀ).
    pub fn to_tip_axes(rotation: &Matrix3<f64>, mut jacobian: faer::MatMut<'_, f64>) {
        let rt = rotation.transpose();
        for j in 0..jacobian.ncols() {
            for block in [0, 3] {
                let v = Vector3::new(
                    jacobian[(block, j)],
                    jacobian[(block + 1, j)],
                    jacobian[(block + 2, j)],
                );
                let w = rt * v;
                for r in 0..3 {
                    jacobian[(block + r, j)] = w[r];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{load_chain, ChainSpec};
    use std::path::Path;

    /// The IRB 2000's URDF has coordinate axes and rpy = 0 everywhere: its layout must be all
    /// fast path (no fixed rotation to compose, no axis change). Correctness of every path is
    /// checked in tests/jacobian_fd.rs; this checks that the fast one is taken.
    #[test]
    fn coordinate_axes_without_origin_rotations_need_no_matrix_products() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/irb2000/irb2000.urdf");
        let chain = load_chain(&path, &ChainSpec::default()).unwrap();
        let layout = &chain.layout;
        let axes: Vec<Axis> = layout.links.iter().map(|l| l.axis).collect();
        use Axis::*;
        assert_eq!(axes, [Z, Y, Y, X, Y, X]);
        assert!(layout.links.iter().all(|l| l.origin.rotation.is_none()));
        assert!(layout.tip.rotation.is_none());
        assert!(layout.links.iter().all(|l| l.multiplier == 1.0 && l.first));
    }

    /// A negative coordinate axis keeps the fast path with the sign in multiplier and offset;
    /// a tilted one turns into e_z of a rotated frame, rotating the next origin back.
    #[test]
    fn negative_and_tilted_axes() {
        let joint = |name: &str, parent: &str, child: &str, axis: &str, mimic: &str| {
            format!(
                r#"<joint name="{name}" type="revolute"><parent link="{parent}"/>
                <child link="{child}"/><axis xyz="{axis}"/>{mimic}
                <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
            )
        };
        let urdf = format!(
            r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
            {}{}{}</robot>"#,
            joint("j1", "a", "b", "0 -1 0", ""),
            joint(
                "j2",
                "b",
                "c",
                "0 -2 0",
                r#"<mimic joint="j1" multiplier="2" offset="0.5"/>"#
            ),
            joint("j3", "c", "d", "0 0.6 0.8", ""),
        );
        let chain = crate::load_chain_from_str(&urdf, &ChainSpec::default()).unwrap();
        let links = &chain.layout.links;
        assert_eq!(links[0].axis, Axis::Y);
        assert_eq!((links[0].multiplier, links[0].offset), (-1.0, 0.0));
        assert_eq!(links[1].axis, Axis::Y);
        assert_eq!((links[1].multiplier, links[1].offset), (-2.0, -0.5));
        assert!(links[0].first && !links[1].first);
        assert_eq!(links[2].axis, Axis::Z);
        let basis = links[2]
            .origin
            .rotation
            .expect("a tilted axis rotates its frame");
        assert!((basis.column(2) - Vector3::new(0.0, 0.6, 0.8)).norm() < 1e-15);
        let back = chain
            .layout
            .tip
            .rotation
            .expect("and the tip offset rotates back");
        assert!((back * basis - Matrix3::identity()).norm() < 1e-15);
    }
}
