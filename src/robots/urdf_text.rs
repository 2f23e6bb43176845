//! What is checked of a URDF's text before `urdf-rs` reads it, so that a bad file gets a
//! message with its line: the size limit, an empty, truncated or non-XML text, the root
//! element, the names and types the reader needs, and every number it will parse. It also
//! records the line of each `<link>` and `<joint>`, for the messages of the checks that come
//! after, and declares namespace prefixes the file uses without declaring them (`xacro:`,
//! `drake:`: URDF readers ignore such attributes, and so do we).

use std::borrow::Cow;
use std::collections::HashMap;

use xml::common::Position;
use xml::reader::{ErrorKind, EventReader, ParserConfig, XmlEvent};

use super::{DescriptionError, MAX_DESCRIPTION_BYTES};

/// The lines of a URDF's elements, by element kind (`"link"` or `"joint"`) and name.
#[derive(Debug, Default)]
pub(crate) struct Lines(HashMap<(&'static str, String), usize>);

impl Lines {
    pub(crate) fn of(&self, kind: &'static str, name: &str) -> Option<usize> {
        self.0.get(&(kind, name.to_string())).copied()
    }
}

/// A text ready for the URDF reader, and where its elements are.
pub(crate) struct Checked<'a> {
    pub text: Cow<'a, str>,
    pub lines: Lines,
}

fn at(line: usize, error: DescriptionError) -> DescriptionError {
    DescriptionError::At {
        line,
        error: Box::new(error),
    }
}

fn syntax_at(line: usize, msg: impl Into<String>) -> DescriptionError {
    at(line, DescriptionError::Syntax(msg.into()))
}

/// How many numbers each numeric attribute holds (`0`: one), by element and attribute.
fn numeric(element: &str, attribute: &str) -> Option<usize> {
    Some(match (element, attribute) {
        ("origin", "xyz" | "rpy") | ("axis", "xyz") | ("box", "size") | ("mesh", "scale") => 3,
        ("color", "rgba") => 4,
        ("mass", "value")
        | ("inertia", "ixx" | "ixy" | "ixz" | "iyy" | "iyz" | "izz")
        | ("limit", "lower" | "upper" | "effort" | "velocity")
        | ("dynamics", "damping" | "friction")
        | ("mimic", "multiplier" | "offset")
        | ("calibration", "rising" | "falling")
        | ("cylinder" | "capsule", "radius" | "length")
        | ("sphere", "radius")
        | (
            "safety_controller",
            "soft_lower_limit" | "soft_upper_limit" | "k_position" | "k_velocity",
        ) => 0,
        _ => return None,
    })
}

/// The joint types of the URDF format.
pub(crate) const URDF_JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Checks `text` (see the module documentation).
pub(crate) fn check(text: &str) -> Result<Checked<'_>, DescriptionError> {
    if text.len() > MAX_DESCRIPTION_BYTES {
        return Err(DescriptionError::TooLarge { bytes: text.len() });
    }
    let body = text.trim_start_matches('\u{feff}');
    let first = body.trim_start();
    if first.is_empty() {
        return Err(DescriptionError::Syntax("the file is empty".into()));
    }
    if !first.starts_with('<') {
        let line = 1 + body[..body.len() - first.len()].matches('\n').count();
        let snippet: String = first.chars().take(24).collect();
        return Err(syntax_at(
            line,
            format!("this is not XML: the text begins with {snippet:?}, not with <"),
        ));
    }
    let text = declare_prefixes(text);
    let lines = scan(&text)?;
    Ok(Checked { text, lines })
}

/// One element open during the scan.
struct Open {
    name: String,
    line: usize,
    /// What it is, for messages: `link shoulder`, `joint elbow`.
    owner: String,
}

fn scan(text: &str) -> Result<Lines, DescriptionError> {
    let config = ParserConfig::new()
        .ignore_comments(true)
        .trim_whitespace(true);
    let mut reader = EventReader::new_with_config(text.as_bytes(), config);
    let mut stack: Vec<Open> = Vec::new();
    let mut lines = Lines::default();
    let mut seen_root = false;
    loop {
        let event = reader.next().map_err(|e| {
            let p = e.position();
            match e.kind() {
                ErrorKind::UnexpectedEof => truncated(text, &stack),
                _ if e.msg().starts_with("Unexpected end of stream") => truncated(text, &stack),
                _ => syntax_at(
                    p.row as usize + 1,
                    format!("column {}: {}", p.column + 1, e.msg()),
                ),
            }
        })?;
        // The position of the event just read: where its tag starts.
        let line = reader.position().row as usize + 1;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                let local = name.local_name.clone();
                let get = |key: &str| {
                    attributes
                        .iter()
                        .find(|a| a.name.local_name == key && a.name.prefix.is_none())
                        .map(|a| a.value.as_str())
                };
                if stack.is_empty() {
                    if seen_root || local != "robot" {
                        return Err(syntax_at(
                            line,
                            format!("the root element is <{local}>; a URDF's is <robot>"),
                        ));
                    }
                    seen_root = true;
                }
                let mut owner = stack.last().map(|o| o.owner.clone()).unwrap_or_default();
                if stack.len() == 1 && (local == "link" || local == "joint") {
                    let kind: &'static str = if local == "link" { "link" } else { "joint" };
                    let Some(n) = get("name") else {
                        return Err(syntax_at(line, format!("a <{kind}> without a name")));
                    };
                    owner = format!("{kind} {n}");
                    lines.0.entry((kind, n.to_string())).or_insert(line);
                    if kind == "joint" {
                        check_joint_type(line, n, get("type"))?;
                    }
                }
                if !owner.is_empty() {
                    for a in attributes.iter().filter(|a| a.name.prefix.is_none()) {
                        if let Some(count) = numeric(&local, &a.name.local_name) {
                            check_numbers(
                                line,
                                &owner,
                                &local,
                                &a.name.local_name,
                                &a.value,
                                count,
                            )?;
                        }
                    }
                }
                stack.push(Open {
                    name: local,
                    line,
                    owner,
                });
            }
            XmlEvent::EndElement { .. } => {
                stack.pop();
            }
            XmlEvent::EndDocument => return Ok(lines),
            _ => {}
        }
    }
}

fn truncated(text: &str, stack: &[Open]) -> DescriptionError {
    let last = 1 + text.trim_end().matches('\n').count();
    match stack.last() {
        Some(open) => DescriptionError::Syntax(format!(
            "the file ends at line {last} inside <{}> (opened at line {}): is it truncated?",
            open.name, open.line
        )),
        None => DescriptionError::Syntax("the file ends before its root element".into()),
    }
}

fn check_joint_type(line: usize, joint: &str, kind: Option<&str>) -> Result<(), DescriptionError> {
    match kind {
        None => Err(syntax_at(line, format!("joint {joint}: no type attribute"))),
        Some(k) if URDF_JOINT_TYPES.contains(&k) => Ok(()),
        Some(k) => Err(syntax_at(
            line,
            format!(
                "joint {joint}: type {k:?} is not a URDF joint type ({})",
                URDF_JOINT_TYPES.join(", ")
            ),
        )),
    }
}

fn check_numbers(
    line: usize,
    owner: &str,
    element: &str,
    attribute: &str,
    value: &str,
    count: usize,
) -> Result<(), DescriptionError> {
    let parts: Vec<&str> = value.split_whitespace().collect();
    let want = count.max(1);
    let bad = parts.iter().find(|p| p.parse::<f64>().is_err());
    if let Some(p) = bad {
        return Err(syntax_at(
            line,
            format!("{owner}: <{element} {attribute}=\"{value}\">: {p:?} is not a number"),
        ));
    }
    if parts.len() != want {
        let what = if want == 1 {
            "one number".to_string()
        } else {
            format!("{want} numbers")
        };
        return Err(syntax_at(
            line,
            format!("{owner}: <{element} {attribute}=\"{value}\">: expected {what}"),
        ));
    }
    Ok(())
}

/// The text with an `xmlns:P` declaration added to the root element for every prefix `P`
/// that element or attribute names use and no element declares. Added on the root tag's
/// line, so that every line number stays the same.
fn declare_prefixes(text: &str) -> Cow<'_, str> {
    let mut used: Vec<&str> = Vec::new();
    let mut declared: Vec<&str> = Vec::new();
    let mut root_at: Option<usize> = None;
    for (start, name, attrs) in tags(text) {
        if root_at.is_none() {
            root_at = Some(start + 1 + name.len());
        }
        for n in std::iter::once(name).chain(attrs.iter().copied()) {
            if let Some(p) = n.strip_prefix("xmlns:") {
                declared.push(p);
            } else if let Some((p, _)) = n.split_once(':')
                && p != "xml"
                && p != "xmlns"
                && !used.contains(&p)
            {
                used.push(p);
            }
        }
    }
    let missing: Vec<&str> = used.into_iter().filter(|p| !declared.contains(p)).collect();
    match root_at {
        Some(at) if !missing.is_empty() => {
            let decl: String = missing
                .iter()
                .map(|p| format!(" xmlns:{p}=\"urn:undeclared:{p}\""))
                .collect();
            Cow::Owned(format!("{}{decl}{}", &text[..at], &text[at..]))
        }
        _ => Cow::Borrowed(text),
    }
}

/// The start tags of `text`: the offset of `<`, the element's name and its attributes'
/// names. Comments, CDATA, processing instructions and declarations are skipped; a
/// malformed tag ends the list (the XML reader reports it).
fn tags(text: &str) -> Vec<(usize, &str, Vec<&str>)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let name_end = |mut j: usize| {
        while j < b.len() && !b[j].is_ascii_whitespace() && !b"/>=".contains(&b[j]) {
            j += 1;
        }
        j
    };
    while let Some(off) = text[i..].find('<') {
        let s = i + off;
        let rest = &text[s..];
        let skip_to = |end: &str| rest.find(end).map(|e| s + e + end.len());
        let next = if rest.starts_with("<!--") {
            skip_to("-->")
        } else if rest.starts_with("<![CDATA[") {
            skip_to("]]>")
        } else if rest.starts_with("<?") {
            skip_to("?>")
        } else if rest.starts_with("<!") || rest.starts_with("</") {
            skip_to(">")
        } else {
            let ne = name_end(s + 1);
            let name = &text[s + 1..ne];
            let mut attrs = Vec::new();
            let mut j = ne;
            loop {
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j >= b.len() || b[j] == b'>' || b[j] == b'/' {
                    break;
                }
                let ae = name_end(j);
                if ae == j {
                    break;
                }
                attrs.push(&text[j..ae]);
                j = ae;
                while j < b.len() && (b[j].is_ascii_whitespace() || b[j] == b'=') {
                    j += 1;
                }
                let Some(&q) = b.get(j).filter(|c| **c == b'"' || **c == b'\'') else {
                    break;
                };
                match text[j + 1..].find(q as char) {
                    Some(e) => j = j + 1 + e + 1,
                    None => break,
                }
            }
            out.push((s, name, attrs));
            text[j..].find('>').map(|e| j + e + 1)
        };
        match next {
            Some(n) => i = n,
            None => break,
        }
    }
    out
}
