//! Log categories, where messages go, and the model diagnostics collected during a call.

use std::cell::RefCell;
use std::ffi::{CStr, CString};
use std::fmt;

use super::model::Diagnostics;
use super::status::Status;

/// Log categories declared in every modelDescription, in this order.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Model messages: initialization diagnostics such as the gain condition",
    ),
    (
        "logStatusWarning",
        "Warnings: findings logged with status fmi2Warning by a call that did its job and returns fmi2OK (always passed to the logger)",
    ),
    (
        "logStatusError",
        "Messages of calls that return fmi2Error (always passed to the logger)",
    ),
    (
        "logStatusFatal",
        "Messages of calls that return fmi2Fatal (always passed to the logger)",
    ),
    ("logCalls", "Every FMI function call with its arguments"),
    ("logAll", "All of the above"),
];

/// Index into [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    Warning = 1,
    Error = 2,
    Fatal = 3,
    Calls = 4,
}

impl Category {
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }
}

/// Where log messages go: the importer's logger, or a buffer in tests.
pub trait LogSink {
    fn log(&self, status: Status, category: Category, message: &str);
}

/// Collects model diagnostics during a call, to be logged once the model returns.
#[derive(Default)]
pub(super) struct Collected {
    pub(super) messages: Vec<(Status, String)>,
}

impl Diagnostics for Collected {
    fn warning(&mut self, message: &str) {
        self.messages.push((Status::Warning, message.to_string()));
    }
    fn info(&mut self, message: &str) {
        self.messages.push((Status::Ok, message.to_string()));
    }
}

/// A message a model writes during a step (see [`crate::fmi::model::FmuModel::step_warning`]):
/// text in a buffer allocated once, with the instance, so that a step that finds something to
/// report allocates nothing. What does not fit in [`MessageBuffer::CAPACITY`] bytes is cut
/// (at a character boundary) rather than grown.
#[derive(Debug)]
pub struct MessageBuffer {
    text: String,
}

impl MessageBuffer {
    /// The longest message kept, bytes.
    pub const CAPACITY: usize = 512;

    pub fn new() -> Self {
        Self {
            text: String::with_capacity(Self::CAPACITY),
        }
    }

    pub fn clear(&mut self) {
        self.text.clear();
    }

    pub fn as_str(&self) -> &str {
        &self.text
    }
}

impl Default for MessageBuffer {
    fn default() -> Self {
        Self::new()
    }
}

impl fmt::Write for MessageBuffer {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = Self::CAPACITY - self.text.len();
        let mut end = s.len().min(room);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        self.text.push_str(&s[..end]);
        Ok(())
    }
}

/// The NUL-terminated copy of a message that a C logger receives, built in a buffer the
/// logger keeps, so that logging a message allocates nothing once the buffer has grown to
/// its length (it starts at [`CText::CAPACITY`] bytes). A NUL in the message becomes U+FFFD.
#[derive(Debug)]
pub struct CText {
    buffer: RefCell<Vec<u8>>,
}

impl CText {
    /// The buffer's starting size, bytes: more than any step message needs.
    pub const CAPACITY: usize = 4 * MessageBuffer::CAPACITY;

    pub fn new() -> Self {
        Self {
            buffer: RefCell::new(Vec::with_capacity(Self::CAPACITY)),
        }
    }

    /// Calls `f` with `message` as a C string.
    pub fn with<R>(&self, message: &str, f: impl FnOnce(&CStr) -> R) -> R {
        let Ok(mut b) = self.buffer.try_borrow_mut() else {
            // A logger that logs through this FMU again, during its own call: a fresh copy.
            let text = CString::new(message.replace('\0', "\u{FFFD}")).unwrap_or_default();
            return f(&text);
        };
        b.clear();
        for part in message.split('\0').enumerate() {
            if part.0 > 0 {
                b.extend_from_slice("\u{FFFD}".as_bytes());
            }
            b.extend_from_slice(part.1.as_bytes());
        }
        b.push(0);
        match CStr::from_bytes_with_nul(&b) {
            Ok(c) => f(c),
            Err(_) => f(c""),
        }
    }
}

impl Default for CText {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fmt::Write;

    #[test]
    fn a_message_is_cut_at_the_capacity_on_a_character_boundary() {
        let mut m = MessageBuffer::new();
        let long = "é".repeat(MessageBuffer::CAPACITY);
        write!(m, "{long}").unwrap();
        assert!(m.as_str().len() <= MessageBuffer::CAPACITY);
        assert_eq!(m.as_str().len(), MessageBuffer::CAPACITY);
        m.clear();
        write!(m, "joint {} at t = {} s", 3, 0.25).unwrap();
        assert_eq!(m.as_str(), "joint 3 at t = 0.25 s");
    }

    #[test]
    fn the_c_text_replaces_nul_and_terminates() {
        let c = CText::new();
        let got = c.with("a\0b", |s| s.to_str().unwrap().to_string());
        assert_eq!(got, "a\u{FFFD}b");
        assert_eq!(c.with("", |s| s.to_bytes().len()), 0);
    }
}
