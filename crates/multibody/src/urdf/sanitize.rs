//! Reduces a URDF document to the part the dynamics reads, before urdf-rs sees it.
//!
//! urdfdom (and so Pinocchio) reads `<link>`/`<inertial>` and `<joint>` and ignores whatever
//! else a document carries; urdf-rs deserializes more and fails on some of it (a `<texture/>`
//! without `filename`, an unbound namespace prefix, which makes its XML layer panic). This
//! module scans the document itself, checks that it is well formed, and keeps only:
//!
//! - `<robot>`, its `<link>` and `<joint>` children;
//! - in a link, `<inertial>` with its `<origin>`, `<mass>` and `<inertia>`;
//! - in a joint, `<origin>`, `<parent>`, `<child>`, `<axis>`, `<limit>` and `<mimic>`;
//! - of those elements, the attributes without a namespace prefix.
//!
//! Everything else (visuals, collisions, materials, `<gazebo>`, `<transmission>`, prefixed
//! elements such as `<xacro:property>`, comments, text) is dropped. Dropped text is replaced by
//! its line breaks, so line numbers in the reduced document are those of the original. The
//! kept elements' required attributes and numbers are checked here, so an error names the line
//! and the element.

use std::fmt::Write;

/// Joint types of the URDF format.
const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Why a document cannot be reduced.
#[derive(Debug, PartialEq)]
pub(crate) enum SanitizeError {
    /// Not well formed, or a kept element lacks something; `line` is 1-based.
    Malformed { line: usize, message: String },
    /// A joint whose `type` is not a URDF joint type.
    UnknownJointType { joint: String, kind: String },
}

/// One attribute of a start tag; `value` as written, entities not expanded.
struct Attribute<'a> {
    key: &'a str,
    value: &'a str,
    quote: char,
}

/// A start tag.
struct Tag<'a> {
    name: &'a str,
    attributes: Vec<Attribute<'a>>,
    self_closing: bool,
}

impl Tag<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|a| a.key == key)
            .map(|a| a.value)
    }
}

/// An open element: its name, where it starts, whether it is kept, the kept children seen.
struct Open<'a> {
    name: &'a str,
    line: usize,
    kept: bool,
    children: Vec<&'a str>,
}

/// What a reduced document keeps besides the dynamics.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Keep {
    /// Links' inertials and joints only.
    Dynamics,
    /// Also links' `<visual>` and `<collision>` origins and geometries, and the materials'
    /// colours (not their textures).
    Geometry,
}

/// The reduced document, or the first reason the document is not a URDF.
pub(crate) fn sanitize(text: &str, keep: Keep) -> Result<String, SanitizeError> {
    Scanner {
        text,
        pos: 0,
        out: String::with_capacity(text.len()),
        stack: Vec::new(),
        seen_root: false,
        keep,
    }
    .run()
}

struct Scanner<'a> {
    text: &'a str,
    pos: usize,
    out: String,
    stack: Vec<Open<'a>>,
    seen_root: bool,
    keep: Keep,
}

impl<'a> Scanner<'a> {
    fn run(mut self) -> Result<String, SanitizeError> {
        while self.pos < self.text.len() {
            let rest = &self.text[self.pos..];
            if !rest.starts_with('<') {
                let end = rest.find('<').unwrap_or(rest.len());
                self.skip(end);
            } else if rest.starts_with("<!--") {
                self.skip_past("-->", "comment")?;
            } else if rest.starts_with("<![CDATA[") {
                self.skip_past("]]>", "CDATA section")?;
            } else if rest.starts_with("<?") {
                self.skip_past("?>", "processing instruction")?;
            } else if rest.starts_with("<!") {
                self.skip_declaration()?;
            } else if rest.starts_with("</") {
                self.end_tag()?;
            } else {
                self.start_tag()?;
            }
        }
        if let Some(open) = self.stack.last() {
            return Err(self.error_at(
                self.text.len(),
                format!(
                    "<{}> opened on line {} is never closed",
                    open.name, open.line
                ),
            ));
        }
        if !self.seen_root {
            return Err(self.error_at(0, "no <robot> element".into()));
        }
        Ok(self.out)
    }

    fn line_of(&self, pos: usize) -> usize {
        1 + self.text[..pos].bytes().filter(|&b| b == b'\n').count()
    }

    fn error_at(&self, pos: usize, message: String) -> SanitizeError {
        SanitizeError::Malformed {
            line: self.line_of(pos),
            message,
        }
    }

    /// Drops the next `len` bytes, keeping their line breaks.
    fn skip(&mut self, len: usize) {
        let dropped = &self.text[self.pos..self.pos + len];
        self.out
            .extend(std::iter::repeat_n('\n', dropped.matches('\n').count()));
        self.pos += len;
    }

    fn skip_past(&mut self, terminator: &str, what: &str) -> Result<(), SanitizeError> {
        match self.text[self.pos..].find(terminator) {
            Some(end) => {
                self.skip(end + terminator.len());
                Ok(())
            }
            None => Err(self.error_at(self.pos, format!("unterminated {what}"))),
        }
    }

    /// `<!DOCTYPE …>`, possibly with an internal subset in brackets.
    fn skip_declaration(&mut self) -> Result<(), SanitizeError> {
        let rest = &self.text[self.pos..];
        let close = rest.find('>');
        match (rest.find('['), close) {
            (Some(open), Some(close)) if open < close => self.skip_past("]>", "declaration"),
            (_, Some(close)) => {
                self.skip(close + 1);
                Ok(())
            }
            (_, None) => Err(self.error_at(self.pos, "unterminated declaration".into())),
        }
    }

    /// The length of the tag starting at `pos` (up to and including `>`), quotes respected.
    fn tag_len(&self) -> Result<usize, SanitizeError> {
        let mut quote = None;
        for (i, c) in self.text[self.pos..].char_indices() {
            match (quote, c) {
                (None, '"' | '\'') => quote = Some(c),
                (Some(q), _) if q == c => quote = None,
                (None, '>') => return Ok(i + 1),
                (None, '<') if i > 0 => break,
                _ => {}
            }
        }
        Err(self.error_at(self.pos, "unterminated tag".into()))
    }

    fn end_tag(&mut self) -> Result<(), SanitizeError> {
        let len = self.tag_len()?;
        let name = self.text[self.pos + 2..self.pos + len - 1].trim();
        let Some(open) = self.stack.pop() else {
            return Err(self.error_at(self.pos, format!("</{name}> closes no element")));
        };
        if open.name != name {
            return Err(self.error_at(
                self.pos,
                format!(
                    "</{name}> closes <{}> opened on line {}",
                    open.name, open.line
                ),
            ));
        }
        if open.kept {
            self.check_children(&open)?;
            let _ = write!(self.out, "</{name}>");
        }
        self.skip(len);
        Ok(())
    }

    fn start_tag(&mut self) -> Result<(), SanitizeError> {
        let len = self.tag_len()?;
        let raw = &self.text[self.pos..self.pos + len];
        let tag = parse_tag(raw).map_err(|m| self.error_at(self.pos, m))?;
        let line = self.line_of(self.pos);
        if self.stack.is_empty() {
            if self.seen_root {
                return Err(self.error_at(self.pos, format!("<{}> after </robot>", tag.name)));
            }
            if tag.name != "robot" {
                return Err(self.error_at(
                    self.pos,
                    format!("the root element is <{}>, not <robot>", tag.name),
                ));
            }
            self.seen_root = true;
        }
        let parent = self.stack.last();
        let kept = match parent {
            None => true,
            Some(parent) => parent.kept && is_kept(parent.name, tag.name, self.keep),
        };
        if kept {
            let parent_name = parent.map_or("", |p| p.name);
            check_tag(&tag, parent_name).map_err(|m| self.error_at(self.pos, m))?;
            if let Some(error) = unknown_joint_type(&tag) {
                return Err(error);
            }
            self.write_tag(&tag);
            if let Some(parent) = self.stack.last_mut() {
                parent.children.push(tag.name);
            }
        }
        let open = Open {
            name: tag.name,
            line,
            kept,
            children: Vec::new(),
        };
        if tag.self_closing {
            if open.kept {
                self.check_children(&open)?;
            }
        } else {
            self.stack.push(open);
        }
        self.skip(len);
        Ok(())
    }

    fn write_tag(&mut self, tag: &Tag) {
        let _ = write!(self.out, "<{}", tag.name);
        for attribute in tag.attributes.iter().filter(|a| !is_namespaced(a.key)) {
            let q = attribute.quote;
            let _ = write!(self.out, " {}={q}{}{q}", attribute.key, attribute.value);
        }
        self.out.push_str(if tag.self_closing { "/>" } else { ">" });
    }

    /// Children a kept element cannot do without.
    fn check_children(&self, open: &Open) -> Result<(), SanitizeError> {
        let required: &[&str] = match open.name {
            "inertial" => &["mass", "inertia"],
            "joint" => &["parent", "child"],
            _ => &[],
        };
        match required.iter().find(|c| !open.children.contains(c)) {
            Some(child) => Err(SanitizeError::Malformed {
                line: open.line,
                message: format!("<{}> has no <{child}>", open.name),
            }),
            None => Ok(()),
        }
    }
}

/// A prefixed name (`xacro:property`) or a namespace declaration (`xmlns`, `xmlns:x`).
fn is_namespaced(name: &str) -> bool {
    name.contains(':') || name == "xmlns"
}

/// Whether element `child` of a kept element `parent` is read by the loader (with `keep`).
fn is_kept(parent: &str, child: &str, keep: Keep) -> bool {
    let geometry = keep == Keep::Geometry;
    let kept: &[&str] = match parent {
        "robot" if geometry => &["link", "joint", "material"],
        "robot" => &["link", "joint"],
        "link" if geometry => &["inertial", "visual", "collision"],
        "link" => &["inertial"],
        "inertial" => &["origin", "mass", "inertia"],
        "joint" => &["origin", "parent", "child", "axis", "limit", "mimic"],
        "visual" if geometry => &["origin", "geometry", "material"],
        "collision" if geometry => &["origin", "geometry"],
        "geometry" if geometry => &["box", "cylinder", "sphere", "capsule", "mesh"],
        // Colours, not textures (urdf-rs needs a texture's filename; urdfdom does not).
        "material" if geometry => &["color"],
        _ => &[],
    };
    kept.contains(&child)
}

/// `<name key="value" …>` or `<name … />`.
fn parse_tag(raw: &str) -> Result<Tag<'_>, String> {
    let body = &raw[1..raw.len() - 1];
    let (body, self_closing) = match body.strip_suffix('/') {
        Some(b) => (b, true),
        None => (body, false),
    };
    let name_end = body.find(|c: char| c.is_whitespace()).unwrap_or(body.len());
    let name = &body[..name_end];
    if name.is_empty() || !name.chars().all(is_name_char) {
        return Err(format!("malformed tag {}", first_chars(raw)));
    }
    let mut attributes = Vec::new();
    let mut rest = &body[name_end..];
    loop {
        let trimmed = rest.trim_start();
        if trimmed.is_empty() {
            break;
        }
        let (attribute, after) = parse_attribute(trimmed)
            .ok_or_else(|| format!("malformed attribute in <{name}>: {}", first_chars(trimmed)))?;
        if attributes
            .iter()
            .any(|a: &Attribute| a.key == attribute.key)
        {
            return Err(format!(
                "<{name}> has the attribute '{}' twice",
                attribute.key
            ));
        }
        attributes.push(attribute);
        rest = after;
    }
    Ok(Tag {
        name,
        attributes,
        self_closing,
    })
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ':')
}

/// `key = "value"` at the start of `text`, and what follows it.
fn parse_attribute(text: &str) -> Option<(Attribute<'_>, &str)> {
    let eq = text.find('=')?;
    let key = text[..eq].trim_end();
    if key.is_empty() || !key.chars().all(is_name_char) {
        return None;
    }
    let after_eq = text[eq + 1..].trim_start();
    let quote = after_eq
        .chars()
        .next()
        .filter(|c| *c == '"' || *c == '\'')?;
    let len = after_eq[1..].find(quote)?;
    let value = &after_eq[1..1 + len];
    let value_end = text.len() - after_eq.len() + len + 2;
    let rest = &text[value_end..];
    if !rest.is_empty() && !rest.starts_with(char::is_whitespace) {
        return None;
    }
    Some((Attribute { key, value, quote }, rest))
}

/// At most 40 characters of `text`, for messages.
fn first_chars(text: &str) -> String {
    let cut: String = text.chars().take(40).collect();
    if cut.len() < text.len() {
        format!("{cut}…")
    } else {
        cut
    }
}

/// Required attributes and the number format of a kept element's attributes.
fn check_tag(tag: &Tag, parent: &str) -> Result<(), String> {
    let (required, scalars, triples): (&[&str], &[&str], &[&str]) = match (parent, tag.name) {
        ("robot", "link") => (&["name"], &[], &[]),
        ("robot", "joint") => (&["name", "type"], &[], &[]),
        ("joint", "parent" | "child") => (&["link"], &[], &[]),
        ("inertial", "mass") => (&["value"], &["value"], &[]),
        ("inertial", "inertia") => (&INERTIA_KEYS, &INERTIA_KEYS, &[]),
        (_, "origin") => (&[], &[], &["xyz", "rpy"]),
        ("joint", "axis") => (&["xyz"], &[], &["xyz"]),
        ("joint", "limit") => (&["velocity"], &LIMIT_KEYS, &[]),
        ("joint", "mimic") => (&["joint"], &["multiplier", "offset"], &[]),
        ("geometry", "mesh") => (&["filename"], &[], &[]),
        ("geometry", "box") => (&["size"], &[], &["size"]),
        _ => (&[], &[], &[]),
    };
    if let Some(key) = required.iter().find(|k| tag.get(k).is_none()) {
        return Err(format!("<{}> has no '{key}' attribute", tag.name));
    }
    for key in scalars {
        if let Some(value) = tag.get(key) {
            if value.trim().parse::<f64>().is_err() {
                return Err(not_numbers(tag.name, key, value, "a number"));
            }
        }
    }
    for key in triples {
        if let Some(value) = tag.get(key) {
            let numbers: Result<Vec<f64>, _> = value.split_whitespace().map(str::parse).collect();
            if !numbers.is_ok_and(|n| n.len() == 3) {
                return Err(not_numbers(tag.name, key, value, "three numbers"));
            }
        }
    }
    Ok(())
}

const INERTIA_KEYS: [&str; 6] = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"];
const LIMIT_KEYS: [&str; 4] = ["lower", "upper", "effort", "velocity"];

fn not_numbers(element: &str, key: &str, value: &str, what: &str) -> String {
    format!("<{element}> {key}=\"{}\" is not {what}", first_chars(value))
}

/// A `<joint>` whose type is not one of the URDF's.
fn unknown_joint_type(tag: &Tag) -> Option<SanitizeError> {
    let kind = tag.get("type").filter(|_| tag.name == "joint")?;
    (!JOINT_TYPES.contains(&kind)).then(|| SanitizeError::UnknownJointType {
        joint: tag.get("name").unwrap_or_default().to_string(),
        kind: kind.to_string(),
    })
}
