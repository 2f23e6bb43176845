//! The standard's table: the states, the 34 Co-Simulation functions, where each may be called, the
//! state a call leaves the instance in, and how to reach and identify the states.

use super::*;

/// A field-less enum and the array of all its variants in declaration order, written once.
macro_rules! enum_with_all {
    ($(#[$doc:meta])* $name:ident, $all:ident: [$($(#[$vdoc:meta])* $v:ident),* $(,)?]) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub(super) enum $name {
            $($(#[$vdoc])* $v),*
        }
        pub(super) const $all: [$name; [$(stringify!($v)),*].len()] = [$($name::$v),*];
    };
}

enum_with_all! {
    /// The states of the standard's state machine.
    St, ALL_ST: [
        Start,
        Instantiated,
        InitMode,
        StepComplete,
        StepInProgress,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
        Fatal,
    ]
}
use St::*;

enum_with_all! {
    /// The 34 functions of FMI 2.0 Co-Simulation, in the order of `SYMBOLS`.
    F, ALL_F: [
        GetTypesPlatform,
        GetVersion,
        SetDebugLogging,
        Instantiate,
        FreeInstance,
        SetupExperiment,
        EnterInit,
        ExitInit,
        Terminate,
        Reset,
        GetReal,
        GetInteger,
        GetBoolean,
        GetString,
        SetReal,
        SetInteger,
        SetBoolean,
        SetString,
        GetFmuState,
        SetFmuState,
        FreeFmuState,
        SerializedSize,
        Serialize,
        DeSerialize,
        GetDirectionalDerivative,
        SetRealInputDerivatives,
        GetRealOutputDerivatives,
        DoStep,
        CancelStep,
        GetStatus,
        GetRealStatus,
        GetIntegerStatus,
        GetBooleanStatus,
        GetStringStatus,
    ]
}

/// The C name; `SYMBOLS` (loaded) is in the same order.
pub(super) fn c_name(f: F) -> &'static str {
    SYMBOLS[ALL_F.iter().position(|&g| g == f).unwrap()]
}

/// FMI 2.0.4 section 4.2.4, "state machine of calling sequence from master to slave" (the
/// Co-Simulation table): the states in which each function may be called. Written from the
/// standard, not from the layer.
pub(super) fn allowed_in(f: F) -> Vec<St> {
    // Where the standard's row is mostly marked: every state but those listed.
    let all_but = |except: &[St]| ALL_ST.into_iter().filter(|s| !except.contains(s)).collect();
    let live_not_in_progress = || all_but(&[Start, StepInProgress, Fatal]);
    let getters = || all_but(&[Start, Instantiated, StepInProgress, Fatal]);
    let setters = || vec![Instantiated, InitMode, StepComplete];
    match f {
        F::GetTypesPlatform | F::GetVersion => ALL_ST.to_vec(),
        F::SetDebugLogging => all_but(&[Start, Fatal]),
        F::Instantiate => vec![Start],
        F::FreeInstance | F::Reset => live_not_in_progress(),
        F::SetupExperiment | F::EnterInit => vec![Instantiated],
        F::ExitInit => vec![InitMode],
        F::Terminate => vec![StepComplete, StepFailed],
        F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => getters(),
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => setters(),
        F::GetFmuState
        | F::SetFmuState
        | F::FreeFmuState
        | F::SerializedSize
        | F::Serialize
        | F::DeSerialize => live_not_in_progress(),
        F::GetDirectionalDerivative => getters(),
        F::SetRealInputDerivatives => setters(),
        F::GetRealOutputDerivatives => {
            vec![StepComplete, StepFailed, StepCanceled, Terminated, Error]
        }
        F::DoStep => vec![StepComplete],
        F::CancelStep => vec![StepInProgress],
        F::GetStatus
        | F::GetRealStatus
        | F::GetIntegerStatus
        | F::GetBooleanStatus
        | F::GetStringStatus => vec![StepComplete, StepInProgress, StepFailed, Terminated],
    }
}

pub(super) fn allowed(f: F, s: St) -> bool {
    allowed_in(f).contains(&s)
}

/// The status of an allowed call with valid arguments, as these FMUs document it: the
/// optional functions they do not provide (capability flags false) return fmi2Error with a
/// reason; status kinds they cannot report give fmi2Discard (standard, section 4.2.3). A
/// model with continuous states (`continuous`, the plants) provides directional derivatives.
pub(super) fn status_when_allowed(f: F, continuous: bool) -> fmi2Status {
    match f {
        F::GetDirectionalDerivative if continuous => OK,
        F::GetDirectionalDerivative | F::SetRealInputDerivatives | F::GetRealOutputDerivatives => {
            ERROR
        }
        // Asked for fmi2DoStepStatus / fmi2PendingStatus, which exist only after fmi2Pending.
        F::GetStatus | F::GetIntegerStatus | F::GetStringStatus => DISCARD,
        _ => OK,
    }
}

/// The state after a call in `s` that returned `status`; None: the instance is gone.
pub(super) fn next_state(f: F, s: St, status: fmi2Status) -> Option<St> {
    if status == ERROR {
        return Some(Error);
    }
    if status != OK {
        return Some(s);
    }
    Some(match f {
        F::FreeInstance => return None,
        F::EnterInit => InitMode,
        F::ExitInit | F::DoStep => StepComplete,
        F::Terminate => Terminated,
        F::Reset => Instantiated,
        _ => s,
    })
}

enum_with_all! {
    /// Reachable states, with how the instance is driven there.
    Reach, REACHABLE: [
        Instantiated,
        InitMode,
        StepComplete,
        Terminated,
        /// fmi2Error from an illegal call in the instantiated state.
        ErrorFromInstantiated,
        /// fmi2Error from an unknown value reference after a step.
        ErrorFromStepComplete,
    ]
}

impl Reach {
    pub(super) fn state(self) -> St {
        match self {
            Reach::Instantiated => Instantiated,
            Reach::InitMode => InitMode,
            Reach::StepComplete => StepComplete,
            Reach::Terminated => Terminated,
            Reach::ErrorFromInstantiated | Reach::ErrorFromStepComplete => Error,
        }
    }
}

/// A new instance driven to `r`, each call checked.
pub(super) fn reach<'a>(api: &'a Api, m: &ModelEntry, r: Reach) -> Result<Inst<'a>, String> {
    let mut i = new_inst(api, m, "conformance", false).ok_or("fmi2Instantiate gave NULL")?;
    let expect = |what: &str, s: fmi2Status| {
        if success(s) {
            Ok(())
        } else {
            Err(format!("driving to {r:?}: {what} gave {s}"))
        }
    };
    match r {
        Reach::Instantiated => {}
        Reach::ErrorFromInstantiated => {
            let s = i.step(H);
            if s != ERROR {
                return Err(format!("fmi2DoStep when instantiated gave {s}"));
            }
        }
        _ => {
            expect("setup", i.setup(None))?;
            expect("enter", i.enter())?;
            if r != Reach::InitMode {
                expect("exit", i.exit())?;
                expect("step", i.step(H))?;
            }
            match r {
                Reach::Terminated => expect("terminate", i.terminate())?,
                Reach::ErrorFromStepComplete => {
                    let (s, _) = i.get_real(&[m.variables().len() as u32]);
                    if s != ERROR {
                        return Err(format!("unknown value reference gave {s}"));
                    }
                }
                _ => {}
            }
        }
    }
    Ok(i)
}

/// Probe calls that tell the reachable states apart; each runs on a fresh copy.
pub(super) const PROBES: [F; 5] = [
    F::SetupExperiment,
    F::ExitInit,
    F::DoStep,
    F::GetReal,
    F::GetRealStatus,
];
pub(super) const IDENTIFIABLE: [St; 5] = [Instantiated, InitMode, StepComplete, Terminated, Error];

pub(super) fn probe(i: &mut Inst, f: F) -> fmi2Status {
    match f {
        F::SetupExperiment => i.setup(None),
        F::ExitInit => i.exit(),
        F::DoStep => i.step(H),
        F::GetReal => i.get_real(&[]).0,
        F::GetRealStatus => i.real_status(fmi2StatusKind_fmi2LastSuccessfulTime).0,
        _ => unreachable!(),
    }
}

pub(super) fn signature(s: St) -> [bool; 5] {
    PROBES.map(|p| allowed(p, s))
}

/// The state an instance made by `make` is in, from the probes' statuses.
pub(super) fn identify<'a>(make: &dyn Fn() -> Result<Inst<'a>, String>) -> Result<St, String> {
    let mut sig = [false; 5];
    for (k, &p) in PROBES.iter().enumerate() {
        let mut i = make()?;
        let s = probe(&mut i, p);
        if !success(s) && s != ERROR {
            return Err(format!("probe {} gave {s}", c_name(p)));
        }
        sig[k] = success(s);
    }
    IDENTIFIABLE
        .iter()
        .copied()
        .find(|&st| signature(st) == sig)
        .ok_or_else(|| format!("probe statuses {sig:?} fit no state"))
}
