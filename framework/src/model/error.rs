//! Errors raised while loading or using a model.

use thiserror::Error;

/// A model could not be built; `file` names the file (or module) at fault and, when the
/// error has a place in it, `line` and `column` point at the element or attribute.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The URDF file or robot module the error comes from.
    pub file: String,
    /// 1-based line of the element or attribute at fault; 0 when there is none.
    pub line: u32,
    /// 1-based column of the element or attribute at fault; 0 when there is none.
    pub column: u32,
    /// What went wrong, naming the element at fault.
    pub kind: ModelErrorKind,
}

impl ModelError {
    /// An error in `source` with no place in the file.
    pub fn new(source: &str, kind: ModelErrorKind) -> Self {
        Self::at(source, 0, 0, kind)
    }

    /// An error at `line`:`column` of `source` (both 1-based; 0 for none).
    pub fn at(source: &str, line: u32, column: u32, kind: ModelErrorKind) -> Self {
        Self {
            file: source.to_string(),
            line,
            column,
            kind,
        }
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // `file:line:column: message`, the form compilers use, so editors can jump to it.
        if self.line > 0 {
            write!(
                f,
                "{}:{}:{}: {}",
                self.file, self.line, self.column, self.kind
            )
        } else {
            write!(f, "{}: {}", self.file, self.kind)
        }
    }
}

impl std::error::Error for ModelError {}

/// ` <tag>` after an element's owner, or nothing when the error is about the owner itself.
fn tag(element: &str) -> String {
    if element.is_empty() {
        String::new()
    } else {
        format!(" <{element}>")
    }
}

/// What went wrong while building a model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelErrorKind {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Io(String),
    /// The text is not well-formed XML (the place is in the [`ModelError`]).
    #[error("malformed XML: {0}")]
    Xml(String),
    /// The XML is well formed but not a valid URDF.
    #[error("invalid URDF: {0}")]
    Urdf(String),
    /// An element breaks the URDF schema: a missing or malformed attribute or element.
    #[error("{element}: {reason}")]
    Schema {
        /// The element at fault, with its owner, e.g. `link 'x' <inertia>`.
        element: String,
        /// What is wrong, e.g. `missing attribute 'ixy'`.
        reason: String,
    },
    /// Two links share a name.
    #[error("duplicate link name '{0}'")]
    DuplicateLink(String),
    /// Two joints share a name.
    #[error("duplicate joint name '{0}'")]
    DuplicateJoint(String),
    /// A joint names a parent link that does not exist.
    #[error("joint '{joint}' names unknown parent link '{link}'")]
    UnknownParent {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A joint names a child link that does not exist.
    #[error("joint '{joint}' names unknown child link '{link}'")]
    UnknownChild {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A link is the child of more than one joint.
    #[error("link '{link}' is the child of both joint '{first}' and joint '{second}'")]
    SeveralParents {
        /// The link.
        link: String,
        /// First joint.
        first: String,
        /// Second joint.
        second: String,
    },
    /// No link or several links have no parent.
    #[error("the tree must have exactly one root link, found {0:?}")]
    Roots(Vec<String>),
    /// The joints form a cycle.
    #[error("the joints form a cycle through link '{0}'")]
    Cycle(String),
    /// The file has no links.
    #[error("the URDF has no link")]
    Empty,
    /// A mimic joint names a joint that does not exist or cannot be mimicked.
    #[error("joint '{joint}' mimics unknown joint '{master}'")]
    UnknownMimic {
        /// The mimic joint.
        joint: String,
        /// The missing master.
        master: String,
    },
    /// A mimic relation is not between 1-DoF joints, or mimics itself.
    #[error("joint '{joint}' cannot mimic '{master}': {reason}")]
    InvalidMimic {
        /// The mimic joint.
        joint: String,
        /// The master.
        master: String,
        /// Why.
        reason: String,
    },
    /// A link's inertial block is not physically possible.
    #[error("link '{link}'{}: {reason}", tag(.element))]
    InvalidInertia {
        /// The link.
        link: String,
        /// The element at fault (`mass` or `inertia`).
        element: &'static str,
        /// Why.
        reason: String,
    },
    /// A joint's type, axis or limits are not valid.
    #[error("joint '{joint}'{}: {reason}", tag(.element))]
    InvalidJoint {
        /// The joint.
        joint: String,
        /// The element at fault (`axis`, `limit`, ...), empty for the `<joint>` itself.
        element: &'static str,
        /// Why.
        reason: String,
    },
    /// An unknown root joint type was requested.
    #[error("unknown root joint '{0}' (expected one of: fixed, free-flyer, planar)")]
    UnknownRootJoint(String),
    /// A vector has the wrong size for the model.
    #[error("{what} has size {got}, expected {expected}")]
    Size {
        /// Which argument.
        what: &'static str,
        /// Its size.
        got: usize,
        /// The model's size.
        expected: usize,
    },
}
