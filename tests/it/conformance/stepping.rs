//! Step sizes and communication points, a step that may hang (in a guarded child process)
//! and the status kinds.

use super::*;

/// How long a single fmi2DoStep may take before it is reported as a hang. Not a timing
/// requirement: a step of any size must return (succeed or fail) in well under a second;
/// this only keeps a hung call from hanging the whole test run.
pub(super) const HANG: std::time::Duration = std::time::Duration::from_secs(30);

pub(super) const GUARD_ENV: &str = "ASTSMC_CONFORMANCE_GUARDED";

/// Runs `job` (see [`run_job`]) in a child process, this test binary filtered to
/// [`guarded_child`], so that a hang can be killed after [`HANG`] and a crash is reported as a
/// failed case instead of taking the run down.
pub(super) fn guarded(c: &mut Case, job: String) {
    use std::io::Read;
    use std::process::{Command, Stdio};
    // The test's name in the binary: its module path without the crate's name.
    let (_, module) = module_path!().split_once("::").unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            &format!("{module}::guarded_child"),
            "--nocapture",
            "--test-threads=1",
        ])
        .env(GUARD_ENV, &job)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn the guarded child");
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait") {
            break st;
        }
        if start.elapsed() > HANG {
            let _ = child.kill();
            let _ = child.wait();
            return c.errs.push(format!(
                "{job}: had not returned after {} s: it hangs",
                HANG.as_secs()
            ));
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    let mut out = String::new();
    let _ = child.stdout.take().unwrap().read_to_string(&mut out);
    for line in out.lines() {
        if let Some(e) = line.strip_prefix("GUARDED-ERR: ") {
            c.errs.push(e.to_string());
        }
    }
    c.expect(out.lines().any(|l| l == "GUARDED-DONE"), || {
        format!("{job}: the child process died ({status})")
    });
}

/// A guarded job: `step1e9|<model>` or `forged|<model>|<offset>`.
pub(super) fn run_job(job: &str) -> Vec<String> {
    let parts: Vec<&str> = job.split('|').collect();
    let m = astsmc_testkit::model(parts[1]);
    let api = load(m);
    let mut c = Case::default();
    let mut i = at(&api, m, Reach::StepComplete);
    let before = i.n_recs();
    match parts[0] {
        "step1e9" => match i.step(1e9) {
            OK => {
                let (s, y) = i.get_real(&real_outputs(m));
                c.status(s, OK, "GetReal");
                c.expect(y.iter().all(|x| x.is_finite()), || format!("outputs {y:?}"));
            }
            ERROR => c.expect(i.logged_error(before, &["fmi2DoStep"]), || "silent".into()),
            s => c.errs.push(format!("DoStep gave {s}")),
        },
        "forged" => {
            let offset: usize = parts[2].parse().unwrap();
            let forged = forge_nan(&mut i, offset);
            let before = i.n_recs();
            let (s, st) = i.deserialize(&forged);
            match s {
                ERROR => c.expect(i.logged_error(before, &["fmi2DeSerializeFMUstate"]), || {
                    "silent".into()
                }),
                OK => {
                    c.status(i.set_state(st), OK, "SetFMUstate");
                    let (_, t) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
                    i.t = t;
                    steps_are_finite_or_refused(&mut c, &mut i, m, "forged state");
                }
                s => c.errs.push(format!("DeSerialize gave {s}")),
            }
        }
        other => panic!("unknown job {other}"),
    }
    c.result(i.recovers());
    c.errs
}

/// The state of `i` serialized, with a NaN written over the 8 payload bytes at `offset` and
/// the checksum fixed up (a well-formed but forged state).
pub(super) fn forge_nan(i: &mut Inst, offset: usize) -> Vec<u8> {
    let (_, s) = i.get_state();
    let good = i.state_bytes(s).expect("serialize");
    let mut body = good[..good.len() - 8].to_vec();
    let k = payload_start(&body) + offset;
    body[k..k + 8].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
    with_checksum(body)
}

/// Where the payload starts: after magic (8), version (4), GUID length (4), GUID and the
/// payload length (8).
pub(super) fn payload_start(body: &[u8]) -> usize {
    let guid_len = u32::from_le_bytes(body[12..16].try_into().unwrap()) as usize;
    16 + guid_len + 8
}

/// The child side of [`guarded`]; does nothing in a normal run.
#[test]
fn guarded_child() {
    let Ok(job) = std::env::var(GUARD_ENV) else {
        return;
    };
    // The harness has printed "test guarded_child ... " without a newline.
    println!();
    for e in run_job(&job) {
        println!("GUARDED-ERR: {}", e.replace('\n', " "));
    }
    println!("GUARDED-DONE");
}

#[test]
fn step_sizes_and_communication_points_are_checked() {
    per_model("steps", load, |cases, m, api| {
        bad_steps(cases, &api, m);
        edge_steps(cases, &api, m);
        step_that_may_hang_and_after_it(cases, &api, m);
    });
}

/// Step sizes and communication points that are refused.
fn bad_steps(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    let sc = Reach::StepComplete;
    for h in [
        0.0,
        -0.0,
        -1e-3,
        -1e308,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        cases.case(format!("{id}: h = {h}"), |c| {
            refused(
                c,
                api,
                m,
                sc,
                ERROR,
                &["fmi2DoStep", "communicationStepSize"],
                |i| i.step(h),
            )
        });
    }
    for dt in [1e-3, -1e-3, 1e-6, -1e-6, 1.0] {
        cases.case(format!("{id}: communication point off by {dt:e}"), |c| {
            refused(
                c,
                api,
                m,
                sc,
                ERROR,
                &["fmi2DoStep", "differs from the time reached"],
                |i| i.step_at(i.t + dt, H),
            )
        });
    }
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        cases.case(format!("{id}: communication point {t}"), |c| {
            refused(
                c,
                api,
                m,
                sc,
                ERROR,
                &["fmi2DoStep", "currentCommunicationPoint"],
                |i| i.step_at(t, H),
            )
        });
    }
}

/// Steps at the edges that are accepted (or refused) as documented.
fn edge_steps(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    let sc = Reach::StepComplete;
    cases.case(
        format!("{id}: communication point off by rounding (1e-13) is accepted"),
        |c| {
            let mut i = at(api, m, sc);
            let t = i.t + 1e-13;
            c.status(i.step_at(t, H), OK, "DoStep");
            let (s, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
            c.status(s, OK, "GetRealStatus");
            c.expect(x == t + H, || format!("last successful time {x}"));
        },
    );
    cases.case(format!("{id}: the smallest positive step (5e-324)"), |c| {
        let mut i = at(api, m, Reach::InitMode);
        c.status(i.exit(), OK, "exit");
        c.status(i.step(5e-324), OK, "DoStep");
        let (_, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
        c.expect(x == 5e-324, || format!("last successful time {x}"));
        steps_are_finite_or_refused(c, &mut i, m, "after h = 5e-324");
    });
    cases.case(format!("{id}: a step past the stop time"), |c| {
        let mut i = at(api, m, Reach::Instantiated);
        c.status(i.setup(Some(20.0)), OK, "setup with stop time 20");
        c.status(i.enter(), OK, "enter");
        c.status(i.exit(), OK, "exit");
        let before = i.n_recs();
        c.status(i.step(1e9), ERROR, "DoStep h = 1e9 past the stop time");
        c.expect(i.logged_error(before, &["past the stop time"]), || {
            i.last_message()
        });
        c.result(i.recovers());
    });
    // h = 1e9 without a stop time: the model must either take the step (finite outputs)
    // or refuse it with a reason, and return. Run on its own thread to catch a hang.
}

/// A huge step without a stop time (guarded), the final values and the status kinds.
fn step_that_may_hang_and_after_it(cases: &mut Cases, api: &Api, m: &ModelEntry) {
    let id = m.identifier;
    let sc = Reach::StepComplete;
    cases.case(format!("{id}: h = 1e9 returns"), |c| {
        guarded(c, format!("step1e9|{id}"))
    });
    cases.case(
        format!("{id}: after fmi2Terminate the final values stay readable"),
        |c| {
            let mut i = at(api, m, sc);
            let outs = real_outputs(m);
            let (_, y0) = i.get_real(&outs);
            c.status(i.terminate(), OK, "terminate");
            let (s, y1) = i.get_real(&outs);
            c.status(s, OK, "GetReal when terminated");
            c.expect(
                y0.iter().zip(&y1).all(|(a, b)| a.to_bits() == b.to_bits()),
                || format!("{y0:?} became {y1:?}"),
            );
            let (s, x) = i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime);
            c.status(s, OK, "GetRealStatus when terminated");
            c.expect(x == i.t, || format!("last successful time {x}"));
            c.result(i.recovers());
        },
    );
    cases.case(format!("{id}: status kinds that cannot be reported give fmi2Discard and leave the instance usable"), |c| {
        let mut i = at(api, m, sc);
        for kind in [fmi2StatusKind_fmi2DoStepStatus, fmi2StatusKind_fmi2PendingStatus, fmi2StatusKind_fmi2Terminated, 42] {
            let (s, _) = i.real_status(kind);
            c.status(s, DISCARD, "GetRealStatus");
        }
        c.status(i.step(H), OK, "DoStep after the Discards");
    });
}
