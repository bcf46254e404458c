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
    #[error("{0} is not a regular file")]
    NotAFile(String),
    #[error("{what} is larger than {limit} bytes, the most ikd reads as a URDF")]
    TooLarge { what: String, limit: u64 },
    #[error(
        "{file} is a xacro file ({why}): expand it with xacro first (`xacro <file> > robot.urdf`)"
    )]
    Xacro { file: String, why: String },
    #[error("malformed URDF: {0}")]
    Malformed(String),
    #[error("the URDF has no <link>")]
    NoLinks,
    #[error("the URDF has two {element}s named '{name}'")]
    Duplicate { element: &'static str, name: String },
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
    #[error("joint '{0}' has the position range [0, 0], so it cannot move (a <limit> without lower and upper reads as 0 before URDF 1.2): write its range, or make it continuous or fixed")]
    ZeroRange(String),
    #[error("joint '{0}' has no <limit> (URDF requires lower, upper and velocity for revolute and prismatic joints)")]
    MissingLimit(String),
    #[error("joint '{joint}' mimics '{primary}', which {why}")]
    BadMimic {
        joint: String,
        primary: String,
        why: &'static str,
    },
    #[error("joint '{joint}' mimics '{primary}', which is itself a mimic joint")]
    MimicOfMimic { joint: String, primary: String },
    #[error("the chain from '{base}' to '{tip}' has no moving joint")]
    NoMovingJoint { base: String, tip: String },
    #[error("invalid task: {0}")]
    Task(String),
}

impl ModelError {
    /// Whether the message names the file (errors about the file as a whole, from
    /// [`crate::Urdf::read`]); chain errors name elements only.
    pub fn names_file(&self) -> bool {
        matches!(
            self,
            ModelError::Io { .. }
                | ModelError::NotAFile(_)
                | ModelError::TooLarge { .. }
                | ModelError::Xacro { .. }
                | ModelError::Malformed(_)
        )
    }

    /// A short, stable name of what is wrong, for tables and counts.
    pub fn kind(&self) -> &'static str {
        match self {
            ModelError::Io { .. } => "unreadable file",
            ModelError::NotAFile(_) => "not a regular file",
            ModelError::TooLarge { .. } => "file too large",
            ModelError::Xacro { .. } => "needs xacro",
            ModelError::Malformed(_) => "malformed URDF",
            ModelError::NoLinks => "no links",
            ModelError::Duplicate { .. } => "duplicate name",
            ModelError::UnknownLink(_) => "unknown link",
            ModelError::DanglingJoint { .. } => "joint names a missing link",
            ModelError::MultipleParents(_) => "link with two parents",
            ModelError::Cycle(_) => "cycle",
            ModelError::AmbiguousRoot(..) => "several roots",
            ModelError::AmbiguousTip { .. } => "several leaves",
            ModelError::NotAChain { .. } => "tip not below base",
            ModelError::UnsupportedJoint {
                kind: "floating", ..
            } => "floating joint on the chain",
            ModelError::UnsupportedJoint { kind: "planar", .. } => "planar joint on the chain",
            ModelError::UnsupportedJoint { .. } => "unsupported joint on the chain",
            ModelError::ZeroAxis(_) => "zero joint axis",
            ModelError::NonFinite { .. } => "non-finite number",
            ModelError::EmptyRange { .. } => "empty joint range",
            ModelError::ZeroRange(_) => "joint range [0, 0]",
            ModelError::MissingLimit(_) => "joint without <limit>",
            ModelError::BadMimic { .. } | ModelError::MimicOfMimic { .. } => "unusable mimic",
            ModelError::NoMovingJoint { .. } => "no moving joint (fixed joints only)",
            ModelError::Task(_) => "invalid task",
        }
    }
}
