use std::path::PathBuf;

/// Everything that can be wrong with a URDF or a chain request. Each variant names the
/// element at fault so that a user can find it in their file.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0} is a xacro file: expand it first (e.g. `xacro {0} > robot.urdf`)")]
    Xacro(String),
    #[error("malformed URDF: {0}")]
    Malformed(String),
    #[error("link '{0}' is not in the URDF")]
    UnknownLink(String),
    #[error("joint '{joint}' names link '{link}', which is not in the URDF")]
    DanglingJoint { joint: String, link: String },
    #[error("link '{0}' has more than one parent joint (the URDF is not a tree)")]
    MultipleParents(String),
    #[error("the URDF's joints form a cycle through link '{0}'")]
    Cycle(String),
    #[error("the URDF has {0} root links ({1}); name the base link")]
    AmbiguousRoot(usize, String),
    #[error("link '{base}' has several leaves below it ({leaves}); name the tip link")]
    AmbiguousTip { base: String, leaves: String },
    #[error("link '{tip}' is not below link '{base}': there is no serial chain between them")]
    NotAChain { base: String, tip: String },
    #[error("joint '{joint}' is {kind}: ikd serves serial chains of revolute, continuous, prismatic and fixed joints")]
    UnsupportedJoint { joint: String, kind: &'static str },
    #[error("joint '{0}' has a zero rotation/translation axis")]
    ZeroAxis(String),
    #[error("{element} has a non-finite number in {field}")]
    NonFinite {
        element: String,
        field: &'static str,
    },
    #[error("joint '{joint}' has an empty position range (lower {lower} >= upper {upper})")]
    EmptyRange {
        joint: String,
        lower: f64,
        upper: f64,
    },
    #[error("joint '{0}' has no <limit> (URDF requires lower, upper and velocity for revolute and prismatic joints)")]
    MissingLimit(String),
    #[error("joint '{joint}' mimics '{primary}', which is not a moving joint on the chain")]
    MimicOffChain { joint: String, primary: String },
    #[error("joint '{joint}' mimics '{primary}', which is itself a mimic joint")]
    MimicOfMimic { joint: String, primary: String },
    #[error("the chain from '{base}' to '{tip}' has no moving joint")]
    NoMovingJoint { base: String, tip: String },
    #[error("invalid task: {0}")]
    Task(String),
}
