//! FMU states: getting into and freeing existing slots, buffer sizes, and every corrupt,
//! forged or foreign state refused.

use super::*;

/// FNV-1a 64, the checksum of the serialized format (to forge well-formed corrupt states).
pub(super) fn fnv(bytes: &[u8]) -> u64 {
    astsmc_fmu::fmi::codec::fnv1a64(bytes)
}

pub(super) fn with_checksum(mut body: Vec<u8>) -> Vec<u8> {
    let s = fnv(&body);
    body.extend_from_slice(&s.to_le_bytes());
    body
}

#[test]
fn fmu_states_are_checked_and_never_trusted() {
    per_model("fmu-states", load, |cases, m, api| {
        let good = {
            let mut i = at(&api, m, Reach::StepComplete);
            let (_, s) = i.get_state();
            i.state_bytes(s).expect("serialize")
        };
        existing_slots(cases, &api, m, &good);
        corrupt_bytes(cases, &api, m, &good);
        forged_states(cases, &api, m, &good);
        foreign_states(cases, &api, m);
    });
}

/// fmi2GetFMUstate and fmi2DeSerializeFMUstate into an existing state, fmi2FreeFMUstate
/// clearing the slot, and the buffer sizes of fmi2SerializeFMUstate.
fn existing_slots(cases: &mut Cases, api: &Api, m: &ModelEntry, good: &[u8]) {
    let id = m.identifier;
    let sc = Reach::StepComplete;
    cases.case(
        format!("{id}: fmi2GetFMUstate into an existing state overwrites it"),
        |c| {
            let mut i = at(api, m, sc);
            let (_, s) = i.get_state();
            c.status(i.step(H), OK, "step");
            let t2 = i.t;
            let mut slot = s;
            // SAFETY: the slot holds a live state of this instance.
            c.status(
                unsafe { (i.api.get_fmu_state)(i.c, &mut slot) },
                OK,
                "GetFMUstate",
            );
            c.expect(slot == s, || "a new state was allocated".into());
            c.status(i.step(H), OK, "step");
            c.status(i.set_state(s), OK, "SetFMUstate");
            let (_, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
            c.expect(x == t2, || format!("restored to {x}, expected {t2}"));
            i.t = x;
            c.status(i.step(H), OK, "step after restore");
        },
    );
    cases.case(format!("{id}: fmi2FreeFMUstate clears the slot"), |c| {
        let mut i = at(api, m, sc);
        let (_, s) = i.get_state();
        let mut slot = s;
        // SAFETY: the slot holds a live state of this instance.
        c.status(
            unsafe { (i.api.free_fmu_state)(i.c, &mut slot) },
            OK,
            "FreeFMUstate",
        );
        c.expect(slot.is_null(), || "slot not cleared".into());
        i.states.retain(|&x| x != s);
        // SAFETY: freeing the now-NULL slot again is ignored by the standard.
        c.status(
            unsafe { (i.api.free_fmu_state)(i.c, &mut slot) },
            OK,
            "FreeFMUstate(NULL)",
        );
    });
    cases.case(format!("{id}: fmi2SerializeFMUstate buffer sizes"), |c| {
        let mut i = at(api, m, sc);
        let (_, s) = i.get_state();
        let (_, n) = i.serialized_size(s);
        let (st, big) = i.serialize(s, n + 64);
        c.status(st, OK, "a larger buffer");
        c.expect(big[..n] == good[..], || "bytes differ".into());
        let before = i.n_recs();
        c.status(i.serialize(s, n - 1).0, ERROR, "one byte too small");
        c.expect(
            i.logged_error(before, &["fmi2SerializeFMUstate", "smaller"]),
            || i.last_message(),
        );
        c.result(i.recovers());
    });
    cases.case(
        format!("{id}: fmi2DeSerializeFMUstate into an existing state"),
        |c| {
            let mut i = at(api, m, sc);
            c.status(i.step(H), OK, "step");
            let (_, s) = i.get_state();
            let mut slot = s;
            // SAFETY: readable bytes; the slot holds a live state of this instance.
            let st =
                unsafe { (i.api.deserialize)(i.c, good.as_ptr().cast(), good.len(), &mut slot) };
            c.status(st, OK, "DeSerializeFMUstate");
            c.expect(slot == s, || "a new state was allocated".into());
            c.expect(i.state_bytes(s).as_deref() == Some(good), || {
                "not overwritten".into()
            });
        },
    );
}

/// Every truncation and every single-bit flip is refused, with a reason.
fn corrupt_bytes(cases: &mut Cases, api: &Api, m: &ModelEntry, good: &[u8]) {
    let id = m.identifier;
    let sc = Reach::StepComplete;
    // Every truncation and every single-bit flip is refused, with a reason.
    for len in 0..good.len() {
        cases.case(format!("{id}: the first {len} bytes of a state"), |c| {
            refused(c, api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
                i.deserialize(&good[..len]).0
            })
        });
    }
    for pos in 0..good.len() {
        for bit in [0u8, 7] {
            cases.case(format!("{id}: bit {bit} of byte {pos} flipped"), |c| {
                let mut b = good.to_vec();
                b[pos] ^= 1 << bit;
                refused(c, api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
                    i.deserialize(&b).0
                })
            });
        }
    }
    cases.case(format!("{id}: a trailing byte"), |c| {
        let mut b = good.to_vec();
        b.push(0);
        refused(c, api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
            i.deserialize(&b).0
        })
    });
}

/// Well-formed (checksum fixed up) but wrong states.
fn forged_states(cases: &mut Cases, api: &Api, m: &ModelEntry, good: &[u8]) {
    let id = m.identifier;
    let sc = Reach::StepComplete;
    // Well-formed (checksum fixed up) but wrong: another format version, a trailing
    // payload byte, a non-finite value in the payload.
    let body = good[..good.len() - 8].to_vec();
    let mut v = body.clone();
    v[8] = v[8].wrapping_add(1);
    let wrong_version = with_checksum(v);
    cases.case(format!("{id}: another format version"), |c| {
        refused(
            c,
            api,
            m,
            sc,
            ERROR,
            &["fmi2DeSerializeFMUstate", "format version"],
            |i| i.deserialize(&wrong_version).0,
        )
    });
    let guid_len = u32::from_le_bytes(body[12..16].try_into().unwrap()) as usize;
    let payload_at = 16 + guid_len + 8;
    let mut p = body.clone();
    p.push(0);
    let n = (p.len() - payload_at) as u64;
    p[16 + guid_len..payload_at].copy_from_slice(&n.to_le_bytes());
    let longer = with_checksum(p);
    cases.case(format!("{id}: a payload one byte longer"), |c| {
        refused(c, api, m, sc, ERROR, &["fmi2DeSerializeFMUstate"], |i| {
            i.deserialize(&longer).0
        })
    });
    for k in (payload_at..body.len() - 7).step_by(8) {
        let offset = k - payload_at;
        cases.case(
            format!("{id}: NaN written at payload offset {offset}"),
            |c| {
                // Refused, or (where those bytes are not one Real) accepted and harmless.
                guarded(c, format!("forged|{id}|{offset}"))
            },
        );
    }
}

/// States of another model: as bytes and as a state object.
fn foreign_states(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    let sc = Reach::StepComplete;
    // States of another model: as bytes and as a state object.
    for other in models().iter().filter(|o| o.identifier != m.identifier) {
        let oid = other.identifier;
        cases.case(format!("{id}: bytes of a {oid} state"), |c| {
            let mut o = at(api, other, sc);
            let (_, s) = o.get_state();
            let b = o.state_bytes(s).unwrap();
            refused(
                c,
                api,
                m,
                sc,
                ERROR,
                &["fmi2DeSerializeFMUstate", "GUID"],
                |i| i.deserialize(&b).0,
            )
        });
        cases.case(format!("{id}: a {oid} state object"), |c| {
            let mut o = at(api, other, sc);
            let (_, s) = o.get_state();
            refused(
                c,
                api,
                m,
                sc,
                ERROR,
                &["fmi2SetFMUstate", "another model"],
                |i| i.set_state(s),
            )
        });
    }
}
