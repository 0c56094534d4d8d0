//! Building a [`Model`] from URDF text.
//!
//! The text is read with roxmltree, which keeps the place of every element and attribute,
//! so each error names its line and column. roxmltree parses nested elements by
//! recursion, so a linear scan first refuses elements nested deeper than [`MAX_DEPTH`]
//! (XML nested thousands deep would overflow the stack). The elements tact uses are read
//! into a plain description, checked as the URDF specification and urdfdom (the ROS
//! parser Pinocchio uses) read them, then assembled into bodies in linear time.
//!
//! What an absent piece means (the specification's defaults, as urdfdom applies them):
//! - `<origin>` absent: the identity; its `xyz` or `rpy` absent: zeros.
//! - `<axis>` absent: `1 0 0`; inside it, `xyz` is required.
//! - `<limit>`: required on revolute and prismatic joints, optional on continuous ones;
//!   `lower` and `upper` absent: 0; `effort` and `velocity` are required (urdfdom refuses
//!   a `<limit>` without them too) and must be positive.
//! - `<mimic>`: `joint` is required; `multiplier` absent: 1, `offset` absent: 0.
//! - `<inertial>` absent: a massless link. Inside it `<mass value>` and `<inertia>` with
//!   all six entries are required; `<origin>` is optional.
//!
//! Elements tact does not use (`<visual>`, `<collision>`, `<dynamics>`, `<transmission>`,
//! `<gazebo>`, ...) are not read.

use super::{Frame, Joint, JointKind, Mimic, Model, ModelError, ModelErrorKind, RootJoint};
use crate::spatial::{SpatialInertia, Transform};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use roxmltree::{Document, Node};
use std::collections::HashMap;

/// Relative tolerance of the inertia checks, on the largest principal moment: URDF files
/// print inertias with 4 to 6 significant digits, so a thin rod (`a + b = c` exactly)
/// misses the triangle inequality by up to ~1e-4 of its moments after printing.
const INERTIA_REL_TOL: f64 = 1e-4;

/// Absolute tolerance of the inertia checks (kg·m²): a milligram at a millimetre.
/// Exporters leave values such as `ixz="2.4e-35"` in otherwise zero inertias.
const INERTIA_ABS_TOL: f64 = 1e-12;

/// The deepest nesting of elements read: tinyxml2's limit, with which urdfdom and so
/// Pinocchio read URDFs (published files nest under 10 deep).
const MAX_DEPTH: usize = 500;

pub(super) fn load(xml: &str, root: RootJoint, source: &str) -> Result<Model, ModelError> {
    if let Some(at) = too_deep(xml) {
        let p = text_pos(xml, at);
        return Err(ModelError::at(
            source,
            p.0,
            p.1,
            ModelErrorKind::Xml(format!(
                "elements nested more than {MAX_DEPTH} deep (tinyxml2, the XML reader of \
                 urdfdom and Pinocchio, stops there too)"
            )),
        ));
    }
    let doc = Document::parse(xml).map_err(|e| {
        let mut pos = e.pos();
        if let (roxmltree::Error::DtdDetected, Some(at)) = (&e, xml.find("<!DOCTYPE")) {
            // roxmltree places this one at the start of the text.
            let (row, col) = text_pos(xml, at);
            pos = roxmltree::TextPos::new(row, col);
        }
        // roxmltree ends its message with the place, which the error already carries.
        let mut message = e.to_string();
        let suffix = format!(" at {}:{}", pos.row, pos.col);
        if message.ends_with(&suffix) {
            message.truncate(message.len() - suffix.len());
        }
        ModelError::at(source, pos.row, pos.col, ModelErrorKind::Xml(message))
    })?;
    let reader = Reader { doc: &doc, source };
    let robot = reader.robot()?;
    build(&reader, &robot, root)
}

/// The byte offset of the first element opened more than [`MAX_DEPTH`] deep, if any.
///
/// It follows roxmltree's recursion: one level per start tag that is not self-closing, one
/// back per end tag; comments, CDATA sections and processing instructions are skipped
/// whole, and quoted attribute values inside a tag (which may hold `/>`). Where the text is
/// malformed roxmltree stops at the fault, so counting past it can only over-count.
fn too_deep(xml: &str) -> Option<usize> {
    let b = xml.as_bytes();
    let skip_to = |from: usize, end: &[u8]| {
        b[from..]
            .windows(end.len())
            .position(|w| w == end)
            .map_or(b.len(), |k| from + k + end.len())
    };
    let mut depth = 0usize;
    let mut i = 0;
    while i < b.len() {
        let Some(k) = b[i..].iter().position(|&c| c == b'<') else {
            break;
        };
        i += k;
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = skip_to(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_to(i + 2, b"?>");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i += 2;
        } else if rest.starts_with(b"<!") {
            // A declaration (roxmltree refuses DTDs): no element.
            i += 2;
        } else {
            let start = i;
            i += 1;
            let mut quote = None;
            let mut self_closing = false;
            while i < b.len() {
                let c = b[i];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => {
                        self_closing = b[i - 1] == b'/';
                        i += 1;
                        break;
                    }
                    // Malformed: roxmltree stops here; count the tag as opened.
                    None if c == b'<' => break,
                    None => {}
                }
                i += 1;
            }
            if !self_closing {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Some(start);
                }
            }
        }
    }
    None
}

/// 1-based line and column (in characters) of byte offset `at`.
fn text_pos(xml: &str, at: usize) -> (u32, u32) {
    let before = &xml[..at];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |n| n + 1)..]
        .chars()
        .count()
        + 1;
    (line as u32, col as u32)
}

/// The joint types of the URDF specification.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum JointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

impl JointType {
    fn name(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
        }
    }
}

/// A link as the file gives it; `at` is the byte offset of its element.
struct LinkDesc<'a> {
    name: &'a str,
    at: usize,
    /// The link's inertia (in its own frame), `None` without `<inertial>`.
    inertia: Option<SpatialInertia>,
}

/// A joint as the file gives it; the `*_at` fields are byte offsets of elements.
struct JointDesc<'a> {
    name: &'a str,
    at: usize,
    ty: JointType,
    parent: &'a str,
    parent_at: usize,
    child: &'a str,
    child_at: usize,
    origin: Transform,
    axis: Vector3<f64>,
    limit: Option<LimitDesc>,
    mimic: Option<MimicDesc<'a>>,
}

struct LimitDesc {
    lower: f64,
    upper: f64,
    effort: f64,
    velocity: f64,
}

struct MimicDesc<'a> {
    joint: &'a str,
    multiplier: f64,
    offset: f64,
    at: usize,
}

struct RobotDesc<'a> {
    name: &'a str,
    at: usize,
    links: Vec<LinkDesc<'a>>,
    joints: Vec<JointDesc<'a>>,
}

/// Reads the description out of the document; every error carries its place.
struct Reader<'a, 'input> {
    doc: &'a Document<'input>,
    source: &'a str,
}

impl<'a, 'input> Reader<'a, 'input> {
    /// An error at byte offset `at`.
    fn error(&self, at: usize, kind: ModelErrorKind) -> ModelError {
        let p = self.doc.text_pos_at(at);
        ModelError::at(self.source, p.row, p.col, kind)
    }

    fn schema(&self, at: usize, element: &str, reason: String) -> ModelError {
        self.error(
            at,
            ModelErrorKind::Schema {
                element: element.to_string(),
                reason,
            },
        )
    }

    /// The value of attribute `name`, or an error if it is absent.
    fn required(
        &self,
        node: Node<'a, 'input>,
        what: &str,
        name: &str,
    ) -> Result<&'a str, ModelError> {
        node.attribute(name).ok_or_else(|| {
            self.schema(
                node.range().start,
                what,
                format!("missing attribute '{name}'"),
            )
        })
    }

    /// A name attribute: present and not empty.
    fn name(&self, node: Node<'a, 'input>, what: &str, attr: &str) -> Result<&'a str, ModelError> {
        let v = self.required(node, what, attr)?;
        if v.trim().is_empty() {
            let at = node
                .attribute_node(attr)
                .map_or(node.range().start, |a| a.range().start);
            return Err(self.schema(at, what, format!("attribute '{attr}' is empty")));
        }
        Ok(v)
    }

    /// `N` finite numbers separated by white space from attribute `name`, if present.
    fn numbers<const N: usize>(
        &self,
        node: Node<'a, 'input>,
        what: &str,
        name: &str,
    ) -> Result<Option<[f64; N]>, ModelError> {
        let Some(attr) = node.attribute_node(name) else {
            return Ok(None);
        };
        let at = attr.range().start;
        let text = attr.value();
        let mut out = [0.0; N];
        let mut count = 0;
        for word in text.split_whitespace() {
            let v: f64 = word.parse().map_err(|_| {
                self.schema(
                    at,
                    what,
                    format!("attribute '{name}' is not a number: '{word}'"),
                )
            })?;
            if !v.is_finite() {
                return Err(self.schema(
                    at,
                    what,
                    format!("attribute '{name}' is not finite: '{word}'"),
                ));
            }
            if count < N {
                out[count] = v;
            }
            count += 1;
        }
        if count != N {
            let expected = if N == 1 {
                "one number".to_string()
            } else {
                format!("{N} numbers")
            };
            return Err(self.schema(
                at,
                what,
                format!("attribute '{name}' needs {expected}, got {count}: '{text}'"),
            ));
        }
        Ok(Some(out))
    }

    /// One finite number from attribute `name`, if present.
    fn number(
        &self,
        node: Node<'a, 'input>,
        what: &str,
        name: &str,
    ) -> Result<Option<f64>, ModelError> {
        Ok(self.numbers::<1>(node, what, name)?.map(|[v]| v))
    }

    /// One finite number from attribute `name`, which must be present.
    fn required_number(
        &self,
        node: Node<'a, 'input>,
        what: &str,
        name: &str,
    ) -> Result<f64, ModelError> {
        self.required(node, what, name)?;
        Ok(self
            .number(node, what, name)?
            .expect("the attribute is present"))
    }

    /// The child element `<tag>` of `node`, if any; a second one is an error.
    fn child(
        &self,
        node: Node<'a, 'input>,
        owner: &str,
        tag: &str,
    ) -> Result<Option<Node<'a, 'input>>, ModelError> {
        let mut found = None;
        for c in node
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == tag)
        {
            if found.is_some() {
                return Err(self.schema(
                    c.range().start,
                    &format!("{owner} <{tag}>"),
                    format!("a second <{tag}> (the URDF allows one)"),
                ));
            }
            found = Some(c);
        }
        Ok(found)
    }

    /// The child element `<tag>` of `node`, which must be present.
    fn required_child(
        &self,
        node: Node<'a, 'input>,
        owner: &str,
        tag: &str,
    ) -> Result<Node<'a, 'input>, ModelError> {
        self.child(node, owner, tag)?.ok_or_else(|| {
            self.schema(
                node.range().start,
                owner,
                format!("missing element <{tag}>"),
            )
        })
    }

    /// The pose of an optional `<origin>` child.
    fn origin(&self, node: Node<'a, 'input>, owner: &str) -> Result<Transform, ModelError> {
        let Some(o) = self.child(node, owner, "origin")? else {
            return Ok(Transform::identity());
        };
        let what = format!("{owner} <origin>");
        let xyz = self.numbers::<3>(o, &what, "xyz")?.unwrap_or([0.0; 3]);
        let rpy = self.numbers::<3>(o, &what, "rpy")?.unwrap_or([0.0; 3]);
        Ok(Transform::from_xyz_rpy(xyz, rpy))
    }

    fn robot(&self) -> Result<RobotDesc<'a>, ModelError> {
        let robot = self.doc.root_element();
        if robot.tag_name().name() != "robot" {
            return Err(self.error(
                robot.range().start,
                ModelErrorKind::Urdf(format!(
                    "the root element is <{}>, expected <robot>",
                    robot.tag_name().name()
                )),
            ));
        }
        let mut desc = RobotDesc {
            name: self.name(robot, "<robot>", "name")?,
            at: robot.range().start,
            links: Vec::new(),
            joints: Vec::new(),
        };
        for node in robot.children().filter(|n| n.is_element()) {
            match node.tag_name().name() {
                "link" => desc.links.push(self.link(node)?),
                "joint" => desc.joints.push(self.joint(node)?),
                _ => {}
            }
        }
        Ok(desc)
    }

    fn link(&self, node: Node<'a, 'input>) -> Result<LinkDesc<'a>, ModelError> {
        let name = self.name(node, "<link>", "name")?;
        let owner = format!("link '{name}'");
        let inertia = match self.child(node, &owner, "inertial")? {
            None => None,
            Some(inertial) => Some(self.inertial(inertial, name)?),
        };
        Ok(LinkDesc {
            name,
            at: node.range().start,
            inertia,
        })
    }

    /// The inertia an `<inertial>` element describes, after checking it is physically
    /// possible: mass ≥ 0, principal moments ≥ 0 and obeying the triangle inequality
    /// (each at most the sum of the other two), both up to round-off.
    fn inertial(&self, node: Node<'a, 'input>, link: &str) -> Result<SpatialInertia, ModelError> {
        let owner = format!("link '{link}'");
        let origin = self.origin(node, &owner)?;
        let mass_node = self.required_child(node, &format!("{owner} <inertial>"), "mass")?;
        let m = self.required_number(mass_node, &format!("{owner} <mass>"), "value")?;
        let inertia_node = self.required_child(node, &format!("{owner} <inertial>"), "inertia")?;
        let what = format!("{owner} <inertia>");
        let mut v = [0.0; 6];
        for (k, name) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
            .iter()
            .enumerate()
        {
            v[k] = self.required_number(inertia_node, &what, name)?;
        }
        let bad = |element, at: Node<'a, 'input>, reason| {
            self.error(
                at.range().start,
                ModelErrorKind::InvalidInertia {
                    link: link.to_string(),
                    element,
                    reason,
                },
            )
        };
        if m < 0.0 {
            return Err(bad(
                "mass",
                mass_node,
                format!("the mass is negative ({m} kg)"),
            ));
        }
        let [ixx, ixy, ixz, iyy, iyz, izz] = v;
        let local = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let mut eig: Vec<f64> = SymmetricEigen::new(local)
            .eigenvalues
            .iter()
            .copied()
            .collect();
        eig.sort_by(f64::total_cmp);
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        let tol = INERTIA_REL_TOL * a.abs().max(c.abs()) + INERTIA_ABS_TOL;
        let moments = format!("principal moments {a:.6e}, {b:.6e}, {c:.6e} kg·m²");
        if a < -tol {
            return Err(bad(
                "inertia",
                inertia_node,
                format!("a principal moment is negative ({moments}); no body has one"),
            ));
        }
        // a ≤ b ≤ c, so a + b ≥ c is the only one of the three inequalities that can fail.
        if a + b < c - tol {
            return Err(bad(
                "inertia",
                inertia_node,
                format!(
                    "{moments} break the triangle inequality ({a:.6e} + {b:.6e} < {c:.6e}); \
                     no rigid body has them"
                ),
            ));
        }
        // A zero mass with zero moments is a frame that adds nothing. A zero mass with
        // moments (bolt's feet in example-robot-data) is kept as given, as Pinocchio does:
        // a pure rotational inertia.
        let inertia_com = origin.rotation * local * origin.rotation.transpose();
        Ok(SpatialInertia::new(m, origin.translation, inertia_com))
    }

    fn joint(&self, node: Node<'a, 'input>) -> Result<JointDesc<'a>, ModelError> {
        let name = self.name(node, "<joint>", "name")?;
        let owner = format!("joint '{name}'");
        let ty_attr = node.attribute_node("type").ok_or_else(|| {
            self.schema(
                node.range().start,
                &owner,
                "missing attribute 'type'".into(),
            )
        })?;
        let ty = match ty_attr.value() {
            "revolute" => JointType::Revolute,
            "continuous" => JointType::Continuous,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            other @ ("floating" | "planar") => {
                return Err(self.error(
                    ty_attr.range().start,
                    ModelErrorKind::InvalidJoint {
                        joint: name.to_string(),
                        element: "",
                        reason: format!(
                            "joint type '{other}' is not supported (revolute, continuous, \
                             prismatic and fixed are; the root joint is chosen with --root)"
                        ),
                    },
                ))
            }
            other => {
                return Err(self.schema(
                    ty_attr.range().start,
                    &owner,
                    format!(
                        "unknown joint type '{other}' (the URDF has revolute, continuous, \
                         prismatic, fixed, floating and planar)"
                    ),
                ))
            }
        };
        let parent = self.required_child(node, &owner, "parent")?;
        let child = self.required_child(node, &owner, "child")?;
        let origin = self.origin(node, &owner)?;
        let axis = match self.child(node, &owner, "axis")? {
            None => Vector3::x(),
            Some(a) => {
                let what = format!("{owner} <axis>");
                self.required(a, &what, "xyz")?;
                let xyz = Vector3::from(self.numbers::<3>(a, &what, "xyz")?.expect("present"));
                let n = xyz.norm();
                if ty != JointType::Fixed && !(n.is_finite() && n > 1e-12) {
                    return Err(self.error(
                        a.range().start,
                        ModelErrorKind::InvalidJoint {
                            joint: name.to_string(),
                            element: "axis",
                            reason: format!("axis {} {} {} has no direction", xyz.x, xyz.y, xyz.z),
                        },
                    ));
                }
                if n > 0.0 && n.is_finite() {
                    xyz / n
                } else {
                    Vector3::x()
                }
            }
        };
        let limit = match self.child(node, &owner, "limit")? {
            None => {
                if matches!(ty, JointType::Revolute | JointType::Prismatic) {
                    return Err(self.error(
                        node.range().start,
                        ModelErrorKind::InvalidJoint {
                            joint: name.to_string(),
                            element: "",
                            reason: format!(
                                "a {} joint needs a <limit> with effort and velocity (the \
                                 URDF requires it; a continuous joint does not)",
                                ty.name()
                            ),
                        },
                    ));
                }
                None
            }
            Some(l) => Some(self.limit(l, name, ty)?),
        };
        let mimic = match self.child(node, &owner, "mimic")? {
            None => None,
            Some(m) => {
                let what = format!("{owner} <mimic>");
                Some(MimicDesc {
                    joint: self.name(m, &what, "joint")?,
                    multiplier: self.number(m, &what, "multiplier")?.unwrap_or(1.0),
                    offset: self.number(m, &what, "offset")?.unwrap_or(0.0),
                    at: m.range().start,
                })
            }
        };
        Ok(JointDesc {
            name,
            at: node.range().start,
            ty,
            parent: self.name(parent, &format!("{owner} <parent>"), "link")?,
            parent_at: parent.range().start,
            child: self.name(child, &format!("{owner} <child>"), "link")?,
            child_at: child.range().start,
            origin,
            axis,
            limit,
            mimic,
        })
    }

    fn limit(
        &self,
        node: Node<'a, 'input>,
        joint: &str,
        ty: JointType,
    ) -> Result<LimitDesc, ModelError> {
        let what = format!("joint '{joint}' <limit>");
        let lower = self.number(node, &what, "lower")?.unwrap_or(0.0);
        let upper = self.number(node, &what, "upper")?.unwrap_or(0.0);
        let effort = self.required_number(node, &what, "effort")?;
        let velocity = self.required_number(node, &what, "velocity")?;
        let bad = |at: usize, reason| {
            self.error(
                at,
                ModelErrorKind::InvalidJoint {
                    joint: joint.to_string(),
                    element: "limit",
                    reason,
                },
            )
        };
        let attr_at = |name: &str| {
            node.attribute_node(name)
                .map_or(node.range().start, |a| a.range().start)
        };
        // A fixed joint does not move: urdfdom reads its <limit> but nothing uses it, and
        // published files put zeros there.
        if ty != JointType::Fixed {
            for (name, v) in [("effort", effort), ("velocity", velocity)] {
                if v <= 0.0 {
                    return Err(bad(
                        attr_at(name),
                        format!("the {name} limit must be positive (got {v})"),
                    ));
                }
            }
        }
        if matches!(ty, JointType::Revolute | JointType::Prismatic) && lower > upper {
            return Err(bad(
                attr_at("lower"),
                format!("lower limit {lower} is above upper limit {upper}"),
            ));
        }
        Ok(LimitDesc {
            lower,
            upper,
            effort,
            velocity,
        })
    }
}

fn build(reader: &Reader, robot: &RobotDesc, root: RootJoint) -> Result<Model, ModelError> {
    if robot.links.is_empty() {
        return Err(reader.error(robot.at, ModelErrorKind::Empty));
    }
    let mut link_index: HashMap<&str, usize> = HashMap::with_capacity(robot.links.len());
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name, i).is_some() {
            return Err(reader.error(l.at, ModelErrorKind::DuplicateLink(l.name.to_string())));
        }
    }
    let mut joint_by_name: HashMap<&str, usize> = HashMap::with_capacity(robot.joints.len());
    for (i, j) in robot.joints.iter().enumerate() {
        if joint_by_name.insert(j.name, i).is_some() {
            return Err(reader.error(j.at, ModelErrorKind::DuplicateJoint(j.name.to_string())));
        }
    }

    // Parent joint of each link, and child joints of each link in file order.
    let nlinks = robot.links.len();
    let mut parent_joint: Vec<Option<usize>> = vec![None; nlinks];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nlinks];
    let mut child_link = Vec::with_capacity(robot.joints.len());
    for (ji, j) in robot.joints.iter().enumerate() {
        let parent = *link_index.get(j.parent).ok_or_else(|| {
            reader.error(
                j.parent_at,
                ModelErrorKind::UnknownParent {
                    joint: j.name.to_string(),
                    link: j.parent.to_string(),
                },
            )
        })?;
        let child = *link_index.get(j.child).ok_or_else(|| {
            reader.error(
                j.child_at,
                ModelErrorKind::UnknownChild {
                    joint: j.name.to_string(),
                    link: j.child.to_string(),
                },
            )
        })?;
        if let Some(first) = parent_joint[child] {
            return Err(reader.error(
                j.child_at,
                ModelErrorKind::SeveralParents {
                    link: j.child.to_string(),
                    first: robot.joints[first].name.to_string(),
                    second: j.name.to_string(),
                },
            ));
        }
        parent_joint[child] = Some(ji);
        children[parent].push(ji);
        child_link.push(child);
    }
    let roots: Vec<usize> = (0..nlinks).filter(|&l| parent_joint[l].is_none()).collect();
    if roots.is_empty() {
        // Every link has a parent: the joints close a loop through the first link.
        let j = &robot.joints[parent_joint[0].expect("every link has a parent")];
        return Err(reader.error(
            j.child_at,
            ModelErrorKind::Cycle(robot.links[0].name.to_string()),
        ));
    }
    if roots.len() > 1 {
        return Err(reader.error(
            robot.links[roots[1]].at,
            ModelErrorKind::Roots(
                roots
                    .iter()
                    .map(|&l| robot.links[l].name.to_string())
                    .collect(),
            ),
        ));
    }
    let root_link = roots[0];

    // Depth-first traversal from the root, children in file order.
    let mut order = Vec::with_capacity(nlinks);
    let mut stack = vec![root_link];
    let mut seen = vec![false; nlinks];
    while let Some(l) = stack.pop() {
        seen[l] = true;
        order.push(l);
        for &ji in children[l].iter().rev() {
            stack.push(child_link[ji]);
        }
    }
    if let Some(l) = (0..nlinks).find(|&l| !seen[l]) {
        // Links out of reach of the root all have parents, so they hang on a loop.
        let j = &robot.joints[parent_joint[l].expect("only the root has no parent")];
        return Err(reader.error(
            j.child_at,
            ModelErrorKind::Cycle(robot.links[l].name.to_string()),
        ));
    }

    let (root_nq, root_nv) = match root {
        RootJoint::Fixed => (0, 0),
        RootJoint::FreeFlyer => (7, 6),
        RootJoint::Planar => (4, 3),
    };
    let mut model = Model {
        name: robot.name.to_string(),
        nq: root_nq,
        nv: root_nv,
        parents: vec![usize::MAX],
        joints: vec![Joint {
            name: "root_joint".into(),
            kind: JointKind::Root(root),
            q_index: 0,
            v_index: 0,
            nq: root_nq,
            nv: root_nv,
            mimic: None,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity_limit: f64::INFINITY,
            effort_limit: f64::INFINITY,
        }],
        placements: vec![Transform::identity()],
        inertias: vec![SpatialInertia::zero()],
        body_names: vec![robot.links[root_link].name.to_string()],
        frames: Vec::with_capacity(nlinks),
        gravity: Vector3::new(0.0, 0.0, -super::STANDARD_GRAVITY),
        subtree_end: Vec::new(),
        depth: Vec::new(),
        has_mimic: false,
    };

    // Body and placement-in-body of each link; the URDF joint of each body (None: root).
    let mut link_body = vec![usize::MAX; nlinks];
    let mut link_in_body = vec![Transform::identity(); nlinks];
    let mut body_joint: Vec<Option<usize>> = vec![None];
    for &l in &order {
        let link = &robot.links[l];
        if l == root_link {
            link_body[l] = 0;
        } else if let Some(ji) = parent_joint[l] {
            let j = &robot.joints[ji];
            let p = link_index[j.parent];
            let in_parent_body = link_in_body[p].compose(&j.origin);
            if j.ty == JointType::Fixed {
                link_body[l] = link_body[p];
                link_in_body[l] = in_parent_body;
            } else {
                let kind = if j.ty == JointType::Prismatic {
                    JointKind::Prismatic { axis: j.axis }
                } else {
                    JointKind::Revolute { axis: j.axis }
                };
                let (lower, upper) = match (&j.limit, j.ty) {
                    (Some(lim), JointType::Revolute | JointType::Prismatic) => {
                        (lim.lower, lim.upper)
                    }
                    _ => (f64::NEG_INFINITY, f64::INFINITY),
                };
                let (velocity_limit, effort_limit) = j
                    .limit
                    .as_ref()
                    .map_or((f64::INFINITY, f64::INFINITY), |lim| {
                        (lim.velocity, lim.effort)
                    });
                model.joints.push(Joint {
                    name: j.name.to_string(),
                    kind,
                    q_index: 0,
                    v_index: 0,
                    nq: 0,
                    nv: 0,
                    mimic: j.mimic.as_ref().map(|m| Mimic {
                        master: m.joint.to_string(),
                        multiplier: m.multiplier,
                        offset: m.offset,
                    }),
                    lower,
                    upper,
                    velocity_limit,
                    effort_limit,
                });
                model.parents.push(link_body[p]);
                model.placements.push(in_parent_body);
                model.inertias.push(SpatialInertia::zero());
                model.body_names.push(link.name.to_string());
                body_joint.push(Some(ji));
                link_body[l] = model.parents.len() - 1;
                link_in_body[l] = Transform::identity();
            }
        }
        let mass = match &link.inertia {
            Some(y) => {
                let body = &mut model.inertias[link_body[l]];
                *body = add_inertia(body, &link_in_body[l].act_inertia(y));
                y.mass
            }
            None => 0.0,
        };
        model.frames.push(Frame {
            name: link.name.to_string(),
            body: link_body[l],
            placement: link_in_body[l],
            link_mass: mass,
        });
    }
    let n = model.nbodies();

    // Coordinates for the independent joints, in tree order.
    let mut joint_body: HashMap<&str, usize> = HashMap::with_capacity(n);
    for (b, ji) in body_joint.iter().enumerate().skip(1) {
        if let Some(ji) = *ji {
            joint_body.insert(robot.joints[ji].name, b);
        }
        if model.joints[b].mimic.is_none() {
            model.joints[b].q_index = model.nq;
            model.joints[b].v_index = model.nv;
            model.joints[b].nq = 1;
            model.joints[b].nv = 1;
            model.nq += 1;
            model.nv += 1;
        }
    }
    resolve_mimics(reader, robot, &mut model, &body_joint, &joint_body)?;

    // Subtree ranges and depths: bodies are numbered depth first, so a body's subtree is
    // the bodies from it to the end of its last child's subtree.
    model.subtree_end = (1..=n).collect();
    for b in (1..n).rev() {
        let p = model.parents[b];
        model.subtree_end[p] = model.subtree_end[p].max(model.subtree_end[b]);
    }
    model.depth = vec![0; n];
    for b in 1..n {
        model.depth[b] = model.depth[model.parents[b]] + 1;
    }
    Ok(model)
}

/// The sum of two inertias, keeping the rotational inertia of massless ones (which
/// `SpatialInertia`'s `+` drops when the total mass is zero).
fn add_inertia(a: &SpatialInertia, b: &SpatialInertia) -> SpatialInertia {
    if a.mass + b.mass > 0.0 {
        *a + *b
    } else {
        // Without mass, a rotational inertia is the same about every point.
        SpatialInertia::new(0.0, Vector3::zeros(), a.inertia_com + b.inertia_com)
    }
}

/// Points every mimic joint at its final master (chains of mimics are followed, each link
/// of a chain resolved once), composing multipliers and offsets.
fn resolve_mimics(
    reader: &Reader,
    robot: &RobotDesc,
    model: &mut Model,
    body_joint: &[Option<usize>],
    joint_body: &HashMap<&str, usize>,
) -> Result<(), ModelError> {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Todo,
        Walking,
        /// Resolved: master body, multiplier, offset.
        Done(usize, f64, f64),
    }
    let n = model.nbodies();
    let mut state = vec![State::Todo; n];
    let mut path = Vec::new();
    for start in 1..n {
        if model.joints[start].mimic.is_none() || state[start] != State::Todo {
            continue;
        }
        // Walk the chain of masters until a resolved or independent joint.
        let mut b = start;
        let (master, mut multiplier, mut offset) = loop {
            match state[b] {
                State::Done(m, k, o) => break (m, k, o),
                State::Walking => {
                    let desc = mimic_desc(robot, body_joint, start);
                    return Err(reader.error(
                        desc.at,
                        ModelErrorKind::InvalidMimic {
                            joint: model.joints[start].name.clone(),
                            master: desc.joint.to_string(),
                            reason: "the mimic relations form a loop".into(),
                        },
                    ));
                }
                State::Todo => {}
            }
            let Some(mimic) = &model.joints[b].mimic else {
                break (b, 1.0, 0.0);
            };
            state[b] = State::Walking;
            path.push(b);
            let desc = mimic_desc(robot, body_joint, b);
            let Some(&next) = joint_body.get(mimic.master.as_str()) else {
                let joint = model.joints[b].name.clone();
                let master = mimic.master.clone();
                let known = robot.joints.iter().any(|j| j.name == master);
                return Err(reader.error(
                    desc.at,
                    if known {
                        ModelErrorKind::InvalidMimic {
                            joint,
                            master,
                            reason: "the master is a fixed joint".into(),
                        }
                    } else {
                        ModelErrorKind::UnknownMimic { joint, master }
                    },
                ));
            };
            b = next;
        };
        // Unwind: q_b = k_b q_next + o_b and q_next = K q_master + O.
        while let Some(b) = path.pop() {
            let m = model.joints[b]
                .mimic
                .as_ref()
                .expect("walked bodies are mimics");
            offset = m.multiplier * offset + m.offset;
            multiplier *= m.multiplier;
            state[b] = State::Done(master, multiplier, offset);
        }
    }
    for (b, resolved) in state.iter().enumerate().skip(1) {
        let State::Done(master, multiplier, offset) = *resolved else {
            continue;
        };
        let same_kind = matches!(
            (model.joints[b].kind, model.joints[master].kind),
            (JointKind::Revolute { .. }, JointKind::Revolute { .. })
                | (JointKind::Prismatic { .. }, JointKind::Prismatic { .. })
        );
        if !same_kind {
            return Err(reader.error(
                mimic_desc(robot, body_joint, b).at,
                ModelErrorKind::InvalidMimic {
                    joint: model.joints[b].name.clone(),
                    master: model.joints[master].name.clone(),
                    reason: "a mimic joint must be of the same kind as its master".into(),
                },
            ));
        }
        let (qi, vi) = (model.joints[master].q_index, model.joints[master].v_index);
        let master_name = model.joints[master].name.clone();
        let j = &mut model.joints[b];
        j.q_index = qi;
        j.v_index = vi;
        j.mimic = Some(Mimic {
            master: master_name,
            multiplier,
            offset,
        });
        model.has_mimic = true;
    }
    Ok(())
}

/// The `<mimic>` element of body `b`'s joint.
fn mimic_desc<'r, 'a>(
    robot: &'r RobotDesc<'a>,
    body_joint: &[Option<usize>],
    b: usize,
) -> &'r MimicDesc<'a> {
    let ji = body_joint[b].expect("a mimic body has a URDF joint");
    robot.joints[ji]
        .mimic
        .as_ref()
        .expect("the joint has a <mimic>")
}
