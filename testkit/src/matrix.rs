//! What the FMI 2 and the FMI 3 conformance matrices (`tests/conformance.rs`,
//! `tests/conformance3.rs`) do alike, written once: a group of cases over every shipped model,
//! and the check of the state an instance is in after a call.

use std::fmt::Debug;

use crate::ModelEntry;
use crate::cases::{Case, Cases};

/// Runs `group` once for every shipped model (there must be some), with the model's library
/// as `load` gives it, and reports the cases it adds as one group named `name`.
pub fn per_model<A>(
    name: &'static str,
    load: impl Fn(&ModelEntry) -> A,
    mut group: impl FnMut(&mut Cases, &'static ModelEntry, A),
) {
    let models = crate::models();
    assert!(!models.is_empty(), "no shipped model");
    let mut cases = Cases::new(name);
    for m in models {
        group(&mut cases, m, load(m));
    }
    cases.finish();
}

/// After a call: the state the instance is in, identified by `identify` from fresh copies of
/// the same call sequence (`make`), must be `want`; and wherever it is, `recover` (a reset
/// and what else the standard allows) on one more copy must make it usable again.
pub fn state_afterwards<I, S: PartialEq + Debug>(
    c: &mut Case,
    want: S,
    make: &dyn Fn() -> Result<I, String>,
    identify: impl FnOnce(&dyn Fn() -> Result<I, String>) -> Result<S, String>,
    recover: impl FnOnce(&mut Case, I),
) {
    match identify(make) {
        Ok(st) => c.expect(st == want, || {
            format!("afterwards in {st:?}, the standard says {want:?}")
        }),
        Err(e) => c.errs.push(e),
    }
    match make() {
        Ok(i) => recover(c, i),
        Err(e) => c.errs.push(e),
    }
}
