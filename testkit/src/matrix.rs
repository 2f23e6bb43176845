//! What the FMI 2 and the FMI 3 conformance matrices (`tests/it/conformance/`,
//! `tests/it/conformance3/`) do alike, written once: a group of cases over every shipped model,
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

/// A test of the test: the probes tell every state of `states` apart (`signature`: what
/// they see in a state).
pub fn assert_told_apart<S: Copy + Debug, P: PartialEq + Debug>(
    states: &[S],
    signature: impl Fn(S) -> P,
) {
    for (a, &sa) in states.iter().enumerate() {
        for &sb in &states[a + 1..] {
            assert_ne!(signature(sa), signature(sb), "{sa:?} and {sb:?} look alike");
        }
    }
}

/// After a call: `(want, freed)`, the state the standard prescribes (None: the instance is
/// gone, and then it must have been `freed`). The state the instance is in must be `want`, as
/// `identify` finds it from fresh copies of the same call sequence (`reach` a new instance,
/// then `call`); and wherever it is, `recover` (a reset and what else the standard allows) on
/// one more copy must make it usable again.
pub fn state_afterwards<I, S: PartialEq + Debug>(
    c: &mut Case,
    (want, freed): (Option<S>, bool),
    (reach, call): (impl Fn() -> Result<I, String>, impl Fn(&mut I)),
    identify: impl FnOnce(&dyn Fn() -> Result<I, String>) -> Result<S, String>,
    recover: impl FnOnce(&mut Case, I),
) {
    let Some(want) = want else {
        c.expect(freed, || "instance not freed".into());
        return;
    };
    let make = || {
        let mut i = reach()?;
        call(&mut i);
        Ok(i)
    };
    match identify(&make) {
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

/// What a call given an FMU state returned besides its status.
pub enum FromState {
    /// The serialized size.
    Size(usize),
    /// The serialized bytes.
    Bytes(Vec<u8>),
    /// The serialization of the state deserialized from the bytes (None: it has none).
    Deserialized(Option<Vec<u8>>),
}

/// What is wrong with `got`, from a call given a state whose serialization is `bytes`.
pub fn state_note(got: FromState, bytes: &[u8]) -> Option<String> {
    match got {
        FromState::Size(n) => (n != bytes.len()).then(|| format!("size {n} != {}", bytes.len())),
        FromState::Bytes(b) => {
            (b != bytes).then(|| "serializing twice gave different bytes".into())
        }
        FromState::Deserialized(b) => (b.as_deref() != Some(bytes))
            .then(|| "deserialized state serializes differently".into()),
    }
}
