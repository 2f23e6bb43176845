//! Log categories, where messages go, and the model diagnostics collected during a call.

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
