//! FMU states: foreign pointers, corrupted bytes, bytes of the FMI 2 face.

use super::*;

#[test]
fn fmu_states_are_checked_and_never_trusted() {
    per_model("fmi3-fmu-states", load, |cases, m, api| {
        restore(cases, &api, m);
        bad_bytes(cases, &api, m);
        other_face(cases, &api, m);
    });
}

/// A saved state restores the run and the mode, also through its bytes.
fn restore(cases: &mut Cases, api: &Api3, m: &ModelEntry) {
    let id = m.identifier;
    cases.case(
        format!("{id}: a saved state restores the run bit for bit, and the mode"),
        |c| {
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            let outs: Vec<(u32, usize)> = layout3(m)
                .with_causality(Causality::Output)
                .filter(|v| v.decl.ty == VarType::Real)
                .map(|v| (v.vr, v.count))
                .collect();
            let vrs: Vec<u32> = outs.iter().map(|o| o.0).collect();
            let n: usize = outs.iter().map(|o| o.1).sum();
            let (_, p) = i.get_state();
            let bytes = i.state_bytes(p).unwrap();
            let run = |i: &mut Inst3| -> Vec<f64> {
                let mut t = H;
                let mut y = Vec::new();
                for _ in 0..20 {
                    assert_eq!(i.step(t, H).0, OK);
                    t += H;
                    y.extend(i.get_f64(&vrs, n).1);
                }
                y
            };
            let a = run(&mut i);
            c.status(i.set_state(p), OK, "set");
            let b = run(&mut i);
            c.expect(a == b, || "the run after fmi3SetFMUState differs".into());
            let (s, q) = i.deserialize(&bytes);
            c.status(s, OK, "deserialize");
            c.status(i.terminate(), OK, "terminate");
            // Restoring after termination puts the instance back in Step Mode, at H.
            c.status(i.set_state(q), OK, "set after terminate");
            c.expect(run(&mut i) == a, || {
                "the run after restoring the deserialized state differs".into()
            });
        },
    );
}

/// Corrupted, truncated and foreign bytes are refused.
fn bad_bytes(cases: &mut Cases, api: &Api3, m: &ModelEntry) {
    let id = m.identifier;
    cases.case(
        format!("{id}: corrupted, truncated and foreign bytes are refused"),
        |c| {
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            let (_, p) = i.get_state();
            let bytes = i.state_bytes(p).unwrap();
            let mut flipped = bytes.clone();
            let k = bytes.len() / 2;
            flipped[k] ^= 0x40;
            for (what, b, needle) in [
                ("one bit flipped", flipped, "checksum"),
                (
                    "truncated",
                    bytes[..bytes.len() - 9].to_vec(),
                    "serialized state",
                ),
                ("empty", vec![], "too short"),
            ] {
                let mut i = reach(api, m, Reach::StepMode).unwrap();
                let (s, _) = i.deserialize(&b);
                c.status(s, ERROR, what);
                c.expect(i.last_message().contains(needle), || {
                    format!("{what}: {}", i.last_message())
                });
            }
        },
    );
}

/// States of the FMI 2 face are refused, and the other way.
fn other_face(cases: &mut Cases, api: &Api3, m: &ModelEntry) {
    let id = m.identifier;
    cases.case(
        format!("{id}: states of the FMI 2 face are refused, and the other way"),
        |c| {
            let api2 = Api::from_dist(id);
            // An FMI 2 instance of the same binary's model, with a serialized state.
            let Ok(mut i2) = Inst2::with(
                &api2,
                m.guid(),
                "fmi2",
                "file:///x",
                false,
                Recorder::default(),
            ) else {
                return c.expect(false, || "fmi2Instantiate".into());
            };
            let (_, st2) = i2.get_state();
            let (_, n) = i2.serialized_size(st2);
            let (_, bytes2) = i2.serialize(st2, n);
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            let (s, _) = i.deserialize(&bytes2);
            c.status(s, ERROR, "FMI 2 bytes into FMI 3");
            // The message says whose the bytes are and whose they are not, each face once.
            c.expect(
                i.last_message()
                    .contains("belongs to the FMI 2 face of this model")
                    && i.last_message().contains("not to its FMI 3 face"),
                || i.last_message(),
            );
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            c.status(i.set_state(st2), ERROR, "an FMI 2 state pointer");
            c.expect(i.last_message().contains("not an FMI 3 FMU state"), || {
                i.last_message()
            });
            // An FMI 2 instance pointer is no FMI 3 instance: refused without a log.
            // SAFETY: the FMU must recognise the foreign pointer by its magic.
            c.status(
                unsafe { (api.terminate)(i2.c) },
                ERROR,
                "fmi3Terminate on an FMI 2 instance",
            );
            let mut i = reach(api, m, Reach::StepMode).unwrap();
            let (_, p3) = i.get_state();
            let bytes3 = i.state_bytes(p3).unwrap();
            // The FMI 2 face must refuse them.
            let (s, _) = i2.deserialize(&bytes3);
            c.status(
                s,
                fmi_sys::fmi2::fmi2Status_fmi2Error,
                "FMI 3 bytes into FMI 2",
            );
        },
    );
}
