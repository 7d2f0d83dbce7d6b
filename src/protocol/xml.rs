//! The XML layer under the messages: a small tree of elements read with
//! quick-xml (rddlsim's messages are a few elements deep, read whole), text
//! escaping, and numbers written as Java writes them.

use quick_xml::events::Event;
use std::fmt::Write;

/// Why bytes are not a message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("malformed XML: {0}")]
    Xml(String),
    #[error("the message is empty")]
    Empty,
    #[error("unexpected root element <{found}> (expected {expected})")]
    UnexpectedRoot {
        found: String,
        expected: &'static str,
    },
    #[error("<{element}> lacks <{missing}>")]
    Missing {
        element: &'static str,
        missing: &'static str,
    },
    #[error("<{element}> holds `{text}`, which is not a number")]
    BadNumber { element: String, text: String },
    #[error("elements nested deeper than {0}")]
    TooDeep(usize),
}

/// Formats a double as Java's `Double.toString` does: plain decimal with at
/// least one fractional digit between 10^-3 and 10^7, else computerized
/// scientific notation (`1.0E7`, `1.5E-4`); the shortest digits that read
/// back to the same double.
pub fn java_double(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "Infinity" } else { "-Infinity" }.into();
    }
    if x == 0.0 {
        return if x.is_sign_negative() { "-0.0" } else { "0.0" }.into();
    }
    let a = x.abs();
    if (1e-3..1e7).contains(&a) {
        let s = format!("{x}");
        if s.contains('.') {
            s
        } else {
            s + ".0"
        }
    } else {
        let s = format!("{x:e}");
        let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mant = if mant.contains('.') {
            mant.to_string()
        } else {
            format!("{mant}.0")
        };
        format!("{mant}E{exp}")
    }
}

/// Text content escaped for XML.
pub(crate) fn esc(s: &str, out: &mut String) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            c => out.push(c),
        }
    }
}

pub(crate) fn elem(out: &mut String, name: &str, text: &str) {
    let _ = write!(out, "<{name}>");
    esc(text, out);
    let _ = write!(out, "</{name}>");
}

/// A parsed XML element: name, text and children (attributes are ignored,
/// as rddlsim ignores them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Element {
    pub name: String,
    pub text: String,
    pub children: Vec<Element>,
}

impl Element {
    pub(crate) fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    pub(crate) fn children_named<'a>(
        &'a self,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
    pub(crate) fn text_of(
        &self,
        name: &'static str,
        element: &'static str,
    ) -> Result<String, DecodeError> {
        self.child(name)
            .map(|c| c.text.trim().to_string())
            .ok_or(DecodeError::Missing {
                element,
                missing: name,
            })
    }
    pub(crate) fn num<T: std::str::FromStr>(
        &self,
        name: &'static str,
        element: &'static str,
    ) -> Result<T, DecodeError> {
        let t = self.text_of(name, element)?;
        t.parse().map_err(|_| DecodeError::BadNumber {
            element: name.to_string(),
            text: t,
        })
    }
}

/// Deepest nesting the decoder accepts (rddlsim's messages nest 3 deep).
pub const MAX_DEPTH: usize = 32;

/// Parses one XML document (a declaration is optional; a trailing NUL is
/// ignored).
pub fn parse_xml(bytes: &[u8]) -> Result<Element, DecodeError> {
    let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
    let mut reader = quick_xml::Reader::from_reader(bytes);
    reader.config_mut().trim_text(false);
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    let mut buf = Vec::new();
    let xml = |e: &dyn std::fmt::Display| DecodeError::Xml(e.to_string());
    loop {
        let ev = reader.read_event_into(&mut buf).map_err(|e| xml(&e))?;
        match ev {
            Event::Start(s) => {
                if root.is_some() {
                    return Err(DecodeError::Xml("content after the root element".into()));
                }
                if stack.len() >= MAX_DEPTH {
                    return Err(DecodeError::TooDeep(MAX_DEPTH));
                }
                stack.push(Element {
                    name: s.name().as_ref().to_string(),
                    ..Element::default()
                });
            }
            Event::Empty(s) => {
                let e = Element {
                    name: s.name().as_ref().to_string(),
                    ..Element::default()
                };
                match stack.last_mut() {
                    Some(p) => p.children.push(e),
                    None if root.is_none() => root = Some(e),
                    None => return Err(DecodeError::Xml("content after the root element".into())),
                }
            }
            Event::End(e) => {
                let name = e.name().as_ref().to_string();
                let done = stack
                    .pop()
                    .ok_or_else(|| DecodeError::Xml(format!("unmatched </{name}>")))?;
                if done.name != name {
                    return Err(DecodeError::Xml(format!(
                        "</{name}> closes <{}>",
                        done.name
                    )));
                }
                match stack.last_mut() {
                    Some(p) => p.children.push(done),
                    None => root = Some(done),
                }
            }
            Event::Text(t) => {
                // Entity references come as their own events.
                let s: &str = t.as_ref();
                if let Some(p) = stack.last_mut() {
                    p.text.push_str(s);
                } else if !s.trim().is_empty() {
                    return Err(DecodeError::Xml("text outside the root element".into()));
                }
            }
            Event::CData(t) => {
                if let Some(p) = stack.last_mut() {
                    p.text.push_str(t.as_ref());
                }
            }
            Event::GeneralRef(r) => {
                // An entity reference such as &amp; inside text.
                let name: String = AsRef::<str>::as_ref(&r).to_string();
                let text = match name.as_str() {
                    "amp" => "&".to_string(),
                    "lt" => "<".to_string(),
                    "gt" => ">".to_string(),
                    "quot" => "\"".to_string(),
                    "apos" => "'".to_string(),
                    n => match n
                        .strip_prefix("#x")
                        .and_then(|h| u32::from_str_radix(h, 16).ok())
                        .or_else(|| n.strip_prefix('#').and_then(|d| d.parse().ok()))
                        .and_then(char::from_u32)
                    {
                        Some(c) => c.to_string(),
                        None => return Err(DecodeError::Xml(format!("unknown entity &{n};"))),
                    },
                };
                if let Some(p) = stack.last_mut() {
                    p.text.push_str(&text);
                }
            }
            Event::Eof => break,
            Event::Decl(_) | Event::PI(_) | Event::Comment(_) | Event::DocType(_) => {}
        }
        buf.clear();
    }
    if !stack.is_empty() {
        return Err(DecodeError::Xml(format!(
            "<{}> is never closed",
            stack.last().map(|e| e.name.as_str()).unwrap_or("")
        )));
    }
    root.ok_or(DecodeError::Empty)
}
