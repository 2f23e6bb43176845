//! The status codes every call returns, the same five in FMI 2.0 and FMI 3.0.

/// FMI status codes, as returned across the C ABI (the same five in FMI 2.0 and FMI 3.0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}
