//! URDF text → the kinematic elements, read with an XML parser before urdf-rs sees them.
//!
//! Descriptions in the field are xacro output, and xacro output keeps traces of xacro that do
//! not matter to kinematics: the `xmlns:xacro` declaration on `<robot>`, commented-out xacro
//! calls, even an unexpanded sensor-macro call left among expanded links. Whether a file can be
//! read is therefore decided on the parsed document (roxmltree), not on its text: the file is
//! refused only when the `<link>`/`<joint>` elements ikd reads sit inside xacro elements, or
//! when an attribute ikd reads holds a `${…}`/`$(…)` substitution. Other xacro elements are
//! skipped with a warning that names them and their line.
//!
//! urdf-rs then reads the values of a reduced document that holds only the links' names and
//! the joints' kinematic children, so that its URDF semantics (versions 1.0–1.2, defaults,
//! number syntax) apply while geometry that kinematics never reads (meshes, visuals, sensors)
//! cannot refuse a file, and its recursive deserialiser never sees deep nesting.

use crate::ModelError;
use roxmltree::{Document, Node, ParsingOptions};
use std::fmt::Write as _;
use std::io::Read;
use std::path::Path;

/// The largest URDF file ikd reads. The largest public descriptions are a few MiB (with
/// inline meshes); a bound keeps a device or a runaway file from filling memory.
pub const MAX_URDF_BYTES: u64 = 64 << 20;

/// The most XML nodes one URDF may have (a 130-link humanoid has about 10,000).
const MAX_NODES: u32 = 2_000_000;

/// Warnings beyond this many are counted, not listed (each costs a scan for its line number).
const MAX_WARNINGS: usize = 20;

/// Children of `<joint>` that ikd reads; the rest (dynamics, calibration, safety_controller,
/// anything unknown) is left out of the reduced document.
const JOINT_CHILDREN: [&str; 6] = ["parent", "child", "origin", "axis", "limit", "mimic"];

/// What reading the document found: the kinematic values and what was skipped.
pub(crate) struct Kinematics {
    pub robot: urdf_rs::Robot,
    pub warnings: Vec<String>,
}

/// Reads a URDF file as text: regular files only, at most [`MAX_URDF_BYTES`].
pub(crate) fn read_text(path: &Path) -> Result<String, ModelError> {
    let io = |source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(ModelError::NotAFile(path.display().to_string()));
    }
    let mut bytes = Vec::new();
    // Read one byte past the cap so that a file growing while it is read is caught too.
    std::fs::File::open(path)
        .map_err(io)?
        .take(MAX_URDF_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_URDF_BYTES {
        return Err(ModelError::TooLarge {
            what: path.display().to_string(),
            limit: MAX_URDF_BYTES,
        });
    }
    String::from_utf8(bytes).map_err(|e| {
        ModelError::Malformed(format!(
            "not UTF-8 text (at byte {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Parses URDF text; `file` names it in a xacro refusal.
pub(crate) fn parse(text: &str, file: &str) -> Result<Kinematics, ModelError> {
    if text.len() as u64 > MAX_URDF_BYTES {
        return Err(ModelError::TooLarge {
            what: file.to_string(),
            limit: MAX_URDF_BYTES,
        });
    }
    let options = ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_NODES,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, options).map_err(|e| xml_error(e, file))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(ModelError::Malformed(format!(
            "the root element is <{}>, not <robot>",
            root.tag_name().name()
        )));
    }
    let mut reader = Reader {
        doc: &doc,
        file,
        warnings: Vec::new(),
        skipped: 0,
        reduced: String::with_capacity(text.len().min(1 << 20)),
    };
    reader.robot(root)?;
    let Reader {
        mut warnings,
        skipped,
        reduced,
        ..
    } = reader;
    if skipped > 0 {
        warnings.push(format!("{skipped} more xacro elements skipped"));
    }
    let robot =
        urdf_rs::read_from_string(&reduced).map_err(|e| ModelError::Malformed(e.to_string()))?;
    Ok(Kinematics { robot, warnings })
}

fn xml_error(e: roxmltree::Error, file: &str) -> ModelError {
    match e {
        // `<xacro:…>` without the namespace declared is still xacro.
        roxmltree::Error::UnknownNamespace(prefix, pos) if prefix == "xacro" => ModelError::Xacro {
            file: file.to_string(),
            why: format!("line {}: <xacro:…> elements", pos.row),
        },
        roxmltree::Error::NodesLimitReached => ModelError::Malformed(format!(
            "more than {MAX_NODES} XML nodes (a URDF of that size is not supported)"
        )),
        other => ModelError::Malformed(other.to_string()),
    }
}

/// Whether an element belongs to xacro: its namespace (any of the URIs in use:
/// `http://www.ros.org/wiki/xacro`, `http://wiki.ros.org/xacro`, …) names xacro.
fn is_xacro(node: Node) -> bool {
    node.tag_name()
        .namespace()
        .is_some_and(|ns| ns.contains("xacro"))
}

/// A `${…}` expression or `$(…)` substitution argument: text only xacro can evaluate.
fn is_substitution(value: &str) -> bool {
    value.contains("${") || value.contains("$(")
}

struct Reader<'d, 'i> {
    doc: &'d Document<'i>,
    file: &'d str,
    warnings: Vec<String>,
    skipped: usize,
    reduced: String,
}

impl<'i> Reader<'_, 'i> {
    fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    fn xacro(&self, node: Node, why: String) -> ModelError {
        ModelError::Xacro {
            file: self.file.to_string(),
            why: format!("line {}: {why}", self.line(node)),
        }
    }

    fn skip(&mut self, node: Node, context: &str) {
        if self.warnings.len() < MAX_WARNINGS {
            let line = self.line(node);
            self.warnings.push(format!(
                "line {line}: unexpanded <xacro:{}> {context} skipped",
                node.tag_name().name()
            ));
        } else {
            self.skipped += 1;
        }
    }

    fn robot(&mut self, robot: Node<'_, 'i>) -> Result<(), ModelError> {
        self.reduced.push_str("<robot");
        for name in ["name", "version"] {
            if let Some(value) = robot.attribute(name) {
                push_attribute(&mut self.reduced, name, value);
            }
        }
        self.reduced.push('>');
        let mut links = 0usize;
        let mut xacro_elements = 0usize;
        for child in robot.children().filter(Node::is_element) {
            if is_xacro(child) {
                xacro_elements += 1;
                if let Some(hidden) = child
                    .descendants()
                    .find(|n| n.is_element() && !is_xacro(*n) && is_kinematic(*n))
                {
                    return Err(self.xacro(
                        hidden,
                        format!(
                            "<{}> inside <xacro:{}>",
                            hidden.tag_name().name(),
                            child.tag_name().name()
                        ),
                    ));
                }
                self.skip(child, "outside the links and joints");
                continue;
            }
            match child.tag_name().name() {
                "link" => {
                    links += 1;
                    self.link(child)?;
                }
                "joint" => self.joint(child)?,
                // material, gazebo, transmission, ros2_control, …: not kinematics.
                _ => {}
            }
        }
        if links == 0 {
            return Err(if xacro_elements > 0 {
                ModelError::Xacro {
                    file: self.file.to_string(),
                    why: "no <link> outside xacro elements".into(),
                }
            } else {
                ModelError::NoLinks
            });
        }
        self.reduced.push_str("</robot>");
        Ok(())
    }

    fn link(&mut self, link: Node<'_, 'i>) -> Result<(), ModelError> {
        let name = self.required(link, "name")?;
        for child in link.children().filter(|n| n.is_element() && is_xacro(*n)) {
            self.skip(child, &format!("in link '{name}'"));
        }
        self.reduced.push_str("<link");
        push_attribute(&mut self.reduced, "name", name);
        self.reduced.push_str("/>");
        Ok(())
    }

    fn joint(&mut self, joint: Node<'_, 'i>) -> Result<(), ModelError> {
        let name = self.required(joint, "name")?;
        let kind = self.required(joint, "type")?;
        self.reduced.push_str("<joint");
        push_attribute(&mut self.reduced, "name", name);
        push_attribute(&mut self.reduced, "type", kind);
        self.reduced.push('>');
        for child in joint.children().filter(Node::is_element) {
            if is_xacro(child) {
                return Err(self.xacro(
                    child,
                    format!("<xacro:{}> inside joint '{name}'", child.tag_name().name()),
                ));
            }
            let tag = child.tag_name().name();
            if !JOINT_CHILDREN.contains(&tag) {
                continue;
            }
            self.reduced.push('<');
            self.reduced.push_str(tag);
            for attribute in child.attributes() {
                if is_substitution(attribute.value()) {
                    return Err(self.xacro(
                        child,
                        format!(
                            "joint '{name}' <{tag} {}=\"{}\">",
                            attribute.name(),
                            attribute.value()
                        ),
                    ));
                }
                push_attribute(&mut self.reduced, attribute.name(), attribute.value());
            }
            self.reduced.push_str("/>");
        }
        for part in ["parent", "child"] {
            if !joint.children().any(|n| n.has_tag_name(part)) {
                return Err(ModelError::Malformed(format!(
                    "line {}: joint '{name}' has no <{part}>",
                    self.line(joint)
                )));
            }
        }
        self.reduced.push_str("</joint>");
        Ok(())
    }

    /// An attribute every URDF element of this kind must have, free of xacro substitutions.
    fn required<'a>(&self, node: Node<'a, 'i>, attribute: &str) -> Result<&'a str, ModelError> {
        let tag = node.tag_name().name();
        let Some(value) = node.attribute(attribute) else {
            return Err(ModelError::Malformed(format!(
                "line {}: <{tag}> has no {attribute}",
                self.line(node)
            )));
        };
        if is_substitution(value) {
            return Err(self.xacro(node, format!("<{tag} {attribute}=\"{value}\">")));
        }
        Ok(value)
    }
}

fn is_kinematic(node: Node) -> bool {
    matches!(node.tag_name().name(), "link" | "joint")
}

/// Appends ` name="value"` with the value escaped for XML.
fn push_attribute(out: &mut String, name: &str, value: &str) {
    let _ = write!(out, " {name}=\"");
    for c in value.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out.push('"');
}
