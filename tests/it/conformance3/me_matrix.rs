//! The FMI 3.0 Model Exchange call matrix: every function that takes an instance, in every
//! reachable state of a Model Exchange instance of each model with continuous states (the
//! plants), checked against the standard's table (FMI 3.0 sections 2.3 and 3.2, as the
//! Reference-FMUs' masks read it), written out here independently of the layer's masks, as
//! [`crate::conformance`]'s `me_matrix` does for FMI 2. A call the table allows, with valid
//! arguments, gives fmi3OK (or the documented fmi3Error of a capability these FMUs lack) and
//! logs no error when OK; any other gives fmi3Error with the function's name and "illegal
//! call sequence" logged; in every case fmi3Reset and a new initialization make the instance
//! usable again (nothing panics across the boundary).

use super::*;

/// The states of a Model Exchange instance that can be reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MeState {
    Instantiated,
    InitMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    /// Terminated by an fmi3Error (an unknown value reference in Continuous-Time Mode).
    Failed,
}

const STATES: [MeState; 6] = [
    MeState::Instantiated,
    MeState::InitMode,
    MeState::EventMode,
    MeState::ContinuousTimeMode,
    MeState::Terminated,
    MeState::Failed,
];

const ANY: &str = "invote";
const SET: &str = "invo..";

/// The table, one letter per state in the order of [`STATES`] (i, n, v: Event Mode, o:
/// Continuous-Time Mode, t, e: Terminated after an error), '.' where the call is not allowed.
/// The Co-Simulation and Scheduled Execution functions are allowed in no state of a Model
/// Exchange instance; there is no Configuration Mode (no structural parameters).
fn row(f: &str) -> &'static str {
    match f {
        "fmi3SetDebugLogging" | "fmi3FreeInstance" | "fmi3Reset" => ANY,
        "fmi3EnterInitializationMode" => "i.....",
        "fmi3ExitInitializationMode" => ".n....",
        "fmi3EnterEventMode" => "...o..",
        "fmi3Terminate" => "..vo..",
        "fmi3GetClock" | "fmi3SetClock" => "..v...",
        "fmi3GetNumberOfVariableDependencies" | "fmi3GetVariableDependencies" => ANY,
        "fmi3GetFMUState"
        | "fmi3SetFMUState"
        | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize"
        | "fmi3SerializeFMUState"
        | "fmi3DeserializeFMUState" => ANY,
        "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => ".nvote",
        "fmi3EnterConfigurationMode" | "fmi3ExitConfigurationMode" => "......",
        "fmi3GetIntervalDecimal"
        | "fmi3GetIntervalFraction"
        | "fmi3GetShiftDecimal"
        | "fmi3GetShiftFraction"
        | "fmi3SetIntervalDecimal"
        | "fmi3SetIntervalFraction"
        | "fmi3SetShiftDecimal"
        | "fmi3SetShiftFraction" => ".nv...",
        "fmi3EvaluateDiscreteStates" | "fmi3UpdateDiscreteStates" => "..v...",
        "fmi3EnterContinuousTimeMode" => "..v...",
        "fmi3CompletedIntegratorStep" | "fmi3SetContinuousStates" => "...o..",
        "fmi3SetTime" => "..vo..",
        "fmi3GetContinuousStateDerivatives"
        | "fmi3GetEventIndicators"
        | "fmi3GetContinuousStates"
        | "fmi3GetNominalsOfContinuousStates" => ".nvote",
        "fmi3GetNumberOfEventIndicators" | "fmi3GetNumberOfContinuousStates" => ANY,
        "fmi3EnterStepMode" | "fmi3GetOutputDerivatives" | "fmi3DoStep" => "......",
        "fmi3ActivateModelPartition" => "......",
        f if f.starts_with("fmi3Get") && is_type(&f[7..]) => ANY,
        f if f.starts_with("fmi3Set") && is_type(&f[7..]) => SET,
        _ => panic!("no row for {f}"),
    }
}

fn allowed(f: &str, s: MeState) -> bool {
    let k = STATES.iter().position(|&t| t == s).unwrap();
    row(f).as_bytes()[k] != b'.'
}

/// The status of an allowed call with valid arguments: what these FMUs do not provide is
/// fmi3Error with the reason.
fn status_when_allowed(f: &str) -> fmi3Status {
    match f {
        "fmi3GetNumberOfVariableDependencies"
        | "fmi3GetVariableDependencies"
        | "fmi3GetIntervalFraction"
        | "fmi3GetShiftFraction"
        | "fmi3EvaluateDiscreteStates" => ERROR,
        _ => OK,
    }
}

/// The Co-Simulation matrix's state a call's arguments are chosen for.
fn cs_state(s: MeState) -> St {
    match s {
        MeState::Instantiated => Instantiated,
        MeState::InitMode => InitMode,
        MeState::EventMode => EventMode,
        MeState::ContinuousTimeMode => StepMode,
        MeState::Terminated | MeState::Failed => Terminated,
    }
}

fn me_inst<'a>(api: &'a Api3, m: &ModelEntry) -> Result<Inst3<'a>, String> {
    let res = api
        .fmu
        .as_ref()
        .map(astsmc_testkit::dist3::resource_path3)
        .unwrap_or_default();
    Inst3::new_me(api, m.guid(), "me3-conformance", &res)
        .map_err(|s| format!("fmi3InstantiateModelExchange gave NULL: {:?}", s.records()))
}

fn to_continuous_time(i: &mut Inst3) -> Result<(), String> {
    let steps = [
        ("enter", i.enter_init(0.0, None)),
        ("exit", i.exit_init()),
        ("update", i.update().0),
        ("enterContinuousTimeMode", i.enter_continuous_time_mode()),
    ];
    match steps.iter().find(|(_, s)| *s != OK) {
        None => Ok(()),
        Some((what, s)) => Err(format!("{what} gave {s}")),
    }
}

/// A new instance driven to `s`, each call checked.
fn reach<'a>(api: &'a Api3, m: &ModelEntry, s: MeState) -> Result<Inst3<'a>, String> {
    let mut i = me_inst(api, m)?;
    let ok = |what: &str, st: fmi3Status| match st {
        OK => Ok(()),
        _ => Err(format!("driving to {s:?}: {what} gave {st}")),
    };
    match s {
        MeState::Instantiated => {}
        MeState::InitMode => ok("enter", i.enter_init(0.0, None))?,
        MeState::EventMode => {
            ok("enter", i.enter_init(0.0, None))?;
            ok("exit", i.exit_init())?;
        }
        MeState::ContinuousTimeMode => to_continuous_time(&mut i)?,
        MeState::Terminated => {
            to_continuous_time(&mut i)?;
            ok("terminate", i.terminate())?;
        }
        MeState::Failed => {
            to_continuous_time(&mut i)?;
            let st = i.get_f64(&[9999], 1).0;
            if st != ERROR {
                return Err(format!("an unknown value reference gave {st}"));
            }
        }
    }
    Ok(i)
}

/// The continuous states' count and the value references of der(dq) and tau.
fn me_refs(m: &ModelEntry) -> (usize, u32, u32, usize) {
    let l = layout3(m);
    let nx = l
        .variables
        .iter()
        .filter(|v| v.decl.derivative.is_some())
        .map(|v| v.count)
        .sum();
    let der = l
        .variables
        .iter()
        .find(|v| v.decl.derivative.is_some_and(|d| d.equals.is_none()))
        .unwrap();
    let tau = l
        .variables
        .iter()
        .find(|v| v.decl.causality == Causality::Input && v.decl.ty == VarType::Real)
        .unwrap();
    assert_eq!(der.count, tau.count);
    (nx, der.vr, tau.vr, tau.count)
}

/// Calls `f` with valid arguments: the Model Exchange functions with the state vector's
/// length, the derivatives of der(dq) by tau; the others as the Co-Simulation matrix does.
fn call_me(i: &mut Inst3, m: &ModelEntry, f: &str, s: MeState) -> (fmi3Status, Vec<String>) {
    let (nx, der, tau, n) = me_refs(m);
    let mut x = vec![0.0; nx];
    let st = match f {
        "fmi3GetDirectionalDerivative" => {
            let mut out = vec![0.0; n];
            i.directional(&[der], &[tau], &vec![1.0; n], &mut out)
        }
        "fmi3GetAdjointDerivative" => {
            let mut out = vec![0.0; n];
            i.adjoint(&[der], &[tau], &vec![1.0; n], &mut out)
        }
        "fmi3CompletedIntegratorStep" => i.completed_integrator_step().0,
        "fmi3SetTime" => i.set_time(0.25),
        "fmi3SetContinuousStates" => {
            // The state as it is, a little moved (inside the joint ranges).
            let _ = i.get_states(&mut x);
            x.iter_mut().for_each(|v| *v += 1e-3);
            i.set_states(&x)
        }
        "fmi3GetContinuousStateDerivatives" => i.get_derivatives(&mut x),
        // SAFETY: a live instance (or NULL, refused); an empty array with a count of 0.
        "fmi3GetEventIndicators" => unsafe { (i.api.get_event_indicators)(i.c, null_mut(), 0) },
        "fmi3GetContinuousStates" => i.get_states(&mut x),
        "fmi3GetNominalsOfContinuousStates" => i.get_nominals(&mut x),
        "fmi3GetNumberOfEventIndicators" => {
            let (st, k) = i.n_event_indicators();
            if st == OK && k != 0 {
                return (st, vec![format!("{k} event indicators")]);
            }
            st
        }
        "fmi3GetNumberOfContinuousStates" => {
            let (st, k) = i.n_states();
            if st == OK && k != nx {
                return (st, vec![format!("{k} continuous states, not {nx}")]);
            }
            st
        }
        _ => return call(i, m, f, cs_state(s)),
    };
    (st, Vec::new())
}

/// Reset and a new initialization into Continuous-Time Mode, then one evaluation.
fn recovers(i: &mut Inst3, m: &ModelEntry) -> Result<(), String> {
    if i.c.is_null() {
        return Ok(());
    }
    if i.reset() != OK {
        return Err("fmi3Reset failed".into());
    }
    to_continuous_time(i).map_err(|e| format!("not usable after reset: {e}"))?;
    let mut dx = vec![f64::NAN; me_refs(m).0];
    match i.get_derivatives(&mut dx) {
        OK if dx.iter().all(|v| v.is_finite()) => Ok(()),
        st => Err(format!(
            "fmi3GetContinuousStateDerivatives after reset gave {st}: {dx:?}"
        )),
    }
}

#[test]
fn every_function_in_every_model_exchange_state_follows_the_standard() {
    let takes_instance: Vec<&str> = SYMBOLS3
        .iter()
        .copied()
        .filter(|f| !f.starts_with("fmi3Instantiate") && *f != "fmi3GetVersion")
        .collect();
    assert_eq!(takes_instance.len(), 71);
    let mut models = 0;
    per_model("fmi3-me-state-matrix", load, |cases, m, api| {
        if !m.variables().iter().any(|d| d.derivative.is_some()) {
            return;
        }
        models += 1;
        for s in STATES {
            for &f in &takes_instance {
                cases.case(format!("{} ME {s:?}: {f}", m.identifier), |c| {
                    let mut i = match reach(&api, m, s) {
                        Ok(i) => i,
                        Err(e) => return c.errs.push(e),
                    };
                    let before = i.records().len();
                    let (got, notes) = call_me(&mut i, m, f, s);
                    c.errs.extend(notes);
                    let want = match allowed(f, s) {
                        true => status_when_allowed(f),
                        false => ERROR,
                    };
                    c.status(got, want, f);
                    if !i.c.is_null() {
                        if got == ERROR {
                            let mut words = vec![f];
                            if f.contains("ConfigurationMode") {
                                words.push("no structural parameters");
                            } else if !allowed(f, s) {
                                words.push("illegal call sequence");
                            }
                            c.expect(i.logged_error(before, &words), || {
                                format!("no error logged naming {words:?}: {:?}", i.last_message())
                            });
                        } else {
                            c.expect(
                                !i.records()[before..].iter().any(|r| r.status == ERROR),
                                || format!("an error was logged: {:?}", i.last_message()),
                            );
                        }
                    }
                    c.result(recovers(&mut i, m));
                });
            }
        }
    });
    assert!(models > 0, "no model with continuous states");
}
