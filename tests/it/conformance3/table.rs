//! The standard's table: the states, where each function may be called, the state a call
//! leaves the instance in, and how to reach and identify the states.

use super::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum St {
    Instantiated,
    InitMode,
    EventMode,
    StepMode,
    /// Terminated, entered by fmi3Terminate or by an error (the standard's one state).
    Terminated,
}
use St::*;

/// FMI 3.0 section 2.3 (common states) and 4.2 (Step Mode): the states in which each function
/// that takes an instance may be called, for a Co-Simulation FMU without structural
/// parameters. Written from the standard, not from the layer.
pub(super) fn allowed(f: &str, s: St) -> bool {
    let any = true;
    let set = s != Terminated;
    match f {
        "fmi3SetDebugLogging" | "fmi3FreeInstance" | "fmi3Reset" => any,
        "fmi3EnterInitializationMode" => s == Instantiated,
        "fmi3ExitInitializationMode" => s == InitMode,
        "fmi3EnterEventMode" => s == StepMode,
        "fmi3Terminate" => matches!(s, EventMode | StepMode),
        "fmi3GetClock" | "fmi3SetClock" => s == EventMode,
        "fmi3GetNumberOfVariableDependencies" | "fmi3GetVariableDependencies" => any,
        "fmi3GetFMUState"
        | "fmi3SetFMUState"
        | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize"
        | "fmi3SerializeFMUState"
        | "fmi3DeserializeFMUState" => any,
        "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => s != Instantiated,
        "fmi3EnterConfigurationMode" | "fmi3ExitConfigurationMode" => false,
        "fmi3GetIntervalDecimal"
        | "fmi3GetIntervalFraction"
        | "fmi3GetShiftDecimal"
        | "fmi3GetShiftFraction"
        | "fmi3SetIntervalDecimal"
        | "fmi3SetIntervalFraction"
        | "fmi3SetShiftDecimal"
        | "fmi3SetShiftFraction" => matches!(s, InitMode | EventMode),
        "fmi3EvaluateDiscreteStates" | "fmi3UpdateDiscreteStates" | "fmi3EnterStepMode" => {
            s == EventMode
        }
        "fmi3GetOutputDerivatives" => matches!(s, StepMode | Terminated),
        "fmi3DoStep" => s == StepMode,
        f if f.starts_with("fmi3Get") && is_type(&f[7..]) => any,
        f if f.starts_with("fmi3Set") && is_type(&f[7..]) => set,
        // Model Exchange and Scheduled Execution functions: not this FMU's interface.
        _ => false,
    }
}

pub(super) const TYPES: [&str; 13] = [
    "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
    "Boolean", "String", "Binary",
];

pub(super) fn is_type(t: &str) -> bool {
    TYPES.contains(&t)
}

/// The status of an allowed call with the valid arguments of [`call`], as these FMUs
/// document it: what they do not provide (capability flags false) is `fmi3Error` with a reason.
pub(super) fn status_when_allowed(f: &str, event_mode: bool) -> fmi3Status {
    match f {
        "fmi3GetNumberOfVariableDependencies"
        | "fmi3GetVariableDependencies"
        | "fmi3GetDirectionalDerivative"
        | "fmi3GetAdjointDerivative"
        | "fmi3GetIntervalFraction"
        | "fmi3GetShiftFraction"
        | "fmi3EvaluateDiscreteStates"
        | "fmi3GetOutputDerivatives" => ERROR,
        "fmi3EnterEventMode" if !event_mode => ERROR,
        _ => OK,
    }
}

/// The state after `f` in `s` returned `status`; None: the instance is gone.
pub(super) fn next_state(f: &str, s: St, status: fmi3Status, event_mode: bool) -> Option<St> {
    if status == ERROR {
        return Some(Terminated);
    }
    Some(match f {
        "fmi3FreeInstance" => return None,
        "fmi3EnterInitializationMode" => InitMode,
        "fmi3ExitInitializationMode" if event_mode => EventMode,
        "fmi3ExitInitializationMode" => StepMode,
        "fmi3EnterEventMode" => EventMode,
        "fmi3EnterStepMode" => StepMode,
        "fmi3Terminate" => Terminated,
        "fmi3Reset" => Instantiated,
        _ => s,
    })
}

/// Reachable states, with how an instance is driven there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Reach {
    Instantiated,
    InitMode,
    /// Step Mode of an instance without event mode, after one step.
    StepMode,
    /// Event Mode at the start (the controller under eventModeUsed).
    EventMode,
    /// Step Mode of an instance under eventModeUsed, the first tick taken.
    ClockedStepMode,
    Terminated,
    /// Terminated by an error (a step in the instantiated state).
    Failed,
}

pub(super) const REACHABLE: [Reach; 7] = [
    Reach::Instantiated,
    Reach::InitMode,
    Reach::StepMode,
    Reach::EventMode,
    Reach::ClockedStepMode,
    Reach::Terminated,
    Reach::Failed,
];

impl Reach {
    pub(super) fn state(self) -> St {
        match self {
            Reach::Instantiated => Instantiated,
            Reach::InitMode => InitMode,
            Reach::StepMode | Reach::ClockedStepMode => StepMode,
            Reach::EventMode => EventMode,
            Reach::Terminated | Reach::Failed => Terminated,
        }
    }
    pub(super) fn event_mode(self) -> bool {
        matches!(self, Reach::EventMode | Reach::ClockedStepMode)
    }
}

pub(super) fn has_clock(m: &ModelEntry) -> bool {
    layout3(m).clock.is_some()
}

pub(super) fn clock_vr(m: &ModelEntry) -> u32 {
    layout3(m).clock.expect("a clock").vr
}

pub(super) fn new<'a>(api: &'a Api3, m: &ModelEntry, event_mode: bool) -> Option<Inst3<'a>> {
    Inst3::new(api, m.guid(), "conformance3", event_mode, false)
}

/// A new instance driven to `r`, each call checked.
pub(super) fn reach<'a>(api: &'a Api3, m: &ModelEntry, r: Reach) -> Result<Inst3<'a>, String> {
    let mut i = new(api, m, r.event_mode()).ok_or("fmi3InstantiateCoSimulation gave NULL")?;
    let expect = |what: &str, s: fmi3Status| match s {
        OK => Ok(()),
        _ => Err(format!("driving to {r:?}: {what} gave {s}")),
    };
    match r {
        Reach::Instantiated => {}
        Reach::Failed => {
            if i.step(0.0, H).0 != ERROR {
                return Err("fmi3DoStep when instantiated did not fail".into());
            }
        }
        _ => {
            expect("enter", i.enter_init(0.0, None))?;
            if r == Reach::InitMode {
                return Ok(i);
            }
            expect("exit", i.exit_init())?;
            match r {
                Reach::StepMode | Reach::Terminated => {
                    expect("step", i.step(0.0, H).0)?;
                    if r == Reach::Terminated {
                        expect("terminate", i.terminate())?;
                    }
                }
                Reach::ClockedStepMode => {
                    expect("tick", i.set_clock(clock_vr(m)))?;
                    expect("update", i.update().0)?;
                    expect("step mode", i.enter_step_mode())?;
                }
                _ => {}
            }
        }
    }
    Ok(i)
}

/// Probe calls that tell the states apart; each runs on a fresh copy.
pub(super) const PROBES: [&str; 5] = [
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterStepMode",
    "fmi3Terminate",
    "fmi3GetFloat64",
];
pub(super) const IDENTIFIABLE: [St; 5] = [Instantiated, InitMode, EventMode, StepMode, Terminated];

pub(super) fn probe(i: &mut Inst3, f: &str) -> fmi3Status {
    match f {
        "fmi3EnterInitializationMode" => i.enter_init(0.0, None),
        "fmi3ExitInitializationMode" => i.exit_init(),
        "fmi3EnterStepMode" => i.enter_step_mode(),
        "fmi3Terminate" => i.terminate(),
        _ => i.get_f64(&[], 0).0,
    }
}

pub(super) fn signature(s: St) -> [bool; 5] {
    PROBES.map(|p| allowed(p, s))
}

pub(super) fn identify<'a>(make: &dyn Fn() -> Result<Inst3<'a>, String>) -> Result<St, String> {
    let mut sig = [false; 5];
    for (k, p) in PROBES.iter().enumerate() {
        let mut i = make()?;
        let s = probe(&mut i, p);
        if s != OK && s != ERROR {
            return Err(format!("probe {p} gave {s}"));
        }
        sig[k] = s == OK;
    }
    IDENTIFIABLE
        .iter()
        .copied()
        .find(|&st| signature(st) == sig)
        .ok_or_else(|| format!("probe statuses {sig:?} fit no state"))
}
