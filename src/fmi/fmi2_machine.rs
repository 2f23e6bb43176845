//! The FMI 2.0 Co-Simulation state machine: its states, and for every function the set of
//! states it may be called in (the standard's table of allowed calls, as bit masks). An
//! FMI 3 state machine is a module of its own beside this one.

use super::codec::{StateReader, StateWriter};
use super::instance::{Face, INSTANCE_MAGIC, Phase};
use super::snapshot::SNAPSHOT_MAGIC;

/// FMI status codes, as returned across the C ABI (the same five in FMI 2.0 and FMI 3.0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// The states of the FMI 2.0 Co-Simulation state machine (the standard's figure 4.2.4;
/// "start/end" is the absence of an instance).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl MachineState {
    /// The state's bit in the masks of [`Call::allowed`].
    pub const fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// Sets of states, as in the standard's table of allowed calls.
mod mask {
    use super::MachineState::*;

    pub const INSTANTIATED: u16 = Instantiated.bit();
    pub const INIT: u16 = InitializationMode.bit();
    pub const STEP_COMPLETE: u16 = StepComplete.bit();
    pub const STEP_FAILED: u16 = StepFailed.bit();
    pub const STEP_CANCELED: u16 = StepCanceled.bit();
    pub const TERMINATED: u16 = Terminated.bit();
    pub const ERROR: u16 = Error.bit();
    /// Every state with an instance but `fatal`.
    pub const ANY_BUT_FATAL: u16 =
        INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const GET: u16 = INIT | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    pub const SET: u16 = INSTANTIATED | INIT | STEP_COMPLETE;
    pub const STATUS: u16 = STEP_COMPLETE | STEP_FAILED | TERMINATED;
}

/// Every FMI 2.0 CS function that takes an instance, with the states it may be called in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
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
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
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
}

impl Call {
    /// Every call that takes an instance.
    pub const ALL: [Call; 31] = [
        Call::SetDebugLogging,
        Call::FreeInstance,
        Call::SetupExperiment,
        Call::EnterInitializationMode,
        Call::ExitInitializationMode,
        Call::Terminate,
        Call::Reset,
        Call::GetReal,
        Call::GetInteger,
        Call::GetBoolean,
        Call::GetString,
        Call::SetReal,
        Call::SetInteger,
        Call::SetBoolean,
        Call::SetString,
        Call::GetFmuState,
        Call::SetFmuState,
        Call::FreeFmuState,
        Call::SerializedFmuStateSize,
        Call::SerializeFmuState,
        Call::DeSerializeFmuState,
        Call::GetDirectionalDerivative,
        Call::SetRealInputDerivatives,
        Call::GetRealOutputDerivatives,
        Call::DoStep,
        Call::CancelStep,
        Call::GetStatus,
        Call::GetRealStatus,
        Call::GetIntegerStatus,
        Call::GetBooleanStatus,
        Call::GetStringStatus,
    ];

    /// The C name, for log messages.
    pub fn name(self) -> &'static str {
        match self {
            Call::SetDebugLogging => "fmi2SetDebugLogging",
            Call::FreeInstance => "fmi2FreeInstance",
            Call::SetupExperiment => "fmi2SetupExperiment",
            Call::EnterInitializationMode => "fmi2EnterInitializationMode",
            Call::ExitInitializationMode => "fmi2ExitInitializationMode",
            Call::Terminate => "fmi2Terminate",
            Call::Reset => "fmi2Reset",
            Call::GetReal => "fmi2GetReal",
            Call::GetInteger => "fmi2GetInteger",
            Call::GetBoolean => "fmi2GetBoolean",
            Call::GetString => "fmi2GetString",
            Call::SetReal => "fmi2SetReal",
            Call::SetInteger => "fmi2SetInteger",
            Call::SetBoolean => "fmi2SetBoolean",
            Call::SetString => "fmi2SetString",
            Call::GetFmuState => "fmi2GetFMUstate",
            Call::SetFmuState => "fmi2SetFMUstate",
            Call::FreeFmuState => "fmi2FreeFMUstate",
            Call::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Call::SerializeFmuState => "fmi2SerializeFMUstate",
            Call::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Call::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Call::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Call::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Call::DoStep => "fmi2DoStep",
            Call::CancelStep => "fmi2CancelStep",
            Call::GetStatus => "fmi2GetStatus",
            Call::GetRealStatus => "fmi2GetRealStatus",
            Call::GetIntegerStatus => "fmi2GetIntegerStatus",
            Call::GetBooleanStatus => "fmi2GetBooleanStatus",
            Call::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// Whether the standard allows this call in `state`.
    pub fn allowed_in(self, state: MachineState) -> bool {
        self.allowed() & state.bit() != 0
    }

    /// The states in which the standard allows this call (FMI 2.0.4, section 4.2.4).
    pub fn allowed(self) -> u16 {
        use mask::*;
        match self {
            Call::SetDebugLogging => ANY_BUT_FATAL,
            Call::FreeInstance | Call::Reset => ANY_BUT_FATAL,
            Call::SetupExperiment | Call::EnterInitializationMode => INSTANTIATED,
            Call::ExitInitializationMode => INIT,
            Call::Terminate => STEP_COMPLETE | STEP_FAILED,
            Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString => GET,
            Call::SetReal => SET,
            Call::SetInteger | Call::SetBoolean | Call::SetString => SET,
            Call::GetFmuState
            | Call::SetFmuState
            | Call::FreeFmuState
            | Call::SerializedFmuStateSize
            | Call::SerializeFmuState
            | Call::DeSerializeFmuState => ANY_BUT_FATAL,
            Call::GetDirectionalDerivative => GET,
            Call::SetRealInputDerivatives => SET,
            Call::GetRealOutputDerivatives => {
                STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR
            }
            Call::DoStep => STEP_COMPLETE,
            // Only while a step is in progress, which never happens: this FMU steps synchronously.
            Call::CancelStep => 0,
            Call::GetStatus
            | Call::GetRealStatus
            | Call::GetIntegerStatus
            | Call::GetBooleanStatus
            | Call::GetStringStatus => STATUS,
        }
    }
}

/// The FMI 2.0 face of the layer: its state machine; it keeps nothing beside the shared
/// instance, and its serialized states are framed with the bare GUID (the format of every
/// state these FMUs have written).
pub struct Fmi2;

impl Face for Fmi2 {
    type State = MachineState;
    type Call = Call;
    type Data = ();
    type Saved = ();
    const INSTANCE_MAGIC: u64 = INSTANCE_MAGIC;
    const SNAPSHOT_MAGIC: u64 = SNAPSHOT_MAGIC;
    const INITIAL: MachineState = MachineState::Instantiated;
    const FAILED: MachineState = MachineState::Error;

    fn call_name(call: Call) -> &'static str {
        call.name()
    }

    fn allowed(call: Call, state: MachineState) -> bool {
        call.allowed_in(state)
    }

    fn refusal(_: Call, state: MachineState) -> String {
        format!("illegal call sequence: not allowed in state {state:?}")
    }

    fn phase(state: MachineState) -> Phase {
        match state {
            MachineState::Instantiated => Phase::Instantiated,
            MachineState::InitializationMode => Phase::Initialization,
            MachineState::StepComplete => Phase::Simulation,
            MachineState::Terminated => Phase::Terminated,
            MachineState::StepFailed
            | MachineState::StepCanceled
            | MachineState::Error
            | MachineState::Fatal => Phase::Failed,
        }
    }

    fn reset(_: &mut ()) {}

    fn save(_: &(), _: MachineState) {}

    /// An FMI 2 state restores the model and the time; the instance stays in its state.
    fn restore(_: &mut (), _: &(), current: MachineState) -> MachineState {
        current
    }

    const OWNER_TAG: &'static str = "";

    fn write_saved(_: &(), _: &mut StateWriter) {}

    fn read_saved(_: &mut StateReader) -> Result<(), String> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::MachineState::*;
    use super::*;

    const STATES: [MachineState; 8] = [
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
        Fatal,
    ];

    /// The standard's table of allowed calls (FMI 2.0.4, 4.2.4), written out per function:
    /// one letter per state, in the order of [`STATES`] (i: instantiated, n: initialization
    /// mode, c: step complete, f: step failed, a: step canceled, t: terminated, e: error,
    /// x: fatal), '.' where the call is not allowed. "step in progress" never occurs.
    const TABLE: [(Call, &str); 31] = [
        (Call::SetDebugLogging, "incfate."),
        (Call::FreeInstance, "incfate."),
        (Call::SetupExperiment, "i......."),
        (Call::EnterInitializationMode, "i......."),
        (Call::ExitInitializationMode, ".n......"),
        (Call::Terminate, "..cf...."),
        (Call::Reset, "incfate."),
        (Call::GetReal, ".ncfate."),
        (Call::GetInteger, ".ncfate."),
        (Call::GetBoolean, ".ncfate."),
        (Call::GetString, ".ncfate."),
        (Call::SetReal, "inc....."),
        (Call::SetInteger, "inc....."),
        (Call::SetBoolean, "inc....."),
        (Call::SetString, "inc....."),
        (Call::GetFmuState, "incfate."),
        (Call::SetFmuState, "incfate."),
        (Call::FreeFmuState, "incfate."),
        (Call::SerializedFmuStateSize, "incfate."),
        (Call::SerializeFmuState, "incfate."),
        (Call::DeSerializeFmuState, "incfate."),
        (Call::GetDirectionalDerivative, ".ncfate."),
        (Call::SetRealInputDerivatives, "inc....."),
        (Call::GetRealOutputDerivatives, "..cfate."),
        (Call::DoStep, "..c....."),
        (Call::CancelStep, "........"),
        (Call::GetStatus, "..cf.t.."),
        (Call::GetRealStatus, "..cf.t.."),
        (Call::GetIntegerStatus, "..cf.t.."),
        (Call::GetBooleanStatus, "..cf.t.."),
        (Call::GetStringStatus, "..cf.t.."),
    ];

    #[test]
    fn the_masks_are_the_standards_table() {
        assert_eq!(
            TABLE.map(|(c, _)| c),
            Call::ALL,
            "one row per call, in order"
        );
        for (call, row) in TABLE {
            for (state, cell) in STATES.iter().zip(row.chars()) {
                assert_eq!(
                    call.allowed_in(*state),
                    cell != '.',
                    "{} in {state:?}",
                    call.name()
                );
            }
        }
    }

    #[test]
    fn nothing_is_allowed_in_fatal_and_each_state_has_its_own_bit() {
        for call in Call::ALL {
            assert!(!call.allowed_in(Fatal), "{}", call.name());
        }
        for (i, a) in STATES.iter().enumerate() {
            for b in &STATES[i + 1..] {
                assert_eq!(a.bit() & b.bit(), 0, "{a:?} and {b:?}");
            }
        }
    }

    #[test]
    fn after_an_error_only_reset_free_getters_and_state_functions_remain() {
        let allowed: Vec<&str> = Call::ALL
            .iter()
            .filter(|c| c.allowed_in(Error))
            .map(|c| c.name())
            .collect();
        assert_eq!(
            allowed,
            [
                "fmi2SetDebugLogging",
                "fmi2FreeInstance",
                "fmi2Reset",
                "fmi2GetReal",
                "fmi2GetInteger",
                "fmi2GetBoolean",
                "fmi2GetString",
                "fmi2GetFMUstate",
                "fmi2SetFMUstate",
                "fmi2FreeFMUstate",
                "fmi2SerializedFMUstateSize",
                "fmi2SerializeFMUstate",
                "fmi2DeSerializeFMUstate",
                "fmi2GetDirectionalDerivative",
                "fmi2GetRealOutputDerivatives",
            ]
        );
    }
}
