//! The FMI 3.0 Co-Simulation state machine: its states, and for every function the set of
//! states it may be called in (the standard's state machine, as bit masks), beside the FMI 2
//! one in [`crate::fmi::v2::machine`].
//!
//! The states are those of a Co-Simulation FMU without structural parameters: there are none
//! in these models, so Configuration Mode and Reconfiguration Mode cannot be entered
//! (`fmi3EnterConfigurationMode` is refused in every state). Event Mode is reachable only for
//! an FMU that declares `hasEventMode` (one with a sample clock) and an importer that passed
//! `eventModeUsed = fmi3True`. Intermediate Update Mode is never entered
//! (`providesIntermediateUpdate` is false). A call that returns `fmi3Error` leaves the
//! instance in Terminated, as the standard prescribes; the layer keeps that state apart as
//! [`State::Failed`] (same allowed calls) so that getters then show the values as they were.

/// The states of the FMI 3.0 Co-Simulation state machine ("start/end" is the absence of an
/// instance).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    Terminated,
    /// Terminated because a call returned `fmi3Error` (the standard's Terminated state).
    Failed,
    /// Model Exchange only (after the others, so that the tags of saved states stay).
    ContinuousTimeMode,
}

impl State {
    pub const ALL: [State; 7] = [
        State::Instantiated,
        State::InitializationMode,
        State::EventMode,
        State::StepMode,
        State::Terminated,
        State::Failed,
        State::ContinuousTimeMode,
    ];

    /// The state's bit in the masks of [`Call::allowed`].
    pub const fn bit(self) -> u8 {
        1 << (self as u8)
    }

    /// The tag of the state in a serialized FMU state.
    pub fn tag(self) -> u32 {
        self as u32
    }

    pub fn from_tag(tag: u32) -> Option<Self> {
        Self::ALL.get(tag as usize).copied()
    }

    /// The standard's name of the state, for messages.
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "Initialization Mode",
            State::EventMode => "Event Mode",
            State::StepMode => "Step Mode",
            State::Terminated => "Terminated",
            State::Failed => "Terminated (after an fmi3Error)",
            State::ContinuousTimeMode => "Continuous-Time Mode",
        }
    }
}

/// Sets of states, as in the standard's state machine.
mod mask {
    use super::State::*;

    pub const INSTANTIATED: u8 = Instantiated.bit();
    pub const INITIALIZATION_MODE: u8 = InitializationMode.bit();
    pub const EVENT_MODE: u8 = EventMode.bit();
    pub const STEP_MODE: u8 = StepMode.bit();
    /// Model Exchange's Continuous-Time Mode.
    pub const CONTINUOUS_TIME_MODE: u8 = ContinuousTimeMode.bit();
    /// Terminated, however it was entered.
    pub const TERMINATED: u8 = Terminated.bit() | Failed.bit();
    /// The super state "FMU State Settable": every state with an instance.
    pub const ANY: u8 = INSTANTIATED
        | INITIALIZATION_MODE
        | EVENT_MODE
        | STEP_MODE
        | CONTINUOUS_TIME_MODE
        | TERMINATED;
    /// The super state "Initialized".
    pub const INITIALIZED: u8 = EVENT_MODE | STEP_MODE | CONTINUOUS_TIME_MODE;
    pub const GET: u8 = ANY;
    pub const SET: u8 =
        INSTANTIATED | INITIALIZATION_MODE | EVENT_MODE | STEP_MODE | CONTINUOUS_TIME_MODE;
    /// Model Exchange's evaluations of the model equations.
    pub const EVALUATE: u8 = INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED;
    pub const NONE: u8 = 0;
}

/// [`Call::allowed`] of every call, by its position in [`Call::ALL`].
const MASKS: [u8; Call::ALL.len()] = {
    let mut m = [0u8; Call::ALL.len()];
    let mut i = 0;
    while i < m.len() {
        m[i] = Call::ALL[i].allowed();
        i += 1;
    }
    m
};

/// Which interface type a function belongs to, when it is not Co-Simulation or common.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
    ScheduledExecution,
}

crate::fmi::calls! {
    /// Every FMI 3.0 function that takes an instance, in the order of `fmi3Functions.h`.
    Call {
    SetDebugLogging = "fmi3SetDebugLogging",
    FreeInstance = "fmi3FreeInstance",
    EnterInitializationMode = "fmi3EnterInitializationMode",
    ExitInitializationMode = "fmi3ExitInitializationMode",
    EnterEventMode = "fmi3EnterEventMode",
    Terminate = "fmi3Terminate",
    Reset = "fmi3Reset",
    GetFloat32 = "fmi3GetFloat32",
    GetFloat64 = "fmi3GetFloat64",
    GetInt8 = "fmi3GetInt8",
    GetUInt8 = "fmi3GetUInt8",
    GetInt16 = "fmi3GetInt16",
    GetUInt16 = "fmi3GetUInt16",
    GetInt32 = "fmi3GetInt32",
    GetUInt32 = "fmi3GetUInt32",
    GetInt64 = "fmi3GetInt64",
    GetUInt64 = "fmi3GetUInt64",
    GetBoolean = "fmi3GetBoolean",
    GetString = "fmi3GetString",
    GetBinary = "fmi3GetBinary",
    GetClock = "fmi3GetClock",
    SetFloat32 = "fmi3SetFloat32",
    SetFloat64 = "fmi3SetFloat64",
    SetInt8 = "fmi3SetInt8",
    SetUInt8 = "fmi3SetUInt8",
    SetInt16 = "fmi3SetInt16",
    SetUInt16 = "fmi3SetUInt16",
    SetInt32 = "fmi3SetInt32",
    SetUInt32 = "fmi3SetUInt32",
    SetInt64 = "fmi3SetInt64",
    SetUInt64 = "fmi3SetUInt64",
    SetBoolean = "fmi3SetBoolean",
    SetString = "fmi3SetString",
    SetBinary = "fmi3SetBinary",
    SetClock = "fmi3SetClock",
    GetNumberOfVariableDependencies = "fmi3GetNumberOfVariableDependencies",
    GetVariableDependencies = "fmi3GetVariableDependencies",
    GetFmuState = "fmi3GetFMUState",
    SetFmuState = "fmi3SetFMUState",
    FreeFmuState = "fmi3FreeFMUState",
    SerializedFmuStateSize = "fmi3SerializedFMUStateSize",
    SerializeFmuState = "fmi3SerializeFMUState",
    DeserializeFmuState = "fmi3DeserializeFMUState",
    GetDirectionalDerivative = "fmi3GetDirectionalDerivative",
    GetAdjointDerivative = "fmi3GetAdjointDerivative",
    EnterConfigurationMode = "fmi3EnterConfigurationMode",
    ExitConfigurationMode = "fmi3ExitConfigurationMode",
    GetIntervalDecimal = "fmi3GetIntervalDecimal",
    GetIntervalFraction = "fmi3GetIntervalFraction",
    GetShiftDecimal = "fmi3GetShiftDecimal",
    GetShiftFraction = "fmi3GetShiftFraction",
    SetIntervalDecimal = "fmi3SetIntervalDecimal",
    SetIntervalFraction = "fmi3SetIntervalFraction",
    SetShiftDecimal = "fmi3SetShiftDecimal",
    SetShiftFraction = "fmi3SetShiftFraction",
    EvaluateDiscreteStates = "fmi3EvaluateDiscreteStates",
    UpdateDiscreteStates = "fmi3UpdateDiscreteStates",
    EnterContinuousTimeMode = "fmi3EnterContinuousTimeMode",
    CompletedIntegratorStep = "fmi3CompletedIntegratorStep",
    SetTime = "fmi3SetTime",
    SetContinuousStates = "fmi3SetContinuousStates",
    GetContinuousStateDerivatives = "fmi3GetContinuousStateDerivatives",
    GetEventIndicators = "fmi3GetEventIndicators",
    GetContinuousStates = "fmi3GetContinuousStates",
    GetNominalsOfContinuousStates = "fmi3GetNominalsOfContinuousStates",
    GetNumberOfEventIndicators = "fmi3GetNumberOfEventIndicators",
    GetNumberOfContinuousStates = "fmi3GetNumberOfContinuousStates",
    EnterStepMode = "fmi3EnterStepMode",
    GetOutputDerivatives = "fmi3GetOutputDerivatives",
    DoStep = "fmi3DoStep",
    ActivateModelPartition = "fmi3ActivateModelPartition",
    }
}

impl Call {
    /// The interface type of a function that is neither common nor Co-Simulation.
    pub fn interface(self) -> Option<Interface> {
        use Call::*;
        match self {
            EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates
            | GetNumberOfEventIndicators
            | GetNumberOfContinuousStates => Some(Interface::ModelExchange),
            EnterStepMode | GetOutputDerivatives | DoStep => Some(Interface::CoSimulation),
            ActivateModelPartition => Some(Interface::ScheduledExecution),
            _ => None,
        }
    }

    /// Whether the standard allows this call in `state` (a table lookup).
    #[inline]
    pub fn allowed_in(self, state: State) -> bool {
        MASKS[self as usize] & state.bit() != 0
    }

    /// The states in which the standard allows this call of a Co-Simulation or Model
    /// Exchange FMU without structural parameters (FMI 3.0, sections 2.3, 3.2 and 4.2; the
    /// union of both interfaces' rows: a call of the other interface is refused by
    /// [`Interface`], see `Fmi3::interface_refusal`).
    pub const fn allowed(self) -> u8 {
        use Call::*;
        use mask::*;
        match self {
            SetDebugLogging | FreeInstance | Reset => ANY,
            EnterInitializationMode => INSTANTIATED,
            ExitInitializationMode => INITIALIZATION_MODE,
            EnterEventMode => STEP_MODE | CONTINUOUS_TIME_MODE,
            Terminate => INITIALIZED,
            GetFloat32 | GetFloat64 | GetInt8 | GetUInt8 | GetInt16 | GetUInt16 | GetInt32
            | GetUInt32 | GetInt64 | GetUInt64 | GetBoolean | GetString | GetBinary => GET,
            SetFloat32 | SetFloat64 | SetInt8 | SetUInt8 | SetInt16 | SetUInt16 | SetInt32
            | SetUInt32 | SetInt64 | SetUInt64 | SetBoolean | SetString | SetBinary => SET,
            GetClock | SetClock => EVENT_MODE,
            GetNumberOfVariableDependencies | GetVariableDependencies => ANY,
            GetFmuState
            | SetFmuState
            | FreeFmuState
            | SerializedFmuStateSize
            | SerializeFmuState
            | DeserializeFmuState => ANY,
            GetDirectionalDerivative | GetAdjointDerivative => EVALUATE | STEP_MODE,
            // No structural parameters: neither mode exists.
            EnterConfigurationMode | ExitConfigurationMode => NONE,
            GetIntervalDecimal | GetIntervalFraction | GetShiftDecimal | GetShiftFraction => {
                INITIALIZATION_MODE | EVENT_MODE
            }
            SetIntervalDecimal | SetIntervalFraction | SetShiftDecimal | SetShiftFraction => {
                INITIALIZATION_MODE | EVENT_MODE
            }
            EvaluateDiscreteStates | UpdateDiscreteStates => EVENT_MODE,
            EnterStepMode => EVENT_MODE,
            GetOutputDerivatives => STEP_MODE | TERMINATED,
            DoStep => STEP_MODE,
            EnterContinuousTimeMode => EVENT_MODE,
            CompletedIntegratorStep | SetContinuousStates => CONTINUOUS_TIME_MODE,
            SetTime => EVENT_MODE | CONTINUOUS_TIME_MODE,
            GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => EVALUATE,
            GetNumberOfEventIndicators | GetNumberOfContinuousStates => ANY,
            // Scheduled Execution (a test checks that these are exactly its calls).
            ActivateModelPartition => NONE,
        }
    }

    /// Why this call is refused in `state`, or `None` if it is allowed there.
    pub fn refusal(self, state: State) -> Option<String> {
        if self.allowed_in(state) {
            return None;
        }
        Some(match (self.interface(), self) {
            (Some(Interface::ScheduledExecution), _) => {
                "a Scheduled Execution function; these FMUs do not support Scheduled Execution"
                    .into()
            }
            (None, Call::EnterConfigurationMode | Call::ExitConfigurationMode) => {
                "this FMU has no structural parameters, so it has no Configuration Mode".into()
            }
            _ => format!(
                "illegal call sequence: not allowed in state {}",
                state.name()
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::State::*;
    use super::*;

    /// The standard's allowed calls for a Co-Simulation FMU (FMI 3.0: section 2.3 for the
    /// common states, 4.2 for Step Mode), written out per function, one letter per state in
    /// the order of [`State::ALL`] (i: Instantiated, n: Initialization Mode, e: Event Mode,
    /// s: Step Mode, t: Terminated, f: Terminated after an error, o: Continuous-Time Mode),
    /// '.' where not allowed. Model Exchange's rows: FMI 3.0 section 3.2 (as the
    /// Reference-FMUs' masks read it).
    const TABLE: &[(&str, &str)] = &[
        ("fmi3SetDebugLogging", "inestfo"),
        ("fmi3FreeInstance", "inestfo"),
        ("fmi3EnterInitializationMode", "i......"),
        ("fmi3ExitInitializationMode", ".n....."),
        ("fmi3EnterEventMode", "...s..o"),
        ("fmi3Terminate", "..es..o"),
        ("fmi3Reset", "inestfo"),
        ("fmi3GetFloat32", "inestfo"),
        ("fmi3GetFloat64", "inestfo"),
        ("fmi3GetInt8", "inestfo"),
        ("fmi3GetUInt8", "inestfo"),
        ("fmi3GetInt16", "inestfo"),
        ("fmi3GetUInt16", "inestfo"),
        ("fmi3GetInt32", "inestfo"),
        ("fmi3GetUInt32", "inestfo"),
        ("fmi3GetInt64", "inestfo"),
        ("fmi3GetUInt64", "inestfo"),
        ("fmi3GetBoolean", "inestfo"),
        ("fmi3GetString", "inestfo"),
        ("fmi3GetBinary", "inestfo"),
        ("fmi3GetClock", "..e...."),
        ("fmi3SetFloat32", "ines..o"),
        ("fmi3SetFloat64", "ines..o"),
        ("fmi3SetInt8", "ines..o"),
        ("fmi3SetUInt8", "ines..o"),
        ("fmi3SetInt16", "ines..o"),
        ("fmi3SetUInt16", "ines..o"),
        ("fmi3SetInt32", "ines..o"),
        ("fmi3SetUInt32", "ines..o"),
        ("fmi3SetInt64", "ines..o"),
        ("fmi3SetUInt64", "ines..o"),
        ("fmi3SetBoolean", "ines..o"),
        ("fmi3SetString", "ines..o"),
        ("fmi3SetBinary", "ines..o"),
        ("fmi3SetClock", "..e...."),
        ("fmi3GetNumberOfVariableDependencies", "inestfo"),
        ("fmi3GetVariableDependencies", "inestfo"),
        ("fmi3GetFMUState", "inestfo"),
        ("fmi3SetFMUState", "inestfo"),
        ("fmi3FreeFMUState", "inestfo"),
        ("fmi3SerializedFMUStateSize", "inestfo"),
        ("fmi3SerializeFMUState", "inestfo"),
        ("fmi3DeserializeFMUState", "inestfo"),
        ("fmi3GetDirectionalDerivative", ".nestfo"),
        ("fmi3GetAdjointDerivative", ".nestfo"),
        ("fmi3EnterConfigurationMode", "......."),
        ("fmi3ExitConfigurationMode", "......."),
        ("fmi3GetIntervalDecimal", ".ne...."),
        ("fmi3GetIntervalFraction", ".ne...."),
        ("fmi3GetShiftDecimal", ".ne...."),
        ("fmi3GetShiftFraction", ".ne...."),
        ("fmi3SetIntervalDecimal", ".ne...."),
        ("fmi3SetIntervalFraction", ".ne...."),
        ("fmi3SetShiftDecimal", ".ne...."),
        ("fmi3SetShiftFraction", ".ne...."),
        ("fmi3EvaluateDiscreteStates", "..e...."),
        ("fmi3UpdateDiscreteStates", "..e...."),
        ("fmi3EnterContinuousTimeMode", "..e...."),
        ("fmi3CompletedIntegratorStep", "......o"),
        ("fmi3SetTime", "..e...o"),
        ("fmi3SetContinuousStates", "......o"),
        ("fmi3GetContinuousStateDerivatives", ".ne.tfo"),
        ("fmi3GetEventIndicators", ".ne.tfo"),
        ("fmi3GetContinuousStates", ".ne.tfo"),
        ("fmi3GetNominalsOfContinuousStates", ".ne.tfo"),
        ("fmi3GetNumberOfEventIndicators", "inestfo"),
        ("fmi3GetNumberOfContinuousStates", "inestfo"),
        ("fmi3EnterStepMode", "..e...."),
        ("fmi3GetOutputDerivatives", "...stf."),
        ("fmi3DoStep", "...s..."),
        ("fmi3ActivateModelPartition", "......."),
    ];

    #[test]
    fn scheduled_execution_is_allowed_nowhere() {
        for call in Call::ALL {
            if call.interface() == Some(Interface::ScheduledExecution) {
                assert_eq!(call.allowed(), 0, "{}", call.name());
            }
        }
    }

    #[test]
    fn the_masks_are_the_standards_table() {
        let names: Vec<&str> = Call::ALL.iter().map(|c| c.name()).collect();
        let rows: Vec<&str> = TABLE.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, rows, "one row per call, in order");
        for (call, (_, row)) in Call::ALL.iter().zip(TABLE) {
            for (state, cell) in State::ALL.iter().zip(row.chars()) {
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
    fn the_mask_table_is_indexed_by_the_calls_discriminant() {
        for (i, c) in Call::ALL.iter().enumerate() {
            assert_eq!(*c as usize, i);
            assert_eq!(MASKS[i], c.allowed());
        }
    }

    #[test]
    fn each_state_has_its_own_bit_and_a_tag_that_reads_back() {
        for (i, a) in State::ALL.iter().enumerate() {
            assert_eq!(State::from_tag(a.tag()), Some(*a));
            for b in &State::ALL[i + 1..] {
                assert_eq!(a.bit() & b.bit(), 0, "{a:?} and {b:?}");
            }
        }
        assert_eq!(State::from_tag(7), None);
    }

    #[test]
    fn refusals_say_why() {
        assert!(
            Call::SetTime
                .refusal(StepMode)
                .unwrap()
                .contains("not allowed in state Step Mode")
        );
        assert!(
            Call::ActivateModelPartition
                .refusal(StepMode)
                .unwrap()
                .contains("Scheduled Execution")
        );
        assert!(
            Call::EnterConfigurationMode
                .refusal(Instantiated)
                .unwrap()
                .contains("structural parameters")
        );
        assert!(
            Call::DoStep
                .refusal(Instantiated)
                .unwrap()
                .contains("illegal call sequence: not allowed in state Instantiated")
        );
        assert_eq!(Call::DoStep.refusal(StepMode), None);
        // After an error, what Terminated allows.
        for c in Call::ALL {
            assert_eq!(
                c.allowed_in(Failed),
                c.allowed_in(Terminated),
                "{}",
                c.name()
            );
        }
    }
}
