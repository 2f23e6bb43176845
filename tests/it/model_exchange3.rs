//! The plants' FMI 3 Model Exchange face through the C API (in-process, [`Api3::in_process`],
//! so the counting allocator sees every allocation), as [`super::model_exchange`] checks FMI
//! 2's: `fmi3GetDirectionalDerivative` and `fmi3GetAdjointDerivative` are the Rust functions
//! bit for bit and central differences of `fmi3GetContinuousStateDerivatives`, the adjoint is
//! the transpose of the directional derivatives; a Co-Simulation instance gives the same
//! derivatives; bad input is refused with a logged reason and the instance is usable after
//! `fmi3Reset`; the calls an integrator makes allocate nothing.

use std::sync::LazyLock;

use astsmc_fmu::dynamics::rigid_body::DerivativesWorkspace;
use astsmc_fmu::dynamics::{TwoLinkArm, TwoLinkForm, TwoLinkParams};
use astsmc_fmu::fmi::model::VarDecl;
use astsmc_fmu::fmi::v3::variables::Layout3;
use astsmc_fmu::plant::PlantParams;
use astsmc_fmu::plant::robot::{COULOMB_VELOCITY_DEFAULT, plant_chain, plant_defaults};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::dist3::Api3;
use astsmc_testkit::inst3::{ERROR, Inst3, OK};
use astsmc_testkit::{allocations_in, model, robot_model};
use nalgebra::{SVector, Vector2};

static API: LazyLock<Api3> = LazyLock::new(Api3::in_process);

type Inst = Inst3<'static>;

/// The FMI 3 value references of a plant of `n` joints (each an array of `n`).
#[derive(Clone, Copy, Debug)]
struct Refs {
    n: usize,
    q: u32,
    dq: u32,
    der_q: u32,
    der_dq: u32,
    tau: u32,
    tau_ext: u32,
    m_or_mass: u32,
    energy: Option<u32>,
    int32: Option<u32>,
}

impl Refs {
    fn of(decls: &'static [VarDecl]) -> Self {
        let l = Layout3::new(decls).unwrap();
        let vr = |name: &str| l.variables.iter().find(|v| v.name() == name).map(|v| v.vr);
        let q = l.variables.iter().find(|v| v.name() == "q").unwrap();
        let parameter = l
            .variables
            .iter()
            .find(|v| {
                v.decl.causality == astsmc_fmu::fmi::model::Causality::Parameter
                    && v.decl.ty == astsmc_fmu::fmi::model::VarType::Real
            })
            .unwrap();
        let int32 = l
            .variables
            .iter()
            .find(|v| v.decl.ty == astsmc_fmu::fmi::model::VarType::Integer)
            .map(|v| v.vr);
        Refs {
            n: q.count,
            q: q.vr,
            dq: vr("dq").unwrap(),
            der_q: vr("der(q)").unwrap(),
            der_dq: vr("der(dq)").unwrap(),
            tau: vr("tau").unwrap(),
            tau_ext: vr("tau_ext").unwrap(),
            m_or_mass: parameter.vr,
            energy: vr("energy"),
            int32,
        }
    }
    fn unknowns(&self) -> [u32; 2] {
        [self.der_q, self.der_dq]
    }
    fn knowns(&self) -> [u32; 4] {
        [self.q, self.dq, self.tau, self.tau_ext]
    }
}

/// A Model Exchange instance (resources at `resources`), initialized, after the event
/// iteration, in Continuous-Time Mode.
fn continuous(token: &str, resources: &str) -> Inst {
    let mut i = Inst::new_me(&API, token, "me3", resources)
        .unwrap_or_else(|s| panic!("fmi3InstantiateModelExchange failed: {:?}", s.records()));
    to_continuous_time(&mut i);
    i
}

fn to_continuous_time(i: &mut Inst) {
    assert_eq!(i.enter_init(0.0, None), OK, "{}", i.last_message());
    assert_eq!(i.exit_init(), OK, "{}", i.last_message());
    let (s, changed) = i.update();
    assert_eq!(s, OK);
    assert!(!changed, "an event changes nothing");
    assert_eq!(i.enter_continuous_time_mode(), OK, "{}", i.last_message());
}

/// The Jacobian of (der(q), der(dq)) by (q, dq, tau, tau_ext), both ways: the columns
/// `J e_j` by fmi3GetDirectionalDerivative and the rows `Jᵀ e_r` by fmi3GetAdjointDerivative.
fn jacobians(i: &mut Inst, r: &Refs) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (nx, nk) = (2 * r.n, 4 * r.n);
    let cols = (0..nk)
        .map(|j| {
            let mut seed = vec![0.0; nk];
            seed[j] = 1.0;
            let mut col = vec![f64::NAN; nx];
            let s = i.directional(&r.unknowns(), &r.knowns(), &seed, &mut col);
            assert_eq!(s, OK, "{}", i.last_message());
            col
        })
        .collect();
    let rows = (0..nx)
        .map(|k| {
            let mut seed = vec![0.0; nx];
            seed[k] = 1.0;
            let mut row = vec![f64::NAN; nk];
            let s = i.adjoint(&r.unknowns(), &r.knowns(), &seed, &mut row);
            assert_eq!(s, OK, "{}", i.last_message());
            row
        })
        .collect();
    (cols, rows)
}

/// Sets the state and inputs (tau, tau_ext: `u`, 2n values).
fn set_point(i: &mut Inst, r: &Refs, x: &[f64], u: &[f64]) {
    assert_eq!(i.set_states(x), OK, "{}", i.last_message());
    assert_eq!(
        i.set_f64(&[r.tau, r.tau_ext], u),
        OK,
        "{}",
        i.last_message()
    );
}

/// A state and torques of a plant of `n` joints (inside the joint ranges: no stop acts).
fn point(n: usize, q0: &[f64], k: f64) -> (Vec<f64>, Vec<f64>) {
    let mut x: Vec<f64> = (0..n)
        .map(|j| q0[j] + 0.2 * (1.3 * k + j as f64).sin())
        .collect();
    x.extend((0..n).map(|j| 0.7 * (0.9 * k + 2.0 * j as f64).cos()));
    let u: Vec<f64> = (0..n).map(|j| 3.0 * (k + 0.5 * j as f64).sin()).collect();
    (x, u)
}

/// The adjoint rows are the directional columns transposed, bit for bit; central differences
/// of fmi3GetContinuousStateDerivatives agree with the columns to what differencing allows
/// (step 1e-6, as for FMI 2).
fn assert_transpose_and_differences(
    i: &mut Inst,
    r: &Refs,
    x: &[f64],
    u: &[f64],
    cols: &[Vec<f64>],
    rows: &[Vec<f64>],
) {
    for (j, col) in cols.iter().enumerate() {
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(row[j].to_bits(), col[k].to_bits(), "adjoint ({k}, {j})");
        }
    }
    let nx = x.len();
    let eps = 1e-6;
    let deriv = |i: &mut Inst, x: &[f64], u: &[f64]| {
        set_point(i, r, x, u);
        let mut dx = vec![0.0; nx];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        dx
    };
    let scale = cols.iter().flatten().fold(1.0f64, |a, b| a.max(b.abs()));
    for (j, col) in cols.iter().enumerate() {
        let (mut xp, mut xm, mut up, mut um) = (x.to_vec(), x.to_vec(), u.to_vec(), u.to_vec());
        if j < nx {
            xp[j] += eps;
            xm[j] -= eps;
        } else {
            up[j - nx] += eps;
            um[j - nx] -= eps;
        }
        let (dp, dm) = (deriv(i, &xp, &up), deriv(i, &xm, &um));
        for row in 0..nx {
            let fd = (dp[row] - dm[row]) / (2.0 * eps);
            assert!(
                (fd - col[row]).abs() <= 1e-6 * scale,
                "column {j}, row {row}: exact {} vs difference {fd}",
                col[row]
            );
        }
    }
    deriv(i, x, u);
}

#[test]
fn the_two_link_jacobians_are_the_closed_form_and_differences_of_the_derivatives() {
    let m = model("TwoLinkArm");
    let r = Refs::of(m.declarations);
    let mut i = continuous(m.guid(), "");
    assert_eq!(i.n_states(), (OK, 4));
    assert_eq!(i.n_event_indicators(), (OK, 0));
    let mut nominals = [0.0; 4];
    assert_eq!(i.get_nominals(&mut nominals), OK);
    assert_eq!(nominals, [1.0; 4]);
    let arm = TwoLinkArm::new(TwoLinkParams::paper_true(), TwoLinkForm::Consistent);
    let dist = PlantParams::DEFAULT.disturbance;
    for k in 0..10 {
        let t = 0.37 * k as f64;
        let (x, tau) = point(2, &[0.7, -0.1], k as f64);
        let u = [tau.clone(), vec![0.5, -0.25]].concat();
        assert_eq!(i.set_time(t), OK);
        set_point(&mut i, &r, &x, &u);
        let (cols, rows) = jacobians(&mut i, &r);
        // The Rust function at the same point, bit for bit.
        let q = Vector2::new(x[0], x[1]);
        let dq = Vector2::new(x[2], x[3]);
        let applied = Vector2::new(u[0], u[1]) + Vector2::new(u[2], u[3]) + dist.torque(t);
        let d = arm.acceleration_derivatives(&q, &dq, &applied).unwrap();
        let mut dx = [0.0; 4];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        assert_eq!(dx, [x[2], x[3], d.ddq[0], d.ddq[1]]);
        // The derivative variables read the same values.
        assert_eq!(i.get_f64(&[r.der_q, r.der_dq], 4), (OK, dx.to_vec()));
        for j in 0..2 {
            for row in 0..2 {
                assert_eq!(cols[j][2 + row], d.ddq_dq[(row, j)], "d ddq{row}/dq{j}");
                assert_eq!(cols[2 + j][2 + row], d.ddq_ddq[(row, j)]);
                assert_eq!(cols[4 + j][2 + row], d.minv[(row, j)], "d ddq{row}/dtau{j}");
                assert_eq!(cols[6 + j][2 + row], d.minv[(row, j)]);
                assert_eq!(cols[j][row], 0.0);
                assert_eq!(cols[2 + j][row], if row == j { 1.0 } else { 0.0 });
            }
        }
        assert_transpose_and_differences(&mut i, &r, &x, &u, &cols, &rows);
    }
}

fn robot_check<const N: usize>(robot: &str, builtin: Builtin) {
    let (m, dir) = robot_model(robot, "robot-arm", "RobotArm");
    let r = Refs::of(m.declarations);
    assert_eq!(r.n, N);
    let resources = format!("{}/", dir.path().display());
    let mut i = continuous(&m.guid(), &resources);
    let desc = builtin.description().unwrap();
    let (armature, viscous, coulomb) = plant_defaults::<N>(&desc).unwrap();
    let chain = plant_chain(&desc, &armature, &viscous, &coulomb, 0.0, [0.0; 3]).unwrap();
    let mut ws = DerivativesWorkspace::<N>::default();
    let mut x0 = vec![0.0; 2 * N];
    assert_eq!(i.get_states(&mut x0), OK);
    for k in 0..4 {
        let (x, tau) = point(N, &x0[..N], k as f64);
        let u = [tau.clone(), vec![0.0; N]].concat();
        assert_eq!(i.set_time(0.1 * k as f64), OK);
        set_point(&mut i, &r, &x, &u);
        let (cols, rows) = jacobians(&mut i, &r);
        let q = SVector::<f64, N>::from_fn(|j, _| x[j]);
        let dq = SVector::<f64, N>::from_fn(|j, _| x[N + j]);
        let t = SVector::<f64, N>::from_fn(|j, _| tau[j]);
        let d = chain.aba_derivatives(&mut ws, &q, &dq, &t, COULOMB_VELOCITY_DEFAULT);
        let mut dx = vec![0.0; 2 * N];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        for row in 0..N {
            assert_eq!(dx[N + row], d.ddq[row], "{robot}: ddq[{row}]");
            for j in 0..N {
                assert_eq!(cols[j][N + row], d.ddq_dq[(row, j)], "{robot}");
                assert_eq!(cols[N + j][N + row], d.ddq_ddq[(row, j)], "{robot}");
                assert_eq!(cols[2 * N + j][N + row], d.minv[(row, j)], "{robot}");
                assert_eq!(cols[3 * N + j][N + row], d.minv[(row, j)], "{robot}");
            }
        }
        assert_transpose_and_differences(&mut i, &r, &x, &u, &cols, &rows);
    }
    // A Co-Simulation instance of the plant gives the same derivatives at the same point.
    let mut cs = Inst::new_at(&API, &m.guid(), "cs3", &resources).unwrap();
    assert_eq!(cs.enter_init(0.0, None), OK);
    assert_eq!(cs.exit_init(), OK);
    let mut me = continuous(&m.guid(), &resources);
    let (cols_me, rows_me) = jacobians(&mut me, &r);
    let (cols_cs, rows_cs) = jacobians(&mut cs, &r);
    assert_eq!((cols_me, rows_me), (cols_cs, rows_cs), "{robot}: CS vs ME");
}

#[test]
fn each_robots_jacobians_are_the_rust_derivatives_and_differences_of_the_derivatives() {
    robot_check::<6>("puma560", Builtin::Puma560);
    robot_check::<7>("panda", Builtin::Panda);
    robot_check::<6>("ur5", Builtin::Ur5);
}

/// Each bad call returns fmi3Error with a reason naming the problem; fmi3Reset and a new
/// initialization make the instance usable.
#[test]
fn bad_input_is_refused_with_a_reason_and_the_instance_recovers_after_reset() {
    let m = model("TwoLinkArm");
    let r = Refs::of(m.declarations);
    let energy = r.energy.unwrap();
    let int32 = r.int32.unwrap();
    type Bad = (
        &'static str,
        fn(&mut Inst, &Refs, u32, u32) -> fmi_sys::fmi3::fmi3Status,
        Vec<String>,
    );
    let cases: Vec<Bad> = vec![
        (
            "wrong nx to fmi3GetContinuousStateDerivatives",
            |i, _, _, _| i.get_derivatives(&mut [0.0; 3]),
            vec!["nContinuousStates = 3".into(), "4 continuous states".into()],
        ),
        (
            "wrong nx to fmi3SetContinuousStates",
            |i, _, _, _| i.set_states(&[0.0; 5]),
            vec!["nContinuousStates = 5".into(), "4 continuous states".into()],
        ),
        (
            "NaN state",
            |i, _, _, _| i.set_states(&[0.1, f64::NAN, 0.0, 0.0]),
            vec!["x[1]".into(), "q[2]".into(), "not finite".into()],
        ),
        (
            "unknown value reference among the knowns",
            |i, r, _, _| i.directional(&r.unknowns(), &[9999], &[1.0], &mut [0.0; 4]),
            vec!["knowns".into(), "unknown value reference 9999".into()],
        ),
        (
            "unknown value reference among the unknowns of the adjoint",
            |i, r, _, _| i.adjoint(&[9999], &r.knowns(), &[1.0], &mut [0.0; 8]),
            vec!["unknowns".into(), "unknown value reference 9999".into()],
        ),
        (
            "derivative of a parameter",
            |i, r, _, _| i.directional(&[r.m_or_mass], &[r.q], &[1.0, 0.0], &mut [0.0]),
            vec!["m1".into(), "not a state derivative".into()],
        ),
        (
            "a parameter as a known of the adjoint",
            |i, r, _, _| i.adjoint(&r.unknowns(), &[r.m_or_mass], &[0.0; 4], &mut [0.0]),
            vec!["m1".into(), "not a continuous state".into()],
        ),
        (
            "an Int32 variable as a known",
            |i, r, _, int32| i.directional(&r.unknowns(), &[int32], &[1.0], &mut [0.0; 4]),
            vec!["knowns".into(), "Int32, not Float64".into()],
        ),
        (
            "time as a known",
            |i, r, _, _| {
                let time = Layout3::new(model("TwoLinkArm").declarations)
                    .unwrap()
                    .time_vr;
                i.directional(&r.unknowns(), &[time], &[1.0], &mut [0.0; 4])
            },
            vec!["knowns".into(), "independent variable time".into()],
        ),
        (
            "nSeed too short",
            |i, r, _, _| i.directional(&r.unknowns(), &[r.q], &[1.0], &mut [0.0; 4]),
            vec!["nSeed = 1".into(), "hold 2 values".into()],
        ),
        (
            "nSensitivity too long",
            |i, r, _, _| i.adjoint(&r.unknowns(), &[r.q], &[1.0; 4], &mut [0.0; 3]),
            vec!["nSensitivity = 3".into()],
        ),
        (
            "derivative of an output without one",
            |i, r, e, _| i.directional(&[e], &[r.q], &[1.0, 0.0], &mut [0.0]),
            vec!["value reference 12".into(), "not of this output".into()],
        ),
        (
            "a Co-Simulation call",
            |i, _, _, _| i.step(0.0, 0.1).0,
            vec![
                "fmi3DoStep".into(),
                "instantiated for Model Exchange".into(),
            ],
        ),
    ];
    for (what, call, words) in cases {
        let mut i = continuous(m.guid(), "");
        let before = i.records().len();
        let s = call(&mut i, &r, energy, int32);
        assert_eq!(s, ERROR, "{what}");
        let words: Vec<&str> = words.iter().map(|w| w.as_str()).collect();
        assert!(
            i.logged_error(before, &words),
            "{what}: no error naming {words:?}: {:?}",
            i.last_message()
        );
        assert_eq!(i.reset(), OK, "{what}");
        to_continuous_time(&mut i);
        let mut dx = [0.0; 4];
        assert_eq!(i.get_derivatives(&mut dx), OK, "{what}: after reset");
        assert!(dx.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn a_co_simulation_only_model_is_not_instantiated_for_model_exchange() {
    let m = model("SlidingModeController");
    let Err(sink) = Inst::new_me(&API, m.guid(), "me3", "") else {
        panic!("instantiated")
    };
    let recs = sink.records();
    assert!(
        recs.iter().any(|r| r.message.as_deref().is_some_and(|t| {
            t.contains("fmi3InstantiateModelExchange") && t.contains("Co-Simulation only")
        })),
        "{recs:?}"
    );
}

#[test]
fn the_integrator_calls_allocate_nothing() {
    let check = |what: &str, i: &mut Inst, r: &Refs| {
        let n = r.n;
        let mut x = vec![0.0; 2 * n];
        assert_eq!(i.get_states(&mut x), OK);
        let mut dx = vec![0.0; 2 * n];
        let mut col = vec![0.0; 2 * n];
        let mut row = vec![0.0; 4 * n];
        let mut seed_k = vec![0.0; 4 * n];
        seed_k[0] = 1.0;
        let mut seed_u = vec![0.0; 2 * n];
        seed_u[n] = 1.0;
        let u = vec![0.5; 2 * n];
        let (unknowns, knowns) = (r.unknowns(), r.knowns());
        // Warm up once, then count.
        for pass in 0..2 {
            let (count, ()) = allocations_in(|| {
                for k in 0..20 {
                    assert_eq!(i.set_time(1e-3 * k as f64), OK);
                    x[0] += 1e-4;
                    assert_eq!(i.set_states(&x), OK);
                    assert_eq!(i.set_f64(&[r.tau, r.tau_ext], &u), OK);
                    assert_eq!(i.get_derivatives(&mut dx), OK);
                    assert_eq!(i.directional(&unknowns, &knowns, &seed_k, &mut col), OK);
                    assert_eq!(i.adjoint(&unknowns, &knowns, &seed_u, &mut row), OK);
                    assert_eq!(i.completed_integrator_step(), (OK, false, false));
                }
            });
            if pass == 1 {
                assert_eq!(count, 0, "{what}: {count} allocations");
            }
        }
    };
    let m = model("TwoLinkArm");
    let mut i = continuous(m.guid(), "");
    check("TwoLinkArm", &mut i, &Refs::of(m.declarations));
    for robot in ["panda", "puma560"] {
        let (m, dir) = robot_model(robot, "robot-arm", "RobotArm");
        let mut i = continuous(&m.guid(), &format!("{}/", dir.path().display()));
        check(robot, &mut i, &Refs::of(m.declarations));
    }
}
