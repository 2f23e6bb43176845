//! Where the time of a communication step goes, measured side by side in one run and printed
//! as ratios (issue 8):
//!
//! - (a) one step of each built FMU (`dist/*.fmu`, loaded with the `fmi` crate) through the C
//!   API: `fmi2SetReal` of every Real input, `fmi2DoStep`, `fmi2GetReal` of every Real output;
//! - (b) the same call sequence (same numbers of values set and read) on `Feedthrough`, the
//!   trivial y = u model served by the same library: the FFI floor. Its FMU is packaged for
//!   this run in a temporary folder (by `fmu-meta package`) from its modelDescription (the
//!   code that `fmu-meta xml` runs) and the very binary inside `dist/JointTrajectory.fmu`, so
//!   (a) and (b) run the same machine code;
//! - (c) the same update with the pure-Rust models and laws, no FMI;
//! - (d) the 20 s closed loop of scenario 5.2 at 1 ms (20 000 steps) with the three FMUs, per
//!   controller law, in the harness's Gauss–Seidel order, against the pure-Rust loop, and the
//!   plant's share of each;
//! - (e) the FMI 3 face next to the FMI 2 one: one controller step per law through the FMI 3
//!   API (`dist/fmi3/`: `fmi3SetFloat64` of the five input arrays, `fmi3DoStep`,
//!   `fmi3GetFloat64` of the output arrays) beside its FMI 2 step (a), and the trivial-model
//!   floor through both faces (Feedthrough, 10 values set and 10 read), as ratios FMI 3 / FMI 2.
//!
//! Inputs are not synthetic: every replay feeds the inputs the model sees in the pure-Rust
//! closed loop of 5.2 (its recorded torques for the plant, its measurements and references for
//! the controller), so the branches of the laws are taken as in a real run; a replay restarts
//! (outside the timed region) after the 20 000 recorded steps.
//!
//! Timing: the thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), so that the time the thread
//! waits for a core on a shared machine is not counted. The cases are measured in interleaved
//! rounds (each round times one batch of every case, batches of about 2 ms), so slow drifts
//! hit every case alike; figures are medians over rounds, and ratios are medians of the
//! per-round ratios.
//!
//!     ./build-fmu.sh && cargo bench --bench fmu_step
//!     cargo bench --bench fmu_step -- --quick            # fewer rounds
//!     cargo bench --bench fmu_step -- --json out.json    # also write the figures as JSON
//!     cargo bench --bench fmu_step -- --only loop        # only (d) (or: --only step)
//!     cargo bench --bench fmu_step -- --only fmi3        # only (e)
//!     cargo bench --bench fmu_step -- --profile "(a) SlidingModeController ASTSMC"
//!                                     # only that case, 5 s, e.g. under `perf record`

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use astsmc_fmu::closed_loop::{self, ClosedLoop, LoopSpec, Record};
use astsmc_fmu::control::{Controller, Inputs, Law};
use astsmc_fmu::dynamics::TwoLinkArm;
use astsmc_fmu::fmi::model::Causality;
use astsmc_fmu::models::sliding_mode_controller;
use astsmc_fmu::plant::Plant;
use astsmc_fmu::trajectory::Trajectory;
use astsmc_testkit::stats::{median, min, quantile};
use astsmc_testkit::timing::time_ns;
use astsmc_testkit::{float64s3, import, model, names, reals as vrs, shared_lib, vr_of};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model, GetSet as _};
use nalgebra::Vector2;

const H: f64 = 1e-3;
/// Communication steps of the 20 s run of 5.2 (and the length of every replay).
const N: usize = 20_000;
/// Target duration of one timed batch, ns.
const BATCH_NS: f64 = 2e6;

// ----- options -----------------------------------------------------------------------------

struct Options {
    rounds: usize,
    loop_rounds: usize,
    json: Option<PathBuf>,
    steps: bool,
    loops: bool,
    fmi3: bool,
    /// Only run the step case whose name contains this, for about 5 s (for `perf record`).
    profile: Option<String>,
}

fn options() -> Options {
    let mut o = Options {
        rounds: 60,
        loop_rounds: 9,
        json: None,
        steps: true,
        loops: true,
        fmi3: true,
        profile: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => {
                o.rounds = 15;
                o.loop_rounds = 3;
            }
            "--rounds" => {
                o.rounds = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .expect("--rounds N")
            }
            "--profile" => {
                o.profile = Some(args.next().expect("--profile CASE"));
                o.loops = false;
                o.fmi3 = false;
            }
            "--json" => o.json = Some(args.next().expect("--json FILE").into()),
            "--only" => match args.next().as_deref() {
                Some("step") => (o.loops, o.fmi3) = (false, false),
                Some("loop") => (o.steps, o.fmi3) = (false, false),
                Some("fmi3") => (o.steps, o.loops) = (false, false),
                other => panic!("--only step|loop|fmi3, got {other:?}"),
            },
            // `cargo bench` passes --bench; criterion-style filters are not used here.
            _ => {}
        }
    }
    o
}

// ----- FMUs ----------------------------------------------------------------------------------

/// The temporary folder of this run (the Feedthrough FMU); removed on drop.
struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Packages `Feedthrough.fmu` in a temporary folder with the binary found in `shipped` (an
/// extracted dist FMU) and the modelDescription generated from the declaration, with the
/// packager `build-fmu.sh` uses (`fmu-meta package`).
fn feedthrough_fmu(shipped: &Fmi2Import, shipped_id: &str) -> (TempDir, PathBuf) {
    let bin = std::fs::read(shared_lib(shipped, shipped_id)).expect("the shipped binary");
    let xml =
        astsmc_fmu::fmi::v2::xml::model_description(&model("Feedthrough").info()).expect("xml");
    let dir =
        TempDir(std::env::temp_dir().join(format!("astsmc-fmu-bench-{}", std::process::id())));
    let stage = dir.0.join("Feedthrough");
    std::fs::create_dir_all(stage.join("binaries/linux64")).expect("temp dir");
    std::fs::write(stage.join("modelDescription.xml"), xml).expect("modelDescription.xml");
    std::fs::write(stage.join("binaries/linux64/Feedthrough.so"), bin).expect("the binary");
    let fmu = dir.0.join("Feedthrough.fmu");
    package(&stage, &fmu);
    (dir, fmu)
}

/// Zips the folder `stage` into the FMU `fmu` with `fmu-meta package`.
fn package(stage: &std::path::Path, fmu: &std::path::Path) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fmu-meta"))
        .arg("package")
        .args([stage, fmu])
        .output()
        .expect("run fmu-meta package");
    assert!(
        out.status.success(),
        "fmu-meta package: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The FMI 3 `Feedthrough.fmu`, packaged as [`feedthrough_fmu`] packages the FMI 2 one.
fn feedthrough_fmu3(dir: &TempDir, bin: &std::path::Path) -> PathBuf {
    let xml =
        astsmc_fmu::fmi::v3::xml::model_description(&model("Feedthrough").info()).expect("xml3");
    let stage = dir.0.join("Feedthrough3");
    std::fs::create_dir_all(stage.join("binaries/x86_64-linux")).expect("temp dir");
    std::fs::write(stage.join("modelDescription.xml"), xml).expect("modelDescription.xml");
    std::fs::copy(bin, stage.join("binaries/x86_64-linux/Feedthrough.so")).expect("the binary");
    let fmu = dir.0.join("Feedthrough3.fmu");
    package(&stage, &fmu);
    fmu
}

/// (e): an FMI 3 instance stepped as [`FmuStep`] steps an FMI 2 one: the input arrays set
/// whole, a step, the output arrays read whole.
struct Fmu3Step {
    inst: fmi::fmi3::instance::InstanceCS,
    /// The extracted FMU (dropped after the instance).
    _imp: Fmi3Import,
    int64s: Vec<(u32, i64)>,
    ins: Vec<u32>,
    outs: Vec<u32>,
    /// Input values per step (`n_in` of them).
    u: Vec<f64>,
    n_in: usize,
    y: Vec<f64>,
}

impl Fmu3Step {
    fn new(
        imp: Fmi3Import,
        int64s: Vec<(u32, i64)>,
        ins: Vec<u32>,
        outs: Vec<u32>,
        n_out: usize,
        u: Vec<f64>,
    ) -> Self {
        let inst = imp
            .instantiate_cs("fmi3-bench", false, false, false, false, &[])
            .unwrap_or_else(|e| {
                panic!("fmi3InstantiateCoSimulation failed ({e:?}); run ./build-fmu.sh")
            });
        let n_in = u.len() / N;
        let mut s = Self {
            _imp: imp,
            inst,
            int64s,
            ins,
            outs,
            u,
            n_in,
            y: vec![0.0; n_out],
        };
        s.init();
        s
    }

    fn init(&mut self) {
        let i = &mut self.inst;
        for &(vr, v) in &self.int64s {
            i.set_int64(&[vr], &[v]).expect("set parameter");
        }
        i.enter_initialization_mode(None, 0.0, None)
            .expect("enter init");
        i.exit_initialization_mode().expect("exit init");
    }
}

impl Step for Fmu3Step {
    fn restart(&mut self) {
        self.inst.reset().expect("reset");
        self.init();
    }
    fn step(&mut self, k: usize, t: f64) {
        let m = self.n_in;
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        if m > 0 {
            self.inst
                .set_float64(&self.ins, row(&self.u, m, k))
                .expect("fmi3SetFloat64");
        }
        self.inst
            .do_step(t, H, true, &mut ev, &mut term, &mut early, &mut last)
            .expect("fmi3DoStep");
        self.inst
            .get_float64(&self.outs, &mut self.y)
            .expect("fmi3GetFloat64");
        black_box(&self.y);
    }
}

/// One instance with the settings applied at each (re)start.
struct Fmu {
    inst: InstanceCS,
    ints: Vec<(u32, i32)>,
}

impl Fmu {
    fn new(imp: &Fmi2Import, name: &str, ints: Vec<(u32, i32)>) -> Self {
        let inst = imp.instantiate_cs(name, false, false).unwrap_or_else(|e| {
            panic!("{name}: fmi2Instantiate failed ({e:?}); a stale dist/? run ./build-fmu.sh")
        });
        let mut f = Fmu { inst, ints };
        f.init();
        f
    }

    fn init(&mut self) {
        let i = &mut self.inst;
        i.setup_experiment(None, 0.0, None).expect("setup");
        for &(vr, v) in &self.ints {
            i.set_integer(&[vr], &[v]).expect("set parameter");
        }
        i.enter_initialization_mode().expect("enter init");
        i.exit_initialization_mode().expect("exit init");
    }

    fn restart(&mut self) {
        self.inst.reset().expect("reset");
        self.init();
    }
}

// ----- the recorded closed loop ----------------------------------------------------------------

/// Per step of the pure-Rust 5.2 loop: the controller's inputs and the applied torque.
struct Recorded {
    rec: Record,
}

impl Recorded {
    fn new(law: Law) -> Self {
        Self {
            rec: closed_loop::run(&LoopSpec::paper_5_2(law)).expect("the 5.2 loop runs"),
        }
    }

    /// The value at step k of an FMU input called `name` (controller or plant inputs).
    fn input(&self, name: &str, k: usize) -> f64 {
        let r = &self.rec;
        let (base, i) = name.split_once('[').expect("an array input");
        let i = i.trim_end_matches(']').parse::<usize>().unwrap() - 1;
        let series = match base {
            "q" => &r.q_meas,
            "dq" => &r.dq_meas,
            "q_ref" => &r.q_ref,
            "dq_ref" => &r.dq_ref,
            "ddq_ref" => &r.ddq_ref,
            "tau" => &r.tau,
            "tau_ext" => return 0.0,
            _ => panic!("no recorded series for {name}"),
        };
        series[k][i]
    }

    /// `names` at every step, flattened (step-major).
    fn table(&self, names: &[String]) -> Vec<f64> {
        (0..N)
            .flat_map(|k| names.iter().map(move |n| self.input(n, k)))
            .collect()
    }

    fn inputs(&self, k: usize) -> Inputs<2> {
        let r = &self.rec;
        Inputs::from_arrays(
            r.q_meas[k],
            r.dq_meas[k],
            r.q_ref[k],
            r.dq_ref[k],
            r.ddq_ref[k],
        )
    }
}

// ----- cases ---------------------------------------------------------------------------------

/// Something stepped in batches: replays restart after `N` steps, outside the timed region.
trait Case {
    fn left(&self) -> usize;
    fn restart(&mut self);
    fn run(&mut self, n: usize);
}

/// One step of a replay of the recorded run: step `k` (from 0) at time `t`.
trait Step {
    /// Back to the state of step 0.
    fn restart(&mut self);
    fn step(&mut self, k: usize, t: f64);
}

/// A [`Step`] replayed as a [`Case`]: where the replay is, `k` steps done at time `t`.
struct Replay<S> {
    s: S,
    k: usize,
    t: f64,
}

fn replay(s: impl Step + 'static) -> Box<dyn Case> {
    Box::new(Replay { s, k: 0, t: 0.0 })
}

impl<S: Step> Case for Replay<S> {
    fn left(&self) -> usize {
        N - self.k
    }
    fn restart(&mut self) {
        self.s.restart();
        self.k = 0;
        self.t = 0.0;
    }
    fn run(&mut self, n: usize) {
        for _ in 0..n {
            self.s.step(self.k, self.t);
            self.t += H;
            self.k += 1;
        }
    }
}

/// Step `k`'s row of a step-major table of `m` values per step.
fn row(u: &[f64], m: usize, k: usize) -> &[f64] {
    &u[k * m..(k + 1) * m]
}

/// (a) and (b): set inputs, step, get outputs, through the `fmi` crate and the C API.
struct FmuStep {
    fmu: Fmu,
    ins: Vec<u32>,
    outs: Vec<u32>,
    /// Input values, `ins.len()` per step.
    u: Vec<f64>,
    y: Vec<f64>,
}

impl FmuStep {
    fn new(fmu: Fmu, ins: Vec<u32>, outs: Vec<u32>, u: Vec<f64>) -> Self {
        assert_eq!(u.len(), ins.len() * N);
        let y = vec![0.0; outs.len()];
        Self {
            fmu,
            ins,
            outs,
            u,
            y,
        }
    }
}

impl Step for FmuStep {
    fn restart(&mut self) {
        self.fmu.restart();
    }
    fn step(&mut self, k: usize, t: f64) {
        let m = self.ins.len();
        let inst = &mut self.fmu.inst;
        if m > 0 {
            inst.set_real(&self.ins, row(&self.u, m, k))
                .expect("fmi2SetReal");
        }
        inst.do_step(t, H, true).expect("fmi2DoStep");
        inst.get_real(&self.outs, &mut self.y).expect("fmi2GetReal");
        black_box(&self.y);
    }
}

/// (c) JointTrajectory: the reference at the time reached.
struct RustTrajectory {
    traj: Trajectory<2>,
    y: [f64; 6],
}

impl Step for RustTrajectory {
    fn restart(&mut self) {}
    fn step(&mut self, _: usize, t: f64) {
        let r = self.traj.eval(black_box(t + H));
        self.y = [r.q[0], r.q[1], r.dq[0], r.dq[1], r.ddq[0], r.ddq[1]];
        black_box(&self.y);
    }
}

/// (c) TwoLinkArm: one plant step with the recorded torque, then the FMU's outputs
/// (measured and true state, energy).
struct RustPlant {
    spec: LoopSpec,
    plant: Plant,
    tau: Vec<Vector2<f64>>,
    y: [f64; 9],
}

impl RustPlant {
    fn new(rec: &Recorded) -> Self {
        let spec = LoopSpec::paper_5_2(Law::Astsmc);
        Self {
            plant: Plant::new(spec.plant, 0.0).unwrap(),
            spec,
            tau: rec.rec.tau.iter().map(|t| Vector2::from(*t)).collect(),
            y: [0.0; 9],
        }
    }
}

impl Step for RustPlant {
    fn restart(&mut self) {
        self.plant = Plant::new(self.spec.plant, 0.0).unwrap();
    }
    fn step(&mut self, k: usize, t: f64) {
        let p = &mut self.plant;
        p.step(t, H, black_box(self.tau[k]), Vector2::zeros())
            .expect("plant step");
        let (q, dq, qt, dqt) = (p.q_measured(), p.dq_measured(), p.q_true(), p.dq_true());
        self.y = [
            q[0],
            q[1],
            dq[0],
            dq[1],
            qt[0],
            qt[1],
            dqt[0],
            dqt[1],
            p.energy(),
        ];
        black_box(&self.y);
    }
}

/// (c) SlidingModeController: the law's evaluation at t, the Euler step of its state, then
/// the FMU's outputs (torques, errors, surface, states). With `again` (c'), the outputs are
/// those of a second evaluation at t + h for the same inputs: what `fmi2GetReal` returns
/// after `fmi2DoStep` when no input was set in between, which the layer computes after
/// every step.
struct RustController {
    ctrl: Controller<2, TwoLinkArm>,
    inputs: Vec<Inputs<2>>,
    again: bool,
    y: [f64; 16],
}

impl RustController {
    fn new(law: Law, rec: &Recorded, again: bool) -> Self {
        let spec = LoopSpec::paper_5_2(law);
        let nominal = TwoLinkArm::new(spec.nominal, spec.nominal_form);
        Self {
            ctrl: Controller::new(spec.controller, nominal).unwrap(),
            inputs: (0..N).map(|k| rec.inputs(k)).collect(),
            again,
            y: [0.0; 16],
        }
    }
}

impl Step for RustController {
    fn restart(&mut self) {
        self.ctrl.reset();
    }
    fn step(&mut self, k: usize, _: f64) {
        let inp = black_box(&self.inputs[k]);
        inp.check_finite().expect("finite inputs");
        let mut o = self.ctrl.output(inp);
        self.ctrl.advance(&o, H).expect("advance");
        if self.again {
            o = self.ctrl.output(inp);
        }
        let x = self.ctrl.state();
        self.y = [
            o.tau[0],
            o.tau[1],
            o.tau_cmd[0],
            o.tau_cmd[1],
            o.e[0],
            o.e[1],
            o.s[0],
            o.s[1],
            x.l,
            x.delta[0],
            x.delta[1],
            x.chi[0],
            x.chi[1],
            x.b_hat[0],
            x.b_hat[1],
            x.b_hat[2],
        ];
        black_box(&self.y);
    }
}

// ----- (d) the closed loop -----------------------------------------------------------------------

/// Where an input of the loop comes from: (component, index in its output buffer).
#[derive(Clone, Copy)]
enum Src {
    Traj(usize),
    Plant(usize),
}

/// The three FMUs in the harness's Gauss–Seidel order (astsmc_harness/system.py): read the
/// trajectory's and the plant's Real outputs, set the controller's inputs, read the
/// controller's Real outputs, set the plant's torque, step all three.
struct FmuLoop {
    traj: Fmu,
    ctrl: Fmu,
    plant: Fmu,
    traj_outs: Vec<u32>,
    plant_outs: Vec<u32>,
    ctrl_ins: Vec<u32>,
    ctrl_outs: Vec<u32>,
    plant_tau: Vec<u32>,
    ctrl_src: Vec<Src>,
    /// Index of tau[i] in the controller's outputs.
    tau_idx: Vec<usize>,
    ty: Vec<f64>,
    py: Vec<f64>,
    cu: Vec<f64>,
    cy: Vec<f64>,
    pu: Vec<f64>,
    /// The torque applied at each step.
    tau: Vec<[f64; 2]>,
}

impl FmuLoop {
    fn new(imps: &[Fmi2Import; 3], law: Law) -> Self {
        let [jt, smc, arm] = imps;
        let (mt, mc, mp) = (
            model("JointTrajectory"),
            model("SlidingModeController"),
            model("TwoLinkArm"),
        );
        let law_vr = vr_of(mc, "controller");
        let law_value = sliding_mode_controller::CONTROLLER
            .value_of(law.name())
            .unwrap();
        let traj_outs = vrs(mt, Causality::Output);
        let plant_outs = vrs(mp, Causality::Output);
        let ctrl_ins = vrs(mc, Causality::Input);
        let ctrl_outs = vrs(mc, Causality::Output);
        let plant_tau = vec![vr_of(mp, "tau[1]"), vr_of(mp, "tau[2]")];
        let (tn, pn, cn) = (
            names(mt, &traj_outs),
            names(mp, &plant_outs),
            names(mc, &ctrl_outs),
        );
        let ctrl_src = names(mc, &ctrl_ins)
            .iter()
            .map(|n| {
                match (
                    tn.iter().position(|x| x == n),
                    pn.iter().position(|x| x == n),
                ) {
                    (Some(i), None) => Src::Traj(i),
                    (None, Some(i)) => Src::Plant(i),
                    _ => panic!("controller input {n} has no unique source"),
                }
            })
            .collect();
        let tau_idx = ["tau[1]", "tau[2]"]
            .iter()
            .map(|n| cn.iter().position(|x| x == n).unwrap())
            .collect();
        Self {
            traj: Fmu::new(jt, "Trajectory", vec![]),
            ctrl: Fmu::new(smc, "Controller", vec![(law_vr, law_value)]),
            plant: Fmu::new(arm, "Plant", vec![]),
            ty: vec![0.0; traj_outs.len()],
            py: vec![0.0; plant_outs.len()],
            cu: vec![0.0; ctrl_ins.len()],
            cy: vec![0.0; ctrl_outs.len()],
            pu: vec![0.0; 2],
            tau: Vec::with_capacity(N),
            traj_outs,
            plant_outs,
            ctrl_ins,
            ctrl_outs,
            plant_tau,
            ctrl_src,
            tau_idx,
        }
    }

    fn restart(&mut self) {
        self.traj.restart();
        self.ctrl.restart();
        self.plant.restart();
        self.tau.clear();
    }

    fn exchange(&mut self) {
        self.traj
            .inst
            .get_real(&self.traj_outs, &mut self.ty)
            .expect("get");
        self.plant
            .inst
            .get_real(&self.plant_outs, &mut self.py)
            .expect("get");
        for (u, s) in self.cu.iter_mut().zip(&self.ctrl_src) {
            *u = match *s {
                Src::Traj(i) => self.ty[i],
                Src::Plant(i) => self.py[i],
            };
        }
        self.ctrl
            .inst
            .set_real(&self.ctrl_ins, &self.cu)
            .expect("set");
        self.ctrl
            .inst
            .get_real(&self.ctrl_outs, &mut self.cy)
            .expect("get");
        self.pu[0] = self.cy[self.tau_idx[0]];
        self.pu[1] = self.cy[self.tau_idx[1]];
        self.plant
            .inst
            .set_real(&self.plant_tau, &self.pu)
            .expect("set");
    }

    /// The 20 s run from a fresh start.
    fn run(&mut self) {
        let mut t = 0.0;
        for _ in 0..N {
            self.exchange();
            self.tau.push([self.pu[0], self.pu[1]]);
            self.traj.inst.do_step(t, H, true).expect("step");
            self.ctrl.inst.do_step(t, H, true).expect("step");
            self.plant.inst.do_step(t, H, true).expect("step");
            t += H;
        }
        self.exchange();
        black_box(&self.cy);
    }
}

/// The plant's own calls in the FMU loop (set tau, step, get outputs), with the loop's
/// recorded torques: the plant's share of (d).
fn fmu_plant_replay(p: &mut Fmu, tau_vr: &[u32], outs: &[u32], tau: &[[f64; 2]], y: &mut [f64]) {
    let mut t = 0.0;
    for tk in tau {
        p.inst.set_real(tau_vr, tk).expect("set");
        p.inst.do_step(t, H, true).expect("step");
        p.inst.get_real(outs, y).expect("get");
        t += H;
    }
    black_box(y);
}

fn rust_plant_replay(spec: &LoopSpec, tau: &[[f64; 2]]) -> f64 {
    let mut p = Plant::new(spec.plant, 0.0).unwrap();
    let mut t = 0.0;
    for tk in tau {
        p.step(t, H, Vector2::from(*tk), Vector2::zeros()).unwrap();
        t += H;
    }
    p.q_true()[0]
}

fn rust_loop_no_record(spec: &LoopSpec) -> f64 {
    let mut lp = ClosedLoop::new(spec).unwrap();
    let mut acc = 0.0;
    for _ in 0..spec.steps {
        acc += lp.step().unwrap().tau[0];
    }
    acc
}

// ----- measuring -----------------------------------------------------------------------------

/// Times every case in `rounds` interleaved rounds; returns ns per step, per case per round.
/// The cases of each set in `lockstep` run batches of the same length, so that they replay
/// the same stretch of the run in every round (the cost of a step depends on where in the
/// run it is: branches of the laws, sizes of the arguments of the sines).
fn measure(
    cases: &mut [(String, Box<dyn Case>)],
    rounds: usize,
    lockstep: &[Vec<usize>],
) -> Vec<Vec<f64>> {
    let mut batches: Vec<usize> = cases
        .iter_mut()
        .map(|(_, c)| {
            c.restart();
            c.run(1000); // warm-up
            c.restart();
            let per = time_ns(|| c.run(2000)) / 2000.0;
            ((BATCH_NS / per) as usize).clamp(200, N)
        })
        .collect();
    for set in lockstep {
        let n = set.iter().map(|&i| batches[i]).min().unwrap_or(N);
        for &i in set {
            batches[i] = n;
        }
    }
    let mut ns = vec![Vec::with_capacity(rounds); cases.len()];
    for _ in 0..rounds {
        for (i, (_, c)) in cases.iter_mut().enumerate() {
            let n = batches[i];
            if c.left() < n {
                c.restart();
            }
            ns[i].push(time_ns(|| c.run(n)) / n as f64);
        }
    }
    ns
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let n = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    format!("{cpu}, {n} CPUs available, load average {load}")
}

// ----- main ----------------------------------------------------------------------------------------

fn main() {
    let opt = options();
    println!("fmu_step: {}", machine());
    let mut json = String::from("{\n");
    let _ = writeln!(json, "  \"machine\": \"{}\",", machine().replace('"', "'"));
    let s = setup();
    if opt.steps {
        step_group(&opt, &s, &mut json);
    }
    if opt.fmi3 {
        fmi3_group(&opt, &s, &mut json);
    }
    if opt.loops {
        loop_group(&opt, &s, &mut json);
    }
    if let Some(path) = opt.json {
        let _ = writeln!(json, "  \"rounds\": {}", opt.rounds);
        json.push_str("}\n");
        std::fs::write(&path, json).expect("write the JSON");
        println!("\nwrote {}", path.display());
    }
}

// ----- what the groups share -------------------------------------------------------------

/// The pure-Rust closed loop of 5.2 recorded per law, the Feedthrough FMU packaged for this
/// run (its folder `tmp` is removed on drop) and the three shipped FMUs.
struct Setup {
    recorded: Vec<(Law, Recorded)>,
    ft: Fmi2Import,
    tmp: TempDir,
    imps: [Fmi2Import; 3],
}

fn setup() -> Setup {
    let imps: [Fmi2Import; 3] =
        ["JointTrajectory", "SlidingModeController", "TwoLinkArm"].map(import);
    let (tmp, ft_path) = feedthrough_fmu(&imps[0], "JointTrajectory");
    let ft: Fmi2Import = astsmc_testkit::dist::import_path(&ft_path);
    let recorded: Vec<(Law, Recorded)> = Law::ALL.iter().map(|&l| (l, Recorded::new(l))).collect();
    Setup {
        recorded,
        ft,
        tmp,
        imps,
    }
}

/// The named cases of a group, in the order they are measured and printed.
type Cases = Vec<(String, Box<dyn Case>)>;

// ----- (a), (b), (c): one communication step ---------------------------------------------

/// One FMU's row: its label and the indices of its (a), (b), (c) and (c') (if any) cases.
type Row = (String, usize, usize, usize, Option<usize>);

/// The cases of the step group and its rows, built in measuring order.
struct StepCases<'a> {
    s: &'a Setup,
    cases: Cases,
    rows: Vec<Row>,
}

impl StepCases<'_> {
    fn push(&mut self, name: String, case: Box<dyn Case>) -> usize {
        self.cases.push((name, case));
        self.cases.len() - 1
    }

    /// (b): Feedthrough with the numbers of inputs set and outputs read of an FMU; its 10
    /// outputs are read cyclically when more are asked for.
    fn floor(&mut self, label: &str, nin: usize, nout: usize, u: Vec<f64>) -> usize {
        let mf = model("Feedthrough");
        let ft_ins = vrs(mf, Causality::Input);
        let ft_outs = vrs(mf, Causality::Output);
        let outs = (0..nout).map(|i| ft_outs[i % ft_outs.len()]).collect();
        let c = FmuStep::new(
            Fmu::new(&self.s.ft, label, vec![]),
            ft_ins[..nin].to_vec(),
            outs,
            u,
        );
        self.push(format!("(b) Feedthrough {nin} in / {nout} out"), replay(c))
    }

    fn trajectory(&mut self) {
        let jt_outs = vrs(model("JointTrajectory"), Causality::Output);
        let fmu = Fmu::new(&self.s.imps[0], "JointTrajectory", vec![]);
        let a = self.push(
            "(a) JointTrajectory".into(),
            replay(FmuStep::new(fmu, vec![], jt_outs.clone(), vec![])),
        );
        let b = self.floor("ft-jt", 0, jt_outs.len(), vec![]);
        let c = self.push(
            "(c) Trajectory::eval".into(),
            replay(RustTrajectory {
                traj: Trajectory::paper_5_2(),
                y: [0.0; 6],
            }),
        );
        self.rows.push(("JointTrajectory".into(), a, b, c, None));
    }

    fn arm(&mut self) {
        let mp = model("TwoLinkArm");
        let rec0 = &self.s.recorded[0].1;
        let arm_ins = vrs(mp, Causality::Input);
        let arm_outs = vrs(mp, Causality::Output);
        let arm_u = rec0.table(&names(mp, &arm_ins));
        let fmu = Fmu::new(&self.s.imps[2], "TwoLinkArm", vec![]);
        let a = self.push(
            "(a) TwoLinkArm".into(),
            replay(FmuStep::new(
                fmu,
                arm_ins.clone(),
                arm_outs.clone(),
                arm_u.clone(),
            )),
        );
        let b = self.floor("ft-arm", arm_ins.len(), arm_outs.len(), arm_u.clone());
        let c = self.push(
            "(c) Plant::step + outputs".into(),
            replay(RustPlant::new(rec0)),
        );
        self.rows
            .push(("TwoLinkArm (rk4, 10 x 0.1 ms)".into(), a, b, c, None));
    }

    fn controller(&mut self) {
        let s = self.s;
        let mc = model("SlidingModeController");
        let smc_ins = vrs(mc, Causality::Input);
        let smc_outs = vrs(mc, Causality::Output);
        let smc_u = s.recorded[0].1.table(&names(mc, &smc_ins));
        let b_smc = self.floor("ft-smc", smc_ins.len(), smc_outs.len(), smc_u);
        let law_vr = vr_of(mc, "controller");
        for (law, rec) in &s.recorded {
            let value = sliding_mode_controller::CONTROLLER
                .value_of(law.name())
                .unwrap();
            let u = rec.table(&names(mc, &smc_ins));
            let fmu = Fmu::new(&s.imps[1], law.name(), vec![(law_vr, value)]);
            let a = self.push(
                format!("(a) SlidingModeController {}", law.name()),
                replay(FmuStep::new(fmu, smc_ins.clone(), smc_outs.clone(), u)),
            );
            let c = self.push(
                format!("(c) Controller {} output+advance", law.name()),
                replay(RustController::new(*law, rec, false)),
            );
            let c2 = self.push(
                format!("(c') Controller {} + output at t+h", law.name()),
                replay(RustController::new(*law, rec, true)),
            );
            self.rows.push((
                format!("SlidingModeController {}", law.name()),
                a,
                b_smc,
                c,
                Some(c2),
            ));
        }
    }
}

/// (a) one step of each FMU, (b) the same calls on Feedthrough, (c) the pure-Rust update.
fn step_group(opt: &Options, s: &Setup, json: &mut String) {
    let mut b = StepCases {
        s,
        cases: Vec::new(),
        rows: Vec::new(),
    };
    b.trajectory();
    b.arm();
    b.controller();
    let StepCases {
        mut cases, rows, ..
    } = b;
    if let Some(want) = &opt.profile {
        profile(&mut cases, want, &s.tmp);
    }
    // (a), (c) and (c') of an FMU replay the same steps; Feedthrough does not care.
    let lockstep: Vec<Vec<usize>> = rows
        .iter()
        .map(|(_, a, _, c, c2)| [Some(*a), Some(*c), *c2].into_iter().flatten().collect())
        .collect();
    let ns = measure(&mut cases, opt.rounds, &lockstep);
    println!(
        "\none communication step (h = 1 ms), ns, median [min] of {} interleaved rounds:",
        opt.rounds
    );
    for (i, (name, _)) in cases.iter().enumerate() {
        println!(
            "  {name:<46} {:>9.1}  [{:>8.1}]",
            median(&ns[i]),
            min(&ns[i])
        );
    }
    let rows = print_step_ratios(&rows, &ns, opt.rounds);
    json.push_str("  \"step\": [\n");
    json.push_str(&rows.join(",\n"));
    json.push('\n');
    json.push_str("  ],\n");
}

/// Runs the case whose name contains `want` for about 5 s, then exits, leaving the extracted
/// binaries for `perf report`.
fn profile(cases: &mut Cases, want: &str, tmp: &TempDir) -> ! {
    let (name, c) = cases
        .iter_mut()
        .find(|(n, _)| n.contains(want))
        .expect("no case of that name");
    println!("profiling {name} for 5 s");
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < 5.0 {
        c.restart();
        c.run(N);
    }
    // Without destructors, so the extracted binaries stay for `perf report`.
    println!(
        "left for perf report (delete afterwards): {} and the fmi-rs* folders of this \
         run in {}",
        tmp.0.display(),
        std::env::temp_dir().display()
    );
    std::process::exit(0);
}

/// Prints the layer cost of each row against its floor; the rows of the JSON.
fn print_step_ratios(rows: &[Row], ns: &[Vec<f64>], rounds: usize) -> Vec<String> {
    println!(
        "\nlayer cost = (a) - (c); goal: layer cost <= 1.5 x (b) (the same calls on Feedthrough);"
    );
    println!(
        "ratios: median over rounds of the per-round ratio [interquartile range]; (c') for the\n\
         controller: (c) plus the evaluation at t+h that the get after the step returns"
    );
    println!(
        "  {:<36} {:>8} {:>8} {:>8} {:>8} {:>7} {:>18} {:>5}",
        "FMU", "(a) ns", "(b) ns", "(c) ns", "(a)-(c)", "(a)/(c)", "((a)-(c))/(b)", "goal"
    );
    let per_round = |f: &dyn Fn(usize) -> f64| (0..rounds).map(f).collect::<Vec<f64>>();
    let mut json_rows = Vec::new();
    for (label, a, b, c, c2) in rows {
        let (a, b) = (&ns[*a], &ns[*b]);
        for (tag, c) in std::iter::once(("", *c)).chain(c2.map(|i| ("'", i))) {
            let c = &ns[c];
            let layer = median(&per_round(&|r| a[r] - c[r]));
            let ratio = per_round(&|r| (a[r] - c[r]) / b[r]);
            let (q1, mr, q3) = (
                quantile(&ratio, 0.25),
                median(&ratio),
                quantile(&ratio, 0.75),
            );
            let met = mr <= 1.5;
            let name = if tag.is_empty() {
                label.clone()
            } else {
                format!("  vs (c'): {label}")
            };
            println!(
                "  {name:<36} {:>8.1} {:>8.1} {:>8.1} {layer:>8.1} {:>7.2} {mr:>6.2} [{q1:>4.2}-{q3:>4.2}] {:>5}",
                median(a),
                median(b),
                median(c),
                median(a) / median(c),
                if met { "met" } else { "NOT" }
            );
            json_rows.push(format!(
                "    {{\"fmu\": \"{label}\", \"versus\": \"(c{tag})\", \"a_ns\": {:.2}, \"b_ns\": {:.2}, \"c_ns\": {:.2}, \"layer_ns\": {layer:.2}, \"layer_over_floor\": {mr:.4}, \"layer_over_floor_q1\": {q1:.4}, \"layer_over_floor_q3\": {q3:.4}, \"goal_met\": {met}}}",
                median(a),
                median(b),
                median(c)
            ));
        }
    }
    json_rows
}

// ----- (e): the FMI 3 face next to the FMI 2 one -----------------------------------------

/// (e): one controller step per law and the Feedthrough floor, through both faces.
fn fmi3_group(opt: &Options, s: &Setup, json: &mut String) {
    let (mut cases, mut pairs) = fmi3_controller_cases(s);
    let mf = model("Feedthrough");
    // The floor through both faces: Feedthrough's 10 inputs set, its 10 outputs read.
    let ft_u: Vec<f64> = (0..N * 10).map(|i| (i % 97) as f64 * 1e-3).collect();
    cases.push((
        "(b) Feedthrough 10/10 FMI 2".into(),
        replay(FmuStep::new(
            Fmu::new(&s.ft, "ft2", vec![]),
            vrs(mf, Causality::Input),
            vrs(mf, Causality::Output),
            ft_u.clone(),
        )),
    ));
    let ft_so = astsmc_testkit::dist::shared_lib(&s.ft, "Feedthrough");
    let ft3: Fmi3Import = astsmc_testkit::dist3::import3_path(&feedthrough_fmu3(&s.tmp, &ft_so));
    let (fi, _) = float64s3(mf, Causality::Input);
    let (fo, fo_n) = float64s3(mf, Causality::Output);
    cases.push((
        "(b) Feedthrough 10/10 FMI 3".into(),
        replay(Fmu3Step::new(ft3, vec![], fi, fo, fo_n, ft_u)),
    ));
    pairs.push(("Feedthrough floor".into(), cases.len() - 2, cases.len() - 1));
    let lockstep: Vec<Vec<usize>> = pairs.iter().map(|(_, a, b)| vec![*a, *b]).collect();
    let ns = measure(&mut cases, opt.rounds, &lockstep);
    print_fmi3_ratios(&pairs, &ns, opt.rounds, json);
}

/// The controller's step per law through FMI 2 and FMI 3, and the index pairs to compare.
fn fmi3_controller_cases(s: &Setup) -> (Cases, Vec<(String, usize, usize)>) {
    let mc = model("SlidingModeController");
    let mut cases: Cases = Vec::new();
    let smc_ins = vrs(mc, Causality::Input);
    let smc_outs = vrs(mc, Causality::Output);
    let (ins3, n_in3) = float64s3(mc, Causality::Input);
    let (outs3, n_out3) = float64s3(mc, Causality::Output);
    assert_eq!(
        (n_in3, n_out3),
        (smc_ins.len(), smc_outs.len()),
        "the same values through both faces"
    );
    let law2 = vr_of(mc, "controller");
    let law3 = astsmc_testkit::vr3_of(mc, "controller");
    let mut pairs = Vec::new();
    for (law, rec) in &s.recorded {
        let value = sliding_mode_controller::CONTROLLER
            .value_of(law.name())
            .unwrap();
        // The FMI 2 names of the inputs are in the order of the FMI 3 arrays' values.
        let u = rec.table(&names(mc, &smc_ins));
        cases.push((
            format!("(a) SlidingModeController {} FMI 2", law.name()),
            replay(FmuStep::new(
                Fmu::new(&s.imps[1], law.name(), vec![(law2, value)]),
                smc_ins.clone(),
                smc_outs.clone(),
                u.clone(),
            )),
        ));
        cases.push((
            format!("(e) SlidingModeController {} FMI 3", law.name()),
            replay(Fmu3Step::new(
                astsmc_testkit::import3("SlidingModeController"),
                vec![(law3, i64::from(value))],
                ins3.clone(),
                outs3.clone(),
                n_out3,
                u,
            )),
        ));
        pairs.push((law.name().to_string(), cases.len() - 2, cases.len() - 1));
    }
    (cases, pairs)
}

/// Prints FMI 3 / FMI 2 per pair, and writes them to the JSON.
fn print_fmi3_ratios(
    pairs: &[(String, usize, usize)],
    ns: &[Vec<f64>],
    rounds: usize,
    json: &mut String,
) {
    println!(
        "\n(e) FMI 3 next to FMI 2: one step (h = 1 ms), ns, median of {} interleaved rounds; ratio: median of the per-round FMI 3 / FMI 2 [interquartile range]; goal <= 1",
        rounds
    );
    println!(
        "  {:<36} {:>10} {:>10} {:>18}",
        "", "FMI 2 ns", "FMI 3 ns", "FMI 3 / FMI 2"
    );
    json.push_str("  \"fmi3\": [\n");
    let mut rows = Vec::new();
    for (label, a, b) in pairs {
        let r: Vec<f64> = (0..rounds).map(|k| ns[*b][k] / ns[*a][k]).collect();
        let (q1, mr, q3) = (quantile(&r, 0.25), median(&r), quantile(&r, 0.75));
        println!(
            "  {label:<36} {:>10.1} {:>10.1} {mr:>8.3} [{q1:.3}-{q3:.3}] {}",
            median(&ns[*a]),
            median(&ns[*b]),
            if mr <= 1.0 { "met" } else { "NOT" }
        );
        rows.push(format!(
            "    {{\"case\": \"{label}\", \"fmi2_ns\": {:.2}, \"fmi3_ns\": {:.2}, \"fmi3_over_fmi2\": {mr:.4}, \"q1\": {q1:.4}, \"q3\": {q3:.4}}}",
            median(&ns[*a]),
            median(&ns[*b])
        ));
    }
    json.push_str(&rows.join(",\n"));
    json.push_str("\n  ],\n");
}

// ----- (d): the closed loop --------------------------------------------------------------

/// (d): the 20 s closed loop of 5.2 with the three FMUs per law, against the Rust loop.
fn loop_group(opt: &Options, s: &Setup, json: &mut String) {
    println!(
        "\n(d) 20 s closed loop of 5.2 at 1 ms ({N} steps), ms per run, median [min] of {} rounds:",
        opt.loop_rounds
    );
    println!(
        "  {:<10} {:>10} {:>10} {:>10} {:>8} {:>12} {:>12} {:>11} {:>11}",
        "law",
        "3 FMUs",
        "Rust run()",
        "Rust bare",
        "FMU/run",
        "FMU plant",
        "Rust plant",
        "plant/FMU",
        "plant/Rust"
    );
    json.push_str("  \"loop\": [\n");
    for (li, (law, rec)) in s.recorded.iter().enumerate() {
        let last = li + 1 == s.recorded.len();
        loop_law(opt.loop_rounds, s, (*law, rec), last, json);
    }
    json.push_str("  ],\n");
    println!(
        "  (3 FMUs: the harness's Gauss-Seidel calls through the C API; Rust run(): closed_loop::run,\n   \
         recording every signal; Rust bare: ClosedLoop::step only; plant columns: the plant's\n   \
         calls (FMU) or Plant::step (Rust) alone with the loop's torques, and their share)"
    );
}

/// Run times of one law's loop, ms per run over `rounds`: the three FMUs, `run()`, the bare
/// Rust loop, the FMU plant alone and the Rust plant alone.
struct LoopTimes {
    fmu: Vec<f64>,
    run: Vec<f64>,
    bare: Vec<f64>,
    fp: Vec<f64>,
    rp: Vec<f64>,
}

/// One row of (d): times one law's loop, prints it, writes it to the JSON (`last`: no comma).
fn loop_law(rounds: usize, s: &Setup, (law, rec): (Law, &Recorded), last: bool, json: &mut String) {
    let spec = LoopSpec::paper_5_2(law);
    let mut lp = FmuLoop::new(&s.imps, law);
    lp.run();
    let identical = lp.tau == rec.rec.tau[..N];
    let t = time_loop(rounds, &spec, &mut lp, &s.imps[2]);
    let r = rounds;
    let fmu_over_run = median(&(0..r).map(|i| t.fmu[i] / t.run[i]).collect::<Vec<_>>());
    let share_fmu = median(&(0..r).map(|i| t.fp[i] / t.fmu[i]).collect::<Vec<_>>());
    let share_rust = median(&(0..r).map(|i| t.rp[i] / t.bare[i]).collect::<Vec<_>>());
    println!(
        "  {:<10} {:>6.2} [{:>5.2}] {:>6.2} [{:>5.2}] {:>6.2} [{:>5.2}] {:>7.2}x {:>12.2} {:>12.2} {:>10.0}% {:>10.0}%{}",
        law.name(),
        median(&t.fmu),
        min(&t.fmu),
        median(&t.run),
        min(&t.run),
        median(&t.bare),
        min(&t.bare),
        fmu_over_run,
        median(&t.fp),
        median(&t.rp),
        100.0 * share_fmu,
        100.0 * share_rust,
        if identical {
            ""
        } else {
            "  (torques differ from the Rust loop!)"
        }
    );
    let _ = writeln!(
        json,
        "    {{\"law\": \"{}\", \"fmu_loop_ms\": {:.4}, \"rust_run_ms\": {:.4}, \"rust_bare_ms\": {:.4}, \"fmu_over_rust_run\": {fmu_over_run:.4}, \"fmu_plant_ms\": {:.4}, \"rust_plant_ms\": {:.4}, \"plant_share_fmu\": {share_fmu:.4}, \"plant_share_rust\": {share_rust:.4}, \"bit_identical\": {identical}}}{}",
        law.name(),
        median(&t.fmu),
        median(&t.run),
        median(&t.bare),
        median(&t.fp),
        median(&t.rp),
        if last { "" } else { "," }
    );
}

/// Times `rounds` rounds of the FMU loop `lp` (already run once: its torques drive the plant
/// replays), `run()`, the bare Rust loop and both plants alone.
fn time_loop(rounds: usize, spec: &LoopSpec, lp: &mut FmuLoop, plant: &Fmi2Import) -> LoopTimes {
    let tau_rec = lp.tau.clone();
    let mut plant_only = Fmu::new(plant, "PlantOnly", vec![]);
    let tau_vr = lp.plant_tau.clone();
    let outs = lp.plant_outs.clone();
    let mut y = vec![0.0; outs.len()];
    let mut t = LoopTimes {
        fmu: vec![],
        run: vec![],
        bare: vec![],
        fp: vec![],
        rp: vec![],
    };
    for _ in 0..rounds {
        lp.restart();
        t.fmu.push(time_ns(|| lp.run()) / 1e6);
        t.run.push(
            time_ns(|| {
                black_box(closed_loop::run(black_box(spec)).unwrap());
            }) / 1e6,
        );
        t.bare.push(
            time_ns(|| {
                black_box(rust_loop_no_record(black_box(spec)));
            }) / 1e6,
        );
        plant_only.restart();
        t.fp.push(
            time_ns(|| fmu_plant_replay(&mut plant_only, &tau_vr, &outs, &tau_rec, &mut y)) / 1e6,
        );
        t.rp.push(
            time_ns(|| {
                black_box(rust_plant_replay(spec, black_box(&tau_rec)));
            }) / 1e6,
        );
    }
    t
}
