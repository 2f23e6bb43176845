//! Writes the pure-Rust closed loop (`closed_loop::run`) of one paper case as CSV, with the
//! harness's column names, so that the fmpy co-simulation can be compared with it:
//!
//! ```sh
//! cargo run --release --example closed_loop_csv -- 5.2:ASTSMC out.csv
//! cargo run --release --example closed_loop_csv -- list
//! ```

use std::io::Write;

use astsmc_fmu::closed_loop::{LoopSpec, Record, run};
use astsmc_fmu::control::{AdaptiveLaw, ChiForm, Law};

/// `scenario:run` of the harness's scenario files, and the same loop built in Rust.
const CASES: &[&str] = &[
    "5.2:ASTSMC",
    "5.2:ANFTSMC",
    "5.2:ANSMC",
    "5.3:law40",
    "5.3:law8_noise",
    "5.3:law40_noise",
    "5.4:ASTSMCSC",
    "5.4:ASTSMC",
    "5.4:ASTSMCSC_m0",
];

fn spec(case: &str) -> Option<LoopSpec> {
    let law40 = |mut s: LoopSpec| {
        s.controller.st.adaptive_law = AdaptiveLaw::Ref29Eq40;
        s
    };
    let noisy = |mut s: LoopSpec| {
        s.plant.noise_q = 1e-3;
        s
    };
    let seeded = |mut s: LoopSpec| {
        s.plant.seed = 1;
        s
    };
    Some(match case {
        "5.2:ASTSMC" => LoopSpec::paper_5_2(Law::Astsmc),
        "5.2:ANFTSMC" => LoopSpec::paper_5_2(Law::Anftsmc),
        "5.2:ANSMC" => LoopSpec::paper_5_2(Law::Ansmc),
        "5.3:law40" => seeded(law40(LoopSpec::paper_5_2(Law::Astsmc))),
        "5.3:law8_noise" => seeded(noisy(LoopSpec::paper_5_2(Law::Astsmc))),
        "5.3:law40_noise" => seeded(noisy(law40(LoopSpec::paper_5_2(Law::Astsmc)))),
        "5.4:ASTSMCSC" => LoopSpec::paper_5_4(Law::Astsmcsc),
        "5.4:ASTSMC" => LoopSpec::paper_5_4(Law::Astsmc),
        "5.4:ASTSMCSC_m0" => {
            let mut s = LoopSpec::paper_5_4(Law::Astsmcsc);
            s.controller.comp.form = ChiForm::M0Scaled;
            s
        }
        _ => return None,
    })
}

/// The record's signals as (harness column, value at step k).
fn columns(r: &Record, k: usize) -> Vec<(String, f64)> {
    // The two-valued signals, `name[1]` and `name[2]` in the harness.
    let pairs: [(&str, &[[f64; 2]]); 13] = [
        ("Plant.q_true", &r.q),
        ("Plant.dq_true", &r.dq),
        ("Plant.q", &r.q_meas),
        ("Plant.dq", &r.dq_meas),
        ("Trajectory.q_ref", &r.q_ref),
        ("Trajectory.dq_ref", &r.dq_ref),
        ("Trajectory.ddq_ref", &r.ddq_ref),
        ("Controller.tau", &r.tau),
        ("Controller.tau_cmd", &r.tau_cmd),
        ("Controller.e", &r.e),
        ("Controller.s", &r.s),
        ("Controller.delta", &r.delta),
        ("Controller.chi", &r.chi),
    ];
    let mut c = vec![("time".to_string(), r.t[k])];
    for (name, v) in pairs {
        for (j, x) in v[k].iter().enumerate() {
            c.push((format!("{name}[{}]", j + 1), *x));
        }
    }
    c.push(("Controller.L".to_string(), r.l[k]));
    c
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [cmd] if cmd == "list" => {
            for c in CASES {
                println!("{c}");
            }
        }
        [case, out] => {
            let Some(s) = spec(case) else {
                eprintln!("unknown case {case}; known: {}", CASES.join(", "));
                return std::process::ExitCode::FAILURE;
            };
            let r = match run(&s) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("closed loop {case} failed: {e}");
                    return std::process::ExitCode::FAILURE;
                }
            };
            let file = std::fs::File::create(out).expect("create the output file");
            let mut f = std::io::BufWriter::new(file);
            let names: Vec<String> = columns(&r, 0).into_iter().map(|(n, _)| n).collect();
            writeln!(f, "{}", names.join(",")).expect("write");
            for k in 0..r.t.len() {
                // {:?} prints the shortest text that reads back as the same f64.
                let row: Vec<String> = columns(&r, k)
                    .iter()
                    .map(|(_, x)| format!("{x:?}"))
                    .collect();
                writeln!(f, "{}", row.join(",")).expect("write");
            }
        }
        _ => {
            eprintln!("usage: closed_loop_csv list | CASE OUT.csv");
            return std::process::ExitCode::FAILURE;
        }
    }
    std::process::ExitCode::SUCCESS
}
