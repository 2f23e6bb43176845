//! The FMI 2.0 state machines, Co-Simulation and Model Exchange: their states, and for every
//! function the set of states it may be called in (the standard's tables of allowed calls, as
//! bit masks). Both share the states before and after the simulation; a Co-Simulation
//! instance then steps (step complete, failed, canceled), a Model Exchange instance moves
//! between event mode and continuous-time mode, so each function's mask is the union of its
//! two rows and the states an instance can reach are those of its interface. An FMI 3 state
//! machine is a module of its own beside this one.

use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::instance::{Face, INSTANCE_MAGIC, Interface, Phase};
use crate::fmi::snapshot::{self, SNAPSHOT_MAGIC};

/// The states of the FMI 2.0 state machines (Co-Simulation: the standard's figure 4.2.4;
/// Model Exchange: section 3.2.3, event mode and continuous-time mode; "start/end" is the
/// absence of an instance).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    /// Model Exchange only.
    EventMode,
    /// Model Exchange only.
    ContinuousTimeMode,
    Terminated,
    Error,
    Fatal,
}

impl State {
    pub const ALL: [State; 10] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::StepCanceled,
        State::EventMode,
        State::ContinuousTimeMode,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// The state's bit in the masks of [`Call::allowed`].
    pub const fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// Sets of states, as in the standard's table of allowed calls.
mod mask {
    use super::State::*;

    pub const INSTANTIATED: u16 = Instantiated.bit();
    pub const INITIALIZATION_MODE: u16 = InitializationMode.bit();
    pub const STEP_COMPLETE: u16 = StepComplete.bit();
    pub const STEP_FAILED: u16 = StepFailed.bit();
    pub const STEP_CANCELED: u16 = StepCanceled.bit();
    pub const EVENT_MODE: u16 = EventMode.bit();
    pub const CONTINUOUS_TIME_MODE: u16 = ContinuousTimeMode.bit();
    pub const TERMINATED: u16 = Terminated.bit();
    pub const ERROR: u16 = Error.bit();
    /// Every state with an instance but `fatal`.
    pub const ANY_BUT_FATAL: u16 = INSTANTIATED
        | INITIALIZATION_MODE
        | STEP_COMPLETE
        | STEP_FAILED
        | STEP_CANCELED
        | EVENT_MODE
        | CONTINUOUS_TIME_MODE
        | TERMINATED
        | ERROR;
    /// Model Exchange's simulation states.
    pub const SIMULATING_ME: u16 = EVENT_MODE | CONTINUOUS_TIME_MODE;
    pub const GET: u16 = INITIALIZATION_MODE
        | STEP_COMPLETE
        | STEP_FAILED
        | STEP_CANCELED
        | SIMULATING_ME
        | TERMINATED
        | ERROR;
    /// Co-Simulation's setters' states.
    pub const SET_CS: u16 = INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE;
    /// `fmi2SetReal`: in continuous-time mode too (continuous inputs).
    pub const SET_REAL: u16 = SET_CS | SIMULATING_ME;
    /// The other setters: in event mode, not in continuous-time mode.
    pub const SET_OTHER: u16 = SET_CS | EVENT_MODE;
    pub const STATUS: u16 = STEP_COMPLETE | STEP_FAILED | TERMINATED;
    /// The Model Exchange getters of states, derivatives and event indicators.
    pub const GET_ME: u16 = INITIALIZATION_MODE | SIMULATING_ME | TERMINATED | ERROR;
}

crate::fmi::calls! {
    /// Every FMI 2.0 function that takes an instance, in the order of `fmi2Functions.h`:
    /// the common and Co-Simulation ones, then Model Exchange's.
    Call {
        SetDebugLogging = "fmi2SetDebugLogging",
        FreeInstance = "fmi2FreeInstance",
        SetupExperiment = "fmi2SetupExperiment",
        EnterInitializationMode = "fmi2EnterInitializationMode",
        ExitInitializationMode = "fmi2ExitInitializationMode",
        Terminate = "fmi2Terminate",
        Reset = "fmi2Reset",
        GetReal = "fmi2GetReal",
        GetInteger = "fmi2GetInteger",
        GetBoolean = "fmi2GetBoolean",
        GetString = "fmi2GetString",
        SetReal = "fmi2SetReal",
        SetInteger = "fmi2SetInteger",
        SetBoolean = "fmi2SetBoolean",
        SetString = "fmi2SetString",
        GetFmuState = "fmi2GetFMUstate",
        SetFmuState = "fmi2SetFMUstate",
        FreeFmuState = "fmi2FreeFMUstate",
        SerializedFmuStateSize = "fmi2SerializedFMUstateSize",
        SerializeFmuState = "fmi2SerializeFMUstate",
        DeSerializeFmuState = "fmi2DeSerializeFMUstate",
        GetDirectionalDerivative = "fmi2GetDirectionalDerivative",
        SetRealInputDerivatives = "fmi2SetRealInputDerivatives",
        GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives",
        DoStep = "fmi2DoStep",
        CancelStep = "fmi2CancelStep",
        GetStatus = "fmi2GetStatus",
        GetRealStatus = "fmi2GetRealStatus",
        GetIntegerStatus = "fmi2GetIntegerStatus",
        GetBooleanStatus = "fmi2GetBooleanStatus",
        GetStringStatus = "fmi2GetStringStatus",
        EnterEventMode = "fmi2EnterEventMode",
        NewDiscreteStates = "fmi2NewDiscreteStates",
        EnterContinuousTimeMode = "fmi2EnterContinuousTimeMode",
        CompletedIntegratorStep = "fmi2CompletedIntegratorStep",
        SetTime = "fmi2SetTime",
        SetContinuousStates = "fmi2SetContinuousStates",
        GetEventIndicators = "fmi2GetEventIndicators",
        GetContinuousStates = "fmi2GetContinuousStates",
        GetDerivatives = "fmi2GetDerivatives",
        GetNominalsOfContinuousStates = "fmi2GetNominalsOfContinuousStates",
    }
}

impl Call {
    /// The interface this call belongs to (`None`: both).
    pub fn interface(self) -> Option<Interface> {
        match self {
            Call::SetRealInputDerivatives
            | Call::GetRealOutputDerivatives
            | Call::DoStep
            | Call::CancelStep
            | Call::GetStatus
            | Call::GetRealStatus
            | Call::GetIntegerStatus
            | Call::GetBooleanStatus
            | Call::GetStringStatus => Some(Interface::CoSimulation),
            Call::EnterEventMode
            | Call::NewDiscreteStates
            | Call::EnterContinuousTimeMode
            | Call::CompletedIntegratorStep
            | Call::SetTime
            | Call::SetContinuousStates
            | Call::GetEventIndicators
            | Call::GetContinuousStates
            | Call::GetDerivatives
            | Call::GetNominalsOfContinuousStates => Some(Interface::ModelExchange),
            _ => None,
        }
    }

    /// Whether the standard allows this call in `state`.
    pub fn allowed_in(self, state: State) -> bool {
        self.allowed() & state.bit() != 0
    }

    /// The states in which the standard allows this call (FMI 2.0.4, sections 4.2.4 and
    /// 3.2.3: the union of the Co-Simulation and the Model Exchange rows).
    pub fn allowed(self) -> u16 {
        use mask::*;
        match self {
            Call::SetDebugLogging => ANY_BUT_FATAL,
            Call::FreeInstance | Call::Reset => ANY_BUT_FATAL,
            Call::SetupExperiment | Call::EnterInitializationMode => INSTANTIATED,
            Call::ExitInitializationMode => INITIALIZATION_MODE,
            Call::Terminate => STEP_COMPLETE | STEP_FAILED | SIMULATING_ME,
            Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString => GET,
            Call::SetReal => SET_REAL,
            Call::SetInteger | Call::SetBoolean | Call::SetString => SET_OTHER,
            Call::GetFmuState
            | Call::SetFmuState
            | Call::FreeFmuState
            | Call::SerializedFmuStateSize
            | Call::SerializeFmuState
            | Call::DeSerializeFmuState => ANY_BUT_FATAL,
            Call::GetDirectionalDerivative => GET,
            Call::SetRealInputDerivatives => SET_CS,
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
            Call::EnterEventMode | Call::SetTime => SIMULATING_ME,
            Call::NewDiscreteStates | Call::EnterContinuousTimeMode => EVENT_MODE,
            Call::CompletedIntegratorStep | Call::SetContinuousStates => CONTINUOUS_TIME_MODE,
            Call::GetEventIndicators | Call::GetContinuousStates | Call::GetDerivatives => GET_ME,
            Call::GetNominalsOfContinuousStates => {
                INSTANTIATED | SIMULATING_ME | TERMINATED | ERROR
            }
        }
    }
}

/// The FMI 2.0 face of the layer: its state machine; it keeps nothing beside the shared
/// instance, and its serialized states are framed with the bare GUID (the format of every
/// state these FMUs have written).
pub struct Fmi2;

impl Face for Fmi2 {
    type State = State;
    type Call = Call;
    type Data = ();
    type Saved = ();
    const INSTANCE_MAGIC: u64 = INSTANCE_MAGIC;
    const SNAPSHOT_MAGIC: u64 = SNAPSHOT_MAGIC;
    const INITIAL: State = State::Instantiated;
    const FAILED: State = State::Error;

    fn call_name(call: Call) -> &'static str {
        call.name()
    }

    fn allowed(call: Call, state: State) -> bool {
        call.allowed_in(state)
    }

    fn refusal(_: Call, state: State) -> String {
        format!("illegal call sequence: not allowed in state {state:?}")
    }

    fn interface_refusal(call: Call, interface: Interface) -> Option<&'static str> {
        match (interface, call.interface()) {
            (Interface::ModelExchange, Some(Interface::CoSimulation)) => Some(
                "a Co-Simulation function, and this instance was instantiated for Model Exchange",
            ),
            (Interface::CoSimulation, Some(Interface::ModelExchange)) => Some(
                "a Model Exchange function, and this instance was instantiated for Co-Simulation",
            ),
            _ => None,
        }
    }

    fn phase(state: State) -> Phase {
        match state {
            State::Instantiated => Phase::Instantiated,
            State::InitializationMode => Phase::Initialization,
            State::StepComplete | State::EventMode | State::ContinuousTimeMode => Phase::Simulation,
            State::Terminated => Phase::Terminated,
            State::StepFailed | State::StepCanceled | State::Error | State::Fatal => Phase::Failed,
        }
    }

    fn reset(_: &mut ()) {}

    fn save(_: &(), _: State) {}

    /// An FMI 2 state restores the model and the time; the instance stays in its state.
    fn restore(_: &mut (), _: &(), current: State) -> State {
        current
    }

    const OWNER_TAG: &'static str = snapshot::FMI2_TAG;

    fn write_saved(_: &(), _: &mut StateWriter) {}

    fn read_saved(_: &mut StateReader) -> Result<(), String> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::State::*;
    use super::*;

    const STATES: [State; 10] = State::ALL;

    /// The standard's tables of allowed calls (FMI 2.0.4, 4.2.4 and 3.2.3), written out per
    /// function: one letter per state, in the order of [`STATES`] (i: instantiated, n:
    /// initialization mode, c: step complete, f: step failed, a: step canceled, v: event
    /// mode, o: continuous-time mode, t: terminated, e: error, x: fatal), '.' where the call
    /// is not allowed. "step in progress" never occurs.
    const TABLE: [(Call, &str); 41] = [
        (Call::SetDebugLogging, "incfavote."),
        (Call::FreeInstance, "incfavote."),
        (Call::SetupExperiment, "i........."),
        (Call::EnterInitializationMode, "i........."),
        (Call::ExitInitializationMode, ".n........"),
        (Call::Terminate, "..cf.vo..."),
        (Call::Reset, "incfavote."),
        (Call::GetReal, ".ncfavote."),
        (Call::GetInteger, ".ncfavote."),
        (Call::GetBoolean, ".ncfavote."),
        (Call::GetString, ".ncfavote."),
        (Call::SetReal, "inc..vo..."),
        (Call::SetInteger, "inc..v...."),
        (Call::SetBoolean, "inc..v...."),
        (Call::SetString, "inc..v...."),
        (Call::GetFmuState, "incfavote."),
        (Call::SetFmuState, "incfavote."),
        (Call::FreeFmuState, "incfavote."),
        (Call::SerializedFmuStateSize, "incfavote."),
        (Call::SerializeFmuState, "incfavote."),
        (Call::DeSerializeFmuState, "incfavote."),
        (Call::GetDirectionalDerivative, ".ncfavote."),
        (Call::SetRealInputDerivatives, "inc......."),
        (Call::GetRealOutputDerivatives, "..cfa..te."),
        (Call::DoStep, "..c......."),
        (Call::CancelStep, ".........."),
        (Call::GetStatus, "..cf...t.."),
        (Call::GetRealStatus, "..cf...t.."),
        (Call::GetIntegerStatus, "..cf...t.."),
        (Call::GetBooleanStatus, "..cf...t.."),
        (Call::GetStringStatus, "..cf...t.."),
        (Call::EnterEventMode, ".....vo..."),
        (Call::NewDiscreteStates, ".....v...."),
        (Call::EnterContinuousTimeMode, ".....v...."),
        (Call::CompletedIntegratorStep, "......o..."),
        (Call::SetTime, ".....vo..."),
        (Call::SetContinuousStates, "......o..."),
        (Call::GetEventIndicators, ".n...vote."),
        (Call::GetContinuousStates, ".n...vote."),
        (Call::GetDerivatives, ".n...vote."),
        (Call::GetNominalsOfContinuousStates, "i....vote."),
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
                "fmi2GetEventIndicators",
                "fmi2GetContinuousStates",
                "fmi2GetDerivatives",
                "fmi2GetNominalsOfContinuousStates",
            ]
        );
    }
}
