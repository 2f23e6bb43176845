//! The robot FMUs at N joints through the C API, measured side by side in one run and printed
//! with ratios:
//!
//! - one controller step (`fmi2SetReal` of the 5N inputs, `fmi2GetReal` of the N torques,
//!   `fmi2DoStep`: the order of a 1 kHz loop and of the harness's Gauss–Seidel master, where
//!   one evaluation of the law serves the torques and the step) of the Panda (N = 7) and
//!   PUMA 560 (N = 6) controllers, next to the same step of the 2-link controller, for every
//!   law; and, for ASTSMC, the order set, step, get (the torques read at the new time with
//!   the inputs not yet updated: a second evaluation of the law, as direct feedthrough
//!   requires);
//! - one plant step (N torques in, `fmi2DoStep`, 2N measurements out) of each robot arm;
//! - the 20 s Panda closed loop at 1 ms (20 000 steps, three FMUs, Gauss–Seidel order as in
//!   the harness), with the share of each FMU.
//!
//! Inputs are not synthetic: each replay feeds the inputs recorded from a closed-loop run of
//! the same FMUs. Timing on the thread's CPU clock; cases interleaved in rounds, medians.
//!
//!     ./build-fmu.sh && cargo bench --bench robot_step
//!     cargo bench --bench robot_step -- --quick

use std::hint::black_box;

use astsmc_testkit::import;
use astsmc_testkit::stats::median;
use astsmc_testkit::timing::cpu_ns;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;

const H: f64 = 1e-3;
/// Steps of the recorded loop (and of the closed-loop case): 20 s at 1 ms.
const STEPS: usize = 20_000;

struct Fmu {
    imp: Fmi2Import,
    inst: InstanceCS,
    controller_law: Option<i32>,
}

fn vr(imp: &Fmi2Import, name: &str) -> u32 {
    imp.model_description()
        .model_variables
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

fn vrs(imp: &Fmi2Import, name: &str, n: usize) -> Vec<u32> {
    (1..=n).map(|i| vr(imp, &format!("{name}[{i}]"))).collect()
}

impl Fmu {
    fn new(path: &str, controller_law: Option<i32>) -> Self {
        let imp = import(path);
        let inst = imp
            .instantiate_cs(path, false, false)
            .unwrap_or_else(|e| panic!("{path}: {e:?}; a stale dist/? run ./build-fmu.sh"));
        let mut f = Fmu {
            imp,
            inst,
            controller_law,
        };
        f.init();
        f
    }

    fn init(&mut self) {
        self.inst.setup_experiment(None, 0.0, None).expect("setup");
        if let Some(law) = self.controller_law {
            let c = vr(&self.imp, "controller");
            self.inst.set_integer(&[c], &[law]).expect("law");
        }
        self.inst.enter_initialization_mode().expect("enter");
        self.inst.exit_initialization_mode().expect("exit");
    }

    fn restart(&mut self) {
        self.inst.reset().expect("reset");
        self.init();
    }
}

/// A robot's three FMUs and the value references of the loop's signals.
struct Loop {
    plant: Fmu,
    ctrl: Fmu,
    traj: Fmu,
    n: usize,
    p_tau: Vec<u32>,
    p_meas: Vec<u32>,
    c_in: Vec<u32>,
    c_tau: Vec<u32>,
    r_out: Vec<u32>,
}

/// What one run of the loop fed each FMU, per step.
struct Recorded {
    ctrl_in: Vec<f64>,
    plant_in: Vec<f64>,
}

impl Loop {
    fn new(dir: &str, arm: &str, n: usize, law: i32) -> Self {
        let plant = Fmu::new(&format!("{dir}/{arm}"), None);
        let ctrl = Fmu::new(&format!("{dir}/SlidingModeController"), Some(law));
        let traj = Fmu::new(&format!("{dir}/JointTrajectory"), None);
        let p_meas = [vrs(&plant.imp, "q", n), vrs(&plant.imp, "dq", n)].concat();
        let c_in = ["q", "dq", "q_ref", "dq_ref", "ddq_ref"]
            .iter()
            .flat_map(|s| vrs(&ctrl.imp, s, n))
            .collect();
        let r_out = ["q_ref", "dq_ref", "ddq_ref"]
            .iter()
            .flat_map(|s| vrs(&traj.imp, s, n))
            .collect();
        Loop {
            p_tau: vrs(&plant.imp, "tau", n),
            c_tau: vrs(&ctrl.imp, "tau", n),
            plant,
            ctrl,
            traj,
            n,
            p_meas,
            c_in,
            r_out,
        }
    }

    fn restart(&mut self) {
        self.plant.restart();
        self.ctrl.restart();
        self.traj.restart();
    }

    /// Runs `steps` steps; the time spent in each FMU's calls (ns) if `timed`, and what was
    /// fed to the controller and the plant if `record`.
    fn run(&mut self, steps: usize, timed: bool, record: bool) -> ([f64; 3], Recorded) {
        let n = self.n;
        let mut meas = vec![0.0; 2 * n];
        let mut refs = vec![0.0; 3 * n];
        let mut u = vec![0.0; 5 * n];
        let mut tau = vec![0.0; n];
        let mut rec = Recorded {
            ctrl_in: Vec::new(),
            plant_in: Vec::new(),
        };
        let mut spent = [0.0; 3];
        let clock = |on: bool| if on { cpu_ns() } else { 0.0 };
        for k in 0..steps {
            let t = k as f64 * H;
            let t0 = clock(timed);
            self.traj
                .inst
                .get_real(&self.r_out, &mut refs)
                .expect("refs");
            let t1 = clock(timed);
            self.plant
                .inst
                .get_real(&self.p_meas, &mut meas)
                .expect("meas");
            let t2 = clock(timed);
            u[..2 * n].copy_from_slice(&meas);
            u[2 * n..].copy_from_slice(&refs);
            self.ctrl.inst.set_real(&self.c_in, &u).expect("ctrl in");
            self.ctrl.inst.get_real(&self.c_tau, &mut tau).expect("tau");
            let t3 = clock(timed);
            self.plant
                .inst
                .set_real(&self.p_tau, &tau)
                .expect("plant in");
            self.plant.inst.do_step(t, H, true).expect("plant step");
            let t4 = clock(timed);
            self.ctrl.inst.do_step(t, H, true).expect("ctrl step");
            let t5 = clock(timed);
            self.traj.inst.do_step(t, H, true).expect("traj step");
            let t6 = clock(timed);
            spent[0] += (t2 - t1) + (t4 - t3);
            spent[1] += (t3 - t2) + (t5 - t4);
            spent[2] += (t1 - t0) + (t6 - t5);
            if record {
                rec.ctrl_in.extend_from_slice(&u);
                rec.plant_in.extend_from_slice(&tau);
            }
        }
        (spent, rec)
    }
}

/// One replayed FMU: label, instance, inputs and outputs set and read, the recording, its
/// width (inputs per step) and whether the outputs are read before the step.
type Case = (String, Fmu, Vec<u32>, Vec<u32>, Vec<f64>, usize, bool);

/// Replays recorded inputs into one FMU: set, step, get (or set, get, step if `get_first`);
/// `width` inputs per step.
struct Replay<'a> {
    fmu: &'a mut Fmu,
    ins: Vec<u32>,
    outs: Vec<u32>,
    data: &'a [f64],
    width: usize,
    y: Vec<f64>,
    k: usize,
    get_first: bool,
}

impl Replay<'_> {
    /// ns per step over `batch` steps (restarting, untimed, at the end of the recording).
    fn time(&mut self, batch: usize) -> f64 {
        if self.k + batch > self.data.len() / self.width {
            self.fmu.restart();
            self.k = 0;
        }
        let t0 = cpu_ns();
        for _ in 0..batch {
            let u = &self.data[self.k * self.width..(self.k + 1) * self.width];
            let inst = &mut self.fmu.inst;
            inst.set_real(&self.ins, u).expect("set");
            if self.get_first {
                inst.get_real(&self.outs, &mut self.y).expect("get");
                inst.do_step(self.k as f64 * H, H, true).expect("step");
            } else {
                inst.do_step(self.k as f64 * H, H, true).expect("step");
                inst.get_real(&self.outs, &mut self.y).expect("get");
            }
            black_box(&self.y);
            self.k += 1;
        }
        (cpu_ns() - t0) / batch as f64
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let rounds = if quick { 5 } else { 30 };
    let batch = 1000;
    let laws = [
        (1, "ASTSMC"),
        (2, "ASTSMCSC"),
        (3, "ANFTSMC"),
        (4, "ANSMC"),
        (5, "CTC_PD"),
    ];
    println!("robot_step: medians over {rounds} rounds of {batch} steps, thread CPU time\n");
    println!("{:<34} {:>10} {:>18}", "case", "ns/step", "vs 2-link");
    for (law, name) in laws {
        // The 2-link reference: its own loop's recording.
        let mut two = Loop::new_two_link(law);
        let (_, rec2) = two.run(STEPS, false, true);
        two.restart();
        let mut cases: Vec<Case> = Vec::new();
        let (c_in, c_tau) = (two.c_in.clone(), two.c_tau.clone());
        cases.push((
            format!("2-link controller {name}"),
            two.ctrl,
            c_in,
            c_tau,
            rec2.ctrl_in,
            10,
            true,
        ));
        for (dir, arm, n) in [("Panda", "PandaArm", 7), ("Puma560", "Puma560Arm", 6)] {
            let mut l = Loop::new(dir, arm, n, law);
            let (_, rec) = l.run(STEPS, false, true);
            l.restart();
            let (c_in, c_tau) = (l.c_in.clone(), l.c_tau.clone());
            if law == 1 {
                // The other order, on a second instance of the same controller.
                let other = Fmu::new(&format!("{dir}/SlidingModeController"), Some(law));
                cases.push((
                    format!("{dir} controller {name}, set-step-get"),
                    other,
                    c_in.clone(),
                    c_tau.clone(),
                    rec.ctrl_in.clone(),
                    5 * n,
                    false,
                ));
            }
            cases.push((
                format!("{dir} controller {name}"),
                l.ctrl,
                c_in,
                c_tau,
                rec.ctrl_in,
                5 * n,
                true,
            ));
            if law == 1 {
                let (p_tau, p_meas) = (l.p_tau.clone(), l.p_meas.clone());
                cases.push((
                    format!("{dir} plant (default integrator)"),
                    l.plant,
                    p_tau,
                    p_meas,
                    rec.plant_in,
                    n,
                    false,
                ));
            }
        }
        let mut replays: Vec<Replay> = cases
            .iter_mut()
            .map(|(_, fmu, ins, outs, data, width, get_first)| Replay {
                y: vec![0.0; outs.len()],
                fmu,
                ins: ins.clone(),
                outs: outs.clone(),
                data,
                width: *width,
                k: 0,
                get_first: *get_first,
            })
            .collect();
        let mut times = vec![Vec::new(); replays.len()];
        for _ in 0..rounds {
            for (r, t) in replays.iter_mut().zip(&mut times) {
                t.push(r.time(batch));
            }
        }
        let med: Vec<f64> = times.iter().map(|t| median(t)).collect();
        for (i, (label, ..)) in cases.iter().enumerate() {
            let vs = if label.contains("controller") {
                format!("{:.2}x", med[i] / med[0])
            } else {
                String::new()
            };
            println!("{label:<34} {:>10.0} {vs:>18}", med[i]);
        }
    }
    // The Panda closed loop, 20 s at 1 ms, ASTSMC.
    let runs = if quick { 1 } else { 3 };
    let mut l = Loop::new("Panda", "PandaArm", 7, 1);
    let mut totals = Vec::new();
    let mut shares = Vec::new();
    for _ in 0..runs {
        // The total from a run without the per-call clock reads (each is a system call, about
        // 7 per step), the shares from a timed run.
        l.restart();
        let t0 = cpu_ns();
        l.run(STEPS, false, false);
        totals.push(cpu_ns() - t0);
        l.restart();
        let t0 = cpu_ns();
        let (spent, _) = l.run(STEPS, true, false);
        let timed = cpu_ns() - t0;
        shares.push(spent.map(|s| s / timed));
    }
    let total = median(&totals);
    let share = |i: usize| median(&shares.iter().map(|s| s[i]).collect::<Vec<_>>());
    println!(
        "\nPanda closed loop, 20 s at 1 ms (ASTSMC, 3 FMUs, C API): {:.3} s CPU ({:.1} us/step); plant {:.0} %, controller {:.0} %, trajectory {:.0} %, rest (timing) {:.0} % of a timed run",
        total * 1e-9,
        total / STEPS as f64 * 1e-3,
        100.0 * share(0),
        100.0 * share(1),
        100.0 * share(2),
        100.0 * (1.0 - share(0) - share(1) - share(2)),
    );
}

impl Loop {
    /// The 2-link loop of dist/: the same signals, N = 2.
    fn new_two_link(law: i32) -> Self {
        Loop::new(".", "TwoLinkArm", 2, law)
    }
}
