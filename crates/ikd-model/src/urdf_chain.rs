//! URDF → [`Chain`]: validation of the link/joint tree and extraction of the serial chain
//! between a base and a tip link. Off-chain joints and all geometry are ignored.

use crate::chain::{Chain, ChainJoint, JointKind, Variable};
use crate::kinematics::Layout;
use crate::ModelError;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use urdf_rs::JointType;

/// Which chain to extract. `None` picks the default: the unique root link as base, and the
/// unique leaf below the base as tip.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChainSpec {
    pub base: Option<String>,
    pub tip: Option<String>,
}

/// Loads the chain `spec` names from the URDF file at `path`.
pub fn load_chain(path: &Path, spec: &ChainSpec) -> Result<Chain, ModelError> {
    let display = path.display().to_string();
    if path.extension().is_some_and(|e| e == "xacro") {
        return Err(ModelError::Xacro(display));
    }
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_chain_from_str(&text, spec).map_err(|e| match e {
        ModelError::Xacro(_) => ModelError::Xacro(display),
        ModelError::Malformed(message) => ModelError::Malformed(format!("{display}: {message}")),
        other => other,
    })
}

/// Loads the chain `spec` names from URDF text.
pub fn load_chain_from_str(text: &str, spec: &ChainSpec) -> Result<Chain, ModelError> {
    if text.contains("xmlns:xacro") || text.contains("<xacro:") {
        return Err(ModelError::Xacro("the URDF text".into()));
    }
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| ModelError::Malformed(e.to_string()))?;
    let tree = Tree::new(&robot)?;
    let base = match &spec.base {
        Some(b) => tree.require_link(b)?.to_string(),
        None => tree.unique_root()?.to_string(),
    };
    let tip = match &spec.tip {
        Some(t) => tree.require_link(t)?.to_string(),
        None => tree.unique_leaf_below(&base)?.to_string(),
    };
    let path = tree.joint_path(&base, &tip)?;
    build_chain(&robot.name, &base, &tip, &path)
}

/// Parent/child relations of a URDF, checked to be a forest without cycles.
struct Tree<'a> {
    links: HashSet<&'a str>,
    /// child link → the joint whose child it is.
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// parent link → child links, in file order.
    children: HashMap<&'a str, Vec<&'a str>>,
    link_order: Vec<&'a str>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, ModelError> {
        let link_order: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        let links: HashSet<&str> = link_order.iter().copied().collect();
        let mut parent_joint = HashMap::new();
        let mut children: HashMap<&str, Vec<&str>> = HashMap::new();
        for joint in &robot.joints {
            for link in [&joint.parent.link, &joint.child.link] {
                if !links.contains(link.as_str()) {
                    return Err(ModelError::DanglingJoint {
                        joint: joint.name.clone(),
                        link: link.clone(),
                    });
                }
            }
            let child = joint.child.link.as_str();
            if parent_joint.insert(child, joint).is_some() {
                return Err(ModelError::MultipleParents(child.to_string()));
            }
            children
                .entry(joint.parent.link.as_str())
                .or_default()
                .push(child);
        }
        let tree = Self {
            links,
            parent_joint,
            children,
            link_order,
        };
        tree.check_acyclic()?;
        Ok(tree)
    }

    fn check_acyclic(&self) -> Result<(), ModelError> {
        for &start in &self.link_order {
            let mut seen = HashSet::new();
            let mut link = start;
            while let Some(joint) = self.parent_joint.get(link) {
                if !seen.insert(link) {
                    return Err(ModelError::Cycle(link.to_string()));
                }
                link = joint.parent.link.as_str();
            }
        }
        Ok(())
    }

    fn require_link<'s>(&self, name: &'s str) -> Result<&'s str, ModelError> {
        if self.links.contains(name) {
            Ok(name)
        } else {
            Err(ModelError::UnknownLink(name.to_string()))
        }
    }

    fn unique_root(&self) -> Result<&'a str, ModelError> {
        let roots: Vec<&str> = self
            .link_order
            .iter()
            .copied()
            .filter(|l| !self.parent_joint.contains_key(l))
            .collect();
        match roots.as_slice() {
            [root] => Ok(root),
            _ => Err(ModelError::AmbiguousRoot(roots.len(), roots.join(", "))),
        }
    }

    fn unique_leaf_below(&self, base: &str) -> Result<&'a str, ModelError> {
        let mut leaves = Vec::new();
        let mut stack = vec![base];
        while let Some(link) = stack.pop() {
            match self.children.get(link) {
                Some(kids) if !kids.is_empty() => stack.extend(kids.iter().copied()),
                _ => leaves.push(link),
            }
        }
        match leaves.as_slice() {
            [leaf] if *leaf != base => Ok(self.link_order.iter().find(|l| *l == leaf).unwrap()),
            _ => Err(ModelError::AmbiguousTip {
                base: base.to_string(),
                leaves: leaves.join(", "),
            }),
        }
    }

    /// The joints from `base` down to `tip`, in kinematic order.
    fn joint_path(&self, base: &str, tip: &str) -> Result<Vec<&'a urdf_rs::Joint>, ModelError> {
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            let Some(joint) = self.parent_joint.get(link) else {
                return Err(ModelError::NotAChain {
                    base: base.to_string(),
                    tip: tip.to_string(),
                });
            };
            path.push(*joint);
            link = joint.parent.link.as_str();
        }
        path.reverse();
        Ok(path)
    }
}

fn finite3(
    v: &urdf_rs::Vec3,
    element: &str,
    field: &'static str,
) -> Result<Vector3<f64>, ModelError> {
    if v.0.iter().all(|x| x.is_finite()) {
        Ok(Vector3::new(v.0[0], v.0[1], v.0[2]))
    } else {
        Err(ModelError::NonFinite {
            element: format!("joint '{element}'"),
            field,
        })
    }
}

fn joint_origin(joint: &urdf_rs::Joint) -> Result<Isometry3<f64>, ModelError> {
    let xyz = finite3(&joint.origin.xyz, &joint.name, "origin xyz")?;
    let rpy = finite3(&joint.origin.rpy, &joint.name, "origin rpy")?;
    Ok(Isometry3::from_parts(
        Translation3::from(xyz),
        UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z),
    ))
}

fn moving_kind(joint: &urdf_rs::Joint) -> Result<Option<JointKind>, ModelError> {
    let unsupported = |kind| ModelError::UnsupportedJoint {
        joint: joint.name.clone(),
        kind,
    };
    match joint.joint_type {
        JointType::Fixed => Ok(None),
        JointType::Revolute => Ok(Some(JointKind::Revolute)),
        JointType::Continuous => Ok(Some(JointKind::Continuous)),
        JointType::Prismatic => Ok(Some(JointKind::Prismatic)),
        JointType::Floating => Err(unsupported("floating")),
        JointType::Planar => Err(unsupported("planar")),
        JointType::Spherical => Err(unsupported("spherical")),
    }
}

fn variable_of(joint: &urdf_rs::Joint, kind: JointKind) -> Result<Variable, ModelError> {
    let limit = &joint.limit;
    let non_finite = |field| ModelError::NonFinite {
        element: format!("joint '{}'", joint.name),
        field,
    };
    if limit.lower.is_nan() || limit.upper.is_nan() {
        return Err(non_finite("limit lower/upper"));
    }
    if limit.velocity.is_nan() {
        return Err(non_finite("limit velocity"));
    }
    // urdf-rs fills an absent <limit> with zeros; a zero range with zero speed is that.
    let absent = limit.lower == 0.0 && limit.upper == 0.0 && limit.velocity == 0.0;
    let position_limits = match kind {
        JointKind::Continuous => None,
        _ if absent => return Err(ModelError::MissingLimit(joint.name.clone())),
        // URDF ≥ 1.2 writes an omitted bound as ±inf: unlimited on that side is unlimited.
        _ if limit.lower.is_infinite() || limit.upper.is_infinite() => None,
        _ if limit.lower >= limit.upper => {
            return Err(ModelError::EmptyRange {
                joint: joint.name.clone(),
                lower: limit.lower,
                upper: limit.upper,
            })
        }
        _ => Some((limit.lower, limit.upper)),
    };
    let velocity_limit =
        (limit.velocity > 0.0 && limit.velocity.is_finite()).then_some(limit.velocity);
    Ok(Variable {
        name: joint.name.clone(),
        kind,
        position_limits,
        velocity_limit,
    })
}

fn build_chain(
    robot_name: &str,
    base: &str,
    tip: &str,
    path: &[&urdf_rs::Joint],
) -> Result<Chain, ModelError> {
    let mut joints = Vec::new();
    let mut variables = Vec::new();
    let mut mimics = Vec::new();
    let mut pending = Isometry3::identity();
    for joint in path {
        let origin = joint_origin(joint)?;
        let Some(kind) = moving_kind(joint)? else {
            pending *= origin;
            continue;
        };
        let axis = finite3(&joint.axis.xyz, &joint.name, "axis xyz")?;
        let axis =
            Unit::try_new(axis, 1e-12).ok_or_else(|| ModelError::ZeroAxis(joint.name.clone()))?;
        let (variable, multiplier, offset) = match &joint.mimic {
            Some(m) => {
                mimics.push((joints.len(), m.joint.clone()));
                let multiplier = m.multiplier.unwrap_or(1.0);
                let offset = m.offset.unwrap_or(0.0);
                if !multiplier.is_finite() || !offset.is_finite() {
                    return Err(ModelError::NonFinite {
                        element: format!("joint '{}'", joint.name),
                        field: "mimic multiplier/offset",
                    });
                }
                (usize::MAX, multiplier, offset)
            }
            None => {
                variables.push(variable_of(joint, kind)?);
                (variables.len() - 1, 1.0, 0.0)
            }
        };
        joints.push(ChainJoint {
            name: joint.name.clone(),
            kind,
            origin: pending * origin,
            axis,
            variable,
            multiplier,
            offset,
        });
        pending = Isometry3::identity();
    }
    // Check every mimic before assigning any variable: an already-resolved mimic would no
    // longer look like one (variable != usize::MAX), hiding a mimic of a mimic.
    let mut resolved = Vec::with_capacity(mimics.len());
    for (index, primary) in mimics {
        let Some(target) = joints.iter().find(|j| j.name == primary) else {
            return Err(ModelError::MimicOffChain {
                joint: joints[index].name.clone(),
                primary,
            });
        };
        if target.variable == usize::MAX {
            return Err(ModelError::MimicOfMimic {
                joint: joints[index].name.clone(),
                primary,
            });
        }
        resolved.push((index, target.variable));
    }
    for (index, variable) in resolved {
        joints[index].variable = variable;
    }
    if variables.is_empty() {
        return Err(ModelError::NoMovingJoint {
            base: base.to_string(),
            tip: tip.to_string(),
        });
    }
    Ok(Chain {
        robot_name: robot_name.to_string(),
        base: base.to_string(),
        tip: tip.to_string(),
        layout: Layout::new(&joints, &pending),
        joints,
        variables,
        tip_offset: pending,
    })
}
