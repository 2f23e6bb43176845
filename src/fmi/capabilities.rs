//! What the FMUs of this layer can do, written once: the `<CoSimulation>` attributes of every
//! modelDescription are generated from [`CAPABILITIES`], and the calls obey the same flags.

/// The FMI 2.0 Co-Simulation capability flags.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    pub needs_execution_tool: bool,
    /// Any positive step, changing from step to step.
    pub can_handle_variable_communication_step_size: bool,
    /// `fmi2SetRealInputDerivatives` is supported.
    pub can_interpolate_inputs: bool,
    /// Highest order `fmi2GetRealOutputDerivatives` provides (0: none).
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    /// `fmi2GetFMUstate`, `fmi2SetFMUstate` and `fmi2FreeFMUstate` are supported.
    pub can_get_and_set_fmu_state: bool,
    /// The serialization functions are supported.
    pub can_serialize_fmu_state: bool,
    /// `fmi2GetDirectionalDerivative` is supported.
    pub provides_directional_derivative: bool,
}

/// The capabilities of every FMU of this layer.
pub const CAPABILITIES: Capabilities = Capabilities {
    needs_execution_tool: false,
    can_handle_variable_communication_step_size: true,
    can_interpolate_inputs: false,
    max_output_derivative_order: 0,
    can_run_asynchronuously: false,
    can_be_instantiated_only_once_per_process: false,
    can_not_use_memory_management_functions: true,
    can_get_and_set_fmu_state: true,
    can_serialize_fmu_state: true,
    provides_directional_derivative: false,
};

impl Capabilities {
    /// The `<CoSimulation>` attributes after `modelIdentifier`, in the order written.
    pub fn attributes(&self) -> [(&'static str, String); 10] {
        [
            ("needsExecutionTool", self.needs_execution_tool.to_string()),
            (
                "canHandleVariableCommunicationStepSize",
                self.can_handle_variable_communication_step_size.to_string(),
            ),
            (
                "canInterpolateInputs",
                self.can_interpolate_inputs.to_string(),
            ),
            (
                "maxOutputDerivativeOrder",
                self.max_output_derivative_order.to_string(),
            ),
            (
                "canRunAsynchronuously",
                self.can_run_asynchronuously.to_string(),
            ),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                self.can_be_instantiated_only_once_per_process.to_string(),
            ),
            (
                "canNotUseMemoryManagementFunctions",
                self.can_not_use_memory_management_functions.to_string(),
            ),
            (
                "canGetAndSetFMUstate",
                self.can_get_and_set_fmu_state.to_string(),
            ),
            (
                "canSerializeFMUstate",
                self.can_serialize_fmu_state.to_string(),
            ),
            (
                "providesDirectionalDerivative",
                self.provides_directional_derivative.to_string(),
            ),
        ]
    }

    /// These capabilities for a model with continuous states (`continuous`): such a model
    /// provides directional derivatives, which the Model Exchange face requires of it.
    pub const fn for_model(self, continuous: bool) -> Self {
        Self {
            provides_directional_derivative: continuous,
            ..self
        }
    }

    /// The FMI 2.0 `<ModelExchange>` element of model `identifier` (a model with continuous
    /// states; the same binary and identifier as its `<CoSimulation>`).
    pub fn model_exchange_element(&self, identifier: &str) -> String {
        let attrs: [(&str, String); 7] = [
            ("needsExecutionTool", self.needs_execution_tool.to_string()),
            // The model does nothing at an accepted step that an importer may skip: the stop
            // contacts are counted there.
            ("completedIntegratorStepNotNeeded", "false".to_string()),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                self.can_be_instantiated_only_once_per_process.to_string(),
            ),
            (
                "canNotUseMemoryManagementFunctions",
                self.can_not_use_memory_management_functions.to_string(),
            ),
            (
                "canGetAndSetFMUstate",
                self.can_get_and_set_fmu_state.to_string(),
            ),
            (
                "canSerializeFMUstate",
                self.can_serialize_fmu_state.to_string(),
            ),
            (
                "providesDirectionalDerivative",
                self.provides_directional_derivative.to_string(),
            ),
        ];
        let attrs: String = attrs
            .iter()
            .map(|(name, value)| format!(" {name}=\"{value}\""))
            .collect();
        format!("<ModelExchange modelIdentifier=\"{identifier}\"{attrs}/>")
    }

    /// The `<CoSimulation>` element of model `identifier`.
    pub fn co_simulation_element(&self, identifier: &str) -> String {
        let attrs: String = self
            .attributes()
            .iter()
            .map(|(name, value)| format!(" {name}=\"{value}\""))
            .collect();
        format!("<CoSimulation modelIdentifier=\"{identifier}\"{attrs}/>")
    }
}

/// The FMI 3.0 Co-Simulation flags that FMI 2.0 has not (the others are [`CAPABILITIES`]'s).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities3 {
    /// `fmi3GetAdjointDerivative` is supported.
    pub provides_adjoint_derivatives: bool,
    /// `fmi3GetNumberOfVariableDependencies` and `fmi3GetVariableDependencies` are supported.
    pub provides_per_element_dependencies: bool,
    /// The FMU calls the intermediate-update callback.
    pub provides_intermediate_update: bool,
    pub might_return_early_from_do_step: bool,
    pub can_return_early_after_intermediate_update: bool,
    /// `fmi3EvaluateDiscreteStates` is supported.
    pub provides_evaluate_discrete_states: bool,
    /// The fraction variants of the clock functions are supported.
    pub supports_fraction: bool,
}

/// The FMI 3.0 capabilities of every FMU of this layer.
pub const CAPABILITIES3: Capabilities3 = Capabilities3 {
    provides_adjoint_derivatives: false,
    provides_per_element_dependencies: false,
    provides_intermediate_update: false,
    might_return_early_from_do_step: false,
    can_return_early_after_intermediate_update: false,
    provides_evaluate_discrete_states: false,
    supports_fraction: false,
};

impl Capabilities3 {
    /// The flags of a model with continuous states (`continuous`): directional and adjoint
    /// derivatives of its state derivatives and outputs.
    pub const fn for_model(self, continuous: bool) -> Self {
        Self {
            provides_adjoint_derivatives: continuous,
            ..self
        }
    }

    /// The FMI 3.0 `<ModelExchange>` element of model `identifier` (a model with continuous
    /// states; the same binary and identifier as its `<CoSimulation>`).
    pub fn model_exchange_element(&self, identifier: &str) -> String {
        let c = &CAPABILITIES.for_model(true);
        let attrs: [(&str, String); 9] = [
            ("needsExecutionTool", c.needs_execution_tool.to_string()),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                c.can_be_instantiated_only_once_per_process.to_string(),
            ),
            (
                "canGetAndSetFMUState",
                c.can_get_and_set_fmu_state.to_string(),
            ),
            (
                "canSerializeFMUState",
                c.can_serialize_fmu_state.to_string(),
            ),
            (
                "providesDirectionalDerivatives",
                c.provides_directional_derivative.to_string(),
            ),
            (
                "providesAdjointDerivatives",
                self.for_model(true)
                    .provides_adjoint_derivatives
                    .to_string(),
            ),
            (
                "providesPerElementDependencies",
                self.provides_per_element_dependencies.to_string(),
            ),
            // The stop contacts are counted at an accepted step.
            ("needsCompletedIntegratorStep", "true".to_string()),
            (
                "providesEvaluateDiscreteStates",
                self.provides_evaluate_discrete_states.to_string(),
            ),
        ];
        let attrs: String = attrs
            .iter()
            .map(|(name, value)| format!(" {name}=\"{value}\""))
            .collect();
        format!("<ModelExchange modelIdentifier=\"{identifier}\"{attrs}/>")
    }

    /// The FMI 3.0 `<CoSimulation>` element of model `identifier`; `has_event_mode` for a
    /// model with a sample clock; `continuous` for one with continuous states (whose
    /// Co-Simulation instances give directional and adjoint derivatives too).
    pub fn co_simulation_element(
        &self,
        identifier: &str,
        has_event_mode: bool,
        continuous: bool,
    ) -> String {
        let c = &CAPABILITIES.for_model(continuous);
        let this = self.for_model(continuous);
        let attrs: [(&str, String); 14] = [
            ("needsExecutionTool", c.needs_execution_tool.to_string()),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                c.can_be_instantiated_only_once_per_process.to_string(),
            ),
            (
                "canGetAndSetFMUState",
                c.can_get_and_set_fmu_state.to_string(),
            ),
            (
                "canSerializeFMUState",
                c.can_serialize_fmu_state.to_string(),
            ),
            (
                "providesDirectionalDerivatives",
                c.provides_directional_derivative.to_string(),
            ),
            (
                "providesAdjointDerivatives",
                this.provides_adjoint_derivatives.to_string(),
            ),
            (
                "providesPerElementDependencies",
                self.provides_per_element_dependencies.to_string(),
            ),
            (
                "canHandleVariableCommunicationStepSize",
                c.can_handle_variable_communication_step_size.to_string(),
            ),
            (
                "maxOutputDerivativeOrder",
                c.max_output_derivative_order.to_string(),
            ),
            (
                "providesIntermediateUpdate",
                self.provides_intermediate_update.to_string(),
            ),
            (
                "mightReturnEarlyFromDoStep",
                self.might_return_early_from_do_step.to_string(),
            ),
            (
                "canReturnEarlyAfterIntermediateUpdate",
                self.can_return_early_after_intermediate_update.to_string(),
            ),
            ("hasEventMode", has_event_mode.to_string()),
            (
                "providesEvaluateDiscreteStates",
                self.provides_evaluate_discrete_states.to_string(),
            ),
        ];
        let attrs: String = attrs
            .iter()
            .map(|(name, value)| format!(" {name}=\"{value}\""))
            .collect();
        format!("<CoSimulation modelIdentifier=\"{identifier}\"{attrs}/>")
    }
}

// As for FMI 2: these flags are the layer's design (no intermediate update, no early return,
// no per-element dependencies, no fraction clocks; adjoint derivatives only for a model with
// continuous states, `Capabilities3::for_model`); the calls answer with `unsupported`.
const _: () = assert!(
    !CAPABILITIES3.provides_adjoint_derivatives
        && !CAPABILITIES3.provides_per_element_dependencies
        && !CAPABILITIES3.provides_intermediate_update
        && !CAPABILITIES3.might_return_early_from_do_step
        && !CAPABILITIES3.can_return_early_after_intermediate_update
        && !CAPABILITIES3.provides_evaluate_discrete_states
        && !CAPABILITIES3.supports_fraction
);

/// Why a call needing a capability the FMUs lack fails.
pub fn unsupported(flag: &str, value: impl std::fmt::Display) -> String {
    format!("not supported ({flag} is {value})")
}

// Flags whose behaviour is not a branch in the calls but the layer's design; changing one
// needs code, so the build stops here first. `fmi2DoStep` takes any positive step; there is
// no process-wide state, and memory comes from Rust's allocator; steps are synchronous
// (`fmi2CancelStep` is allowed in no state); there is no input interpolation and no output
// derivative (those calls answer with `unsupported`), and directional derivatives only for a
// model with continuous states (`Capabilities::for_model`).
const _: () = assert!(
    CAPABILITIES.can_handle_variable_communication_step_size
        && !CAPABILITIES.can_be_instantiated_only_once_per_process
        && CAPABILITIES.can_not_use_memory_management_functions
        && !CAPABILITIES.needs_execution_tool
        && !CAPABILITIES.can_run_asynchronuously
        && !CAPABILITIES.can_interpolate_inputs
        && CAPABILITIES.max_output_derivative_order == 0
        && !CAPABILITIES.provides_directional_derivative
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_element_lists_every_flag_in_the_standard_order() {
        assert_eq!(
            CAPABILITIES.co_simulation_element("M"),
            "<CoSimulation modelIdentifier=\"M\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"/>"
        );
    }
}
