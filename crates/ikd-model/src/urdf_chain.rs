//! URDF → [`Chain`]: the link/joint tree of a parsed URDF, checked once, and the serial chains
//! between any base and tip link taken out of it. Off-chain joints and all geometry are
//! ignored. Every step is linear in the number of links and joints.

use crate::chain::{Chain, ChainJoint, JointKind, Variable};
use crate::kinematics::Layout;
use crate::urdf_xml;
use crate::ModelError;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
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
    Urdf::read(path)?.chain(spec)
}

/// Loads the chain `spec` names from URDF text.
pub fn load_chain_from_str(text: &str, spec: &ChainSpec) -> Result<Chain, ModelError> {
    Urdf::parse(text)?.chain(spec)
}

/// A parsed URDF whose links and joints form a forest: read once, then any number of chains
/// taken out of it.
#[derive(Debug)]
pub struct Urdf {
    robot: urdf_rs::Robot,
    warnings: Vec<String>,
    /// Link name → index into `robot.links`.
    link_index: HashMap<String, usize>,
    /// Joint name → index into `robot.joints`.
    joint_index: HashMap<String, usize>,
    /// Per link: the joint whose child it is.
    parent_joint: Vec<Option<usize>>,
    /// Per link: its child links, in file order.
    children: Vec<Vec<usize>>,
}

impl Urdf {
    /// Reads and checks a URDF file (a regular file of at most
    /// [`urdf_xml::MAX_URDF_BYTES`]).
    pub fn read(path: &Path) -> Result<Self, ModelError> {
        let text = urdf_xml::read_text(path)?;
        let display = path.display().to_string();
        Self::from_text(&text, &display).map_err(|e| match e {
            ModelError::Malformed(message) => {
                ModelError::Malformed(format!("{display}: {message}"))
            }
            other => other,
        })
    }

    /// Parses and checks URDF text.
    pub fn parse(text: &str) -> Result<Self, ModelError> {
        Self::from_text(text, "the URDF text")
    }

    fn from_text(text: &str, file: &str) -> Result<Self, ModelError> {
        let urdf_xml::Kinematics { robot, warnings } = urdf_xml::parse(text, file)?;
        let mut link_index = HashMap::with_capacity(robot.links.len());
        for (i, link) in robot.links.iter().enumerate() {
            if link_index.insert(link.name.clone(), i).is_some() {
                return Err(ModelError::Duplicate {
                    element: "link",
                    name: link.name.clone(),
                });
            }
        }
        let mut joint_index = HashMap::with_capacity(robot.joints.len());
        let mut parent_joint = vec![None; robot.links.len()];
        let mut children = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            if joint_index.insert(joint.name.clone(), j).is_some() {
                return Err(ModelError::Duplicate {
                    element: "joint",
                    name: joint.name.clone(),
                });
            }
            let index_of = |link: &String| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| ModelError::DanglingJoint {
                        joint: joint.name.clone(),
                        link: link.clone(),
                    })
            };
            let parent = index_of(&joint.parent.link)?;
            let child = index_of(&joint.child.link)?;
            if parent_joint[child].replace(j).is_some() {
                return Err(ModelError::MultipleParents(joint.child.link.clone()));
            }
            children[parent].push(child);
        }
        let urdf = Self {
            robot,
            warnings,
            link_index,
            joint_index,
            parent_joint,
            children,
        };
        urdf.check_acyclic()?;
        Ok(urdf)
    }

    /// The `<robot name>`.
    pub fn robot_name(&self) -> &str {
        &self.robot.name
    }

    /// The number of links.
    pub fn links(&self) -> usize {
        self.robot.links.len()
    }

    /// What was skipped while reading (unexpanded xacro elements outside the kinematics), one
    /// line each with its line number.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Links without a parent joint, in file order.
    pub fn roots(&self) -> Vec<&str> {
        (0..self.robot.links.len())
            .filter(|&l| self.parent_joint[l].is_none())
            .map(|l| self.link_name(l))
            .collect()
    }

    /// Links without children at or below `link`, in depth-first file order.
    pub fn leaves_below(&self, link: &str) -> Result<Vec<&str>, ModelError> {
        let start = self.require_link(link)?;
        let mut leaves = Vec::new();
        let mut stack = vec![start];
        while let Some(l) = stack.pop() {
            if self.children[l].is_empty() {
                leaves.push(self.link_name(l));
            } else {
                stack.extend(self.children[l].iter().rev());
            }
        }
        Ok(leaves)
    }

    /// The serial chain `spec` names.
    pub fn chain(&self, spec: &ChainSpec) -> Result<Chain, ModelError> {
        let base = match &spec.base {
            Some(b) => self.require_link(b)?,
            None => self.unique_root()?,
        };
        let tip = match &spec.tip {
            Some(t) => self.require_link(t)?,
            None => self.unique_leaf_below(base)?,
        };
        let path = self.joint_path(base, tip)?;
        let mut chain = ChainBuilder { urdf: self }.build(base, tip, &path)?;
        chain.warnings = self.warnings.clone();
        Ok(chain)
    }

    fn link_name(&self, link: usize) -> &str {
        &self.robot.links[link].name
    }

    /// A link reached from no root lies on a cycle or below one (each link has at most one
    /// parent): one depth-first pass from the roots finds them all.
    fn check_acyclic(&self) -> Result<(), ModelError> {
        let mut reached = vec![false; self.robot.links.len()];
        let mut stack: Vec<usize> = (0..reached.len())
            .filter(|&l| self.parent_joint[l].is_none())
            .collect();
        while let Some(l) = stack.pop() {
            reached[l] = true;
            stack.extend(&self.children[l]);
        }
        let Some(unreached) = reached.iter().position(|r| !r) else {
            return Ok(());
        };
        // Walk up from it until a link repeats: that link is on the cycle.
        let mut seen = vec![false; reached.len()];
        let mut link = unreached;
        while !seen[link] {
            seen[link] = true;
            let joint = self.parent_joint[link].expect("an unreached link has a parent");
            link = self.link_index[&self.robot.joints[joint].parent.link];
        }
        Err(ModelError::Cycle(self.link_name(link).to_string()))
    }

    fn require_link(&self, name: &str) -> Result<usize, ModelError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| ModelError::UnknownLink(name.to_string()))
    }

    fn unique_root(&self) -> Result<usize, ModelError> {
        let roots: Vec<usize> = (0..self.robot.links.len())
            .filter(|&l| self.parent_joint[l].is_none())
            .collect();
        match roots.as_slice() {
            [root] => Ok(*root),
            _ => Err(ModelError::AmbiguousRoot(
                roots.len(),
                self.roots().join(", "),
            )),
        }
    }

    fn unique_leaf_below(&self, base: usize) -> Result<usize, ModelError> {
        let base_name = self.link_name(base);
        let leaves = self.leaves_below(base_name)?;
        match leaves.as_slice() {
            [leaf] if *leaf != base_name => Ok(self.link_index[*leaf]),
            _ => Err(ModelError::AmbiguousTip {
                base: base_name.to_string(),
                leaves: leaves.join(", "),
            }),
        }
    }

    /// The joints from `base` down to `tip`, in kinematic order.
    fn joint_path(&self, base: usize, tip: usize) -> Result<Vec<&urdf_rs::Joint>, ModelError> {
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            let Some(j) = self.parent_joint[link] else {
                return Err(ModelError::NotAChain {
                    base: self.link_name(base).to_string(),
                    tip: self.link_name(tip).to_string(),
                });
            };
            let joint = &self.robot.joints[j];
            path.push(joint);
            link = self.link_index[&joint.parent.link];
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
        _ if limit.lower == 0.0 && limit.upper == 0.0 => {
            return Err(ModelError::ZeroRange(joint.name.clone()))
        }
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

/// A moving joint of the path before its variable is known.
struct Moving<'u> {
    joint: &'u urdf_rs::Joint,
    kind: JointKind,
    origin: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
}

/// What drives a moving joint: `(variable, multiplier, offset)`.
type Driver = (usize, f64, f64);

struct ChainBuilder<'u> {
    urdf: &'u Urdf,
}

impl<'u> ChainBuilder<'u> {
    fn build(
        &self,
        base: usize,
        tip: usize,
        path: &[&'u urdf_rs::Joint],
    ) -> Result<Chain, ModelError> {
        let mut moving = Vec::new();
        let mut pending = Isometry3::identity();
        for joint in path {
            let origin = joint_origin(joint)?;
            let Some(kind) = moving_kind(joint)? else {
                pending *= origin;
                continue;
            };
            let axis = finite3(&joint.axis.xyz, &joint.name, "axis xyz")?;
            let axis = Unit::try_new(axis, 1e-12)
                .ok_or_else(|| ModelError::ZeroAxis(joint.name.clone()))?;
            moving.push(Moving {
                joint,
                kind,
                origin: pending * origin,
                axis,
            });
            pending = Isometry3::identity();
        }
        let (variables, drivers) = self.variables(&moving)?;
        let joints = moving
            .into_iter()
            .zip(drivers)
            .map(|(m, (variable, multiplier, offset))| ChainJoint {
                name: m.joint.name.clone(),
                kind: m.kind,
                origin: m.origin,
                axis: m.axis,
                variable,
                multiplier,
                offset,
            })
            .collect::<Vec<_>>();
        let base = self.urdf.link_name(base).to_string();
        let tip = self.urdf.link_name(tip).to_string();
        if variables.is_empty() {
            return Err(ModelError::NoMovingJoint { base, tip });
        }
        Ok(Chain {
            robot_name: self.urdf.robot.name.clone(),
            base,
            tip,
            layout: Layout::new(&joints, &pending),
            joints,
            variables,
            tip_offset: pending,
            warnings: Vec::new(),
        })
    }

    /// The chain's variables and, per moving joint, `(variable, multiplier, offset)`.
    ///
    /// A joint without `<mimic>` is its own variable. A mimic joint follows its primary
    /// (position = multiplier · primary + offset, as the URDF spec says), also when the primary
    /// is not on the chain (a gripper's second finger mimicking the first): the primary's
    /// position is then a variable of this chain, with the primary's limits. Variables come in
    /// the order their joints (or, for an off-chain primary, its first mimic) appear.
    fn variables(&self, moving: &[Moving<'u>]) -> Result<(Vec<Variable>, Vec<Driver>), ModelError> {
        let mut variables = Vec::new();
        // Primary joint name → its variable.
        let mut by_primary: HashMap<&str, usize> = HashMap::new();
        for m in moving.iter().filter(|m| m.joint.mimic.is_none()) {
            by_primary.insert(m.joint.name.as_str(), usize::MAX);
        }
        let mut assign = |joint: &'u urdf_rs::Joint,
                          kind: JointKind,
                          variables: &mut Vec<Variable>|
         -> Result<usize, ModelError> {
            match by_primary.get(joint.name.as_str()) {
                Some(&v) if v != usize::MAX => Ok(v),
                _ => {
                    variables.push(variable_of(joint, kind)?);
                    by_primary.insert(joint.name.as_str(), variables.len() - 1);
                    Ok(variables.len() - 1)
                }
            }
        };
        let mut drivers = Vec::with_capacity(moving.len());
        // First pass: the chain's own primaries, and off-chain primaries at their first mimic.
        for m in moving {
            let Some(mimic) = &m.joint.mimic else {
                drivers.push((assign(m.joint, m.kind, &mut variables)?, 1.0, 0.0));
                continue;
            };
            let multiplier = mimic.multiplier.unwrap_or(1.0);
            let offset = mimic.offset.unwrap_or(0.0);
            if !multiplier.is_finite() || !offset.is_finite() {
                return Err(ModelError::NonFinite {
                    element: format!("joint '{}'", m.joint.name),
                    field: "mimic multiplier/offset",
                });
            }
            let primary = self.primary_of(m.joint, &mimic.joint)?;
            let on_chain = moving.iter().any(|o| std::ptr::eq(o.joint, primary.0));
            let variable = if on_chain {
                usize::MAX // resolved below, once every on-chain primary has its variable
            } else {
                assign(primary.0, primary.1, &mut variables)?
            };
            drivers.push((variable, multiplier, offset));
        }
        for (m, driver) in moving.iter().zip(&mut drivers) {
            if driver.0 == usize::MAX {
                let primary = &m
                    .joint
                    .mimic
                    .as_ref()
                    .expect("only mimics are unresolved")
                    .joint;
                driver.0 = by_primary[primary.as_str()];
            }
        }
        Ok((variables, drivers))
    }

    /// The joint `joint` mimics: a moving joint of the URDF that is no mimic itself.
    fn primary_of(
        &self,
        joint: &urdf_rs::Joint,
        primary: &str,
    ) -> Result<(&'u urdf_rs::Joint, JointKind), ModelError> {
        let refuse = |why: &'static str| ModelError::BadMimic {
            joint: joint.name.clone(),
            primary: primary.to_string(),
            why,
        };
        let Some(&index) = self.urdf.joint_index.get(primary) else {
            return Err(refuse("is not in the URDF"));
        };
        let target = &self.urdf.robot.joints[index];
        if target.mimic.is_some() {
            return Err(ModelError::MimicOfMimic {
                joint: joint.name.clone(),
                primary: primary.to_string(),
            });
        }
        match moving_kind(target) {
            Ok(Some(kind)) => Ok((target, kind)),
            Ok(None) => Err(refuse("is a fixed joint")),
            Err(_) => Err(refuse("is not a revolute, continuous or prismatic joint")),
        }
    }
}
