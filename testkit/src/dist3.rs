//! The built FMI 3.0 FMUs (`dist/fmi3/<id>.fmu`): importing them with the `fmi` crate, and
//! loading a binary's 75 FMI 3 exports with their header types.

use std::path::{Path, PathBuf};

use fmi::fmi3::import::Fmi3Import;
use fmi::traits::FmiImport;
use fmi_sys::fmi3::*;

use crate::dist::{exports, fmu_path, import_any, shared_lib_of};

/// `<dist>/fmi3/<id>.fmu`; panics (fails the test) if it is missing.
pub fn fmu3_path(id: &str) -> PathBuf {
    fmu_path(&format!("fmi3/{id}"))
}

/// Imports (extracts) `<dist>/fmi3/<id>.fmu` into a folder of its own.
pub fn import3(id: &str) -> Fmi3Import {
    import3_path(&fmu3_path(id))
}

/// Imports the FMI 3 FMU archive at `fmu`.
pub fn import3_path(fmu: &Path) -> Fmi3Import {
    import_any(fmu)
}

/// The extracted `binaries/x86_64-linux/<id>.so` of an imported FMI 3 FMU.
pub fn shared_lib3(imp: &Fmi3Import, id: &str) -> PathBuf {
    shared_lib_of(imp, id)
}

/// The resources folder of an imported FMU as FMI 3 passes it: an absolute path with a
/// trailing separator.
pub fn resource_path3(imp: &Fmi3Import) -> String {
    format!("{}/", imp.archive_path().join("resources").display())
}

exports! {
    Api3 ("3.0") from Fmi3Import, via import3, shared_lib3;
    SYMBOLS3:
    get_version: fmi3GetVersionTYPE = "fmi3GetVersion",
    set_debug_logging: fmi3SetDebugLoggingTYPE = "fmi3SetDebugLogging",
    instantiate_me: fmi3InstantiateModelExchangeTYPE = "fmi3InstantiateModelExchange",
    instantiate_cs: fmi3InstantiateCoSimulationTYPE = "fmi3InstantiateCoSimulation",
    instantiate_se: fmi3InstantiateScheduledExecutionTYPE = "fmi3InstantiateScheduledExecution",
    free_instance: fmi3FreeInstanceTYPE = "fmi3FreeInstance",
    enter_init: fmi3EnterInitializationModeTYPE = "fmi3EnterInitializationMode",
    exit_init: fmi3ExitInitializationModeTYPE = "fmi3ExitInitializationMode",
    enter_event_mode: fmi3EnterEventModeTYPE = "fmi3EnterEventMode",
    terminate: fmi3TerminateTYPE = "fmi3Terminate",
    reset: fmi3ResetTYPE = "fmi3Reset",
    get_float32: fmi3GetFloat32TYPE = "fmi3GetFloat32",
    get_float64: fmi3GetFloat64TYPE = "fmi3GetFloat64",
    get_int8: fmi3GetInt8TYPE = "fmi3GetInt8",
    get_uint8: fmi3GetUInt8TYPE = "fmi3GetUInt8",
    get_int16: fmi3GetInt16TYPE = "fmi3GetInt16",
    get_uint16: fmi3GetUInt16TYPE = "fmi3GetUInt16",
    get_int32: fmi3GetInt32TYPE = "fmi3GetInt32",
    get_uint32: fmi3GetUInt32TYPE = "fmi3GetUInt32",
    get_int64: fmi3GetInt64TYPE = "fmi3GetInt64",
    get_uint64: fmi3GetUInt64TYPE = "fmi3GetUInt64",
    get_boolean: fmi3GetBooleanTYPE = "fmi3GetBoolean",
    get_string: fmi3GetStringTYPE = "fmi3GetString",
    get_binary: fmi3GetBinaryTYPE = "fmi3GetBinary",
    get_clock: fmi3GetClockTYPE = "fmi3GetClock",
    set_float32: fmi3SetFloat32TYPE = "fmi3SetFloat32",
    set_float64: fmi3SetFloat64TYPE = "fmi3SetFloat64",
    set_int8: fmi3SetInt8TYPE = "fmi3SetInt8",
    set_uint8: fmi3SetUInt8TYPE = "fmi3SetUInt8",
    set_int16: fmi3SetInt16TYPE = "fmi3SetInt16",
    set_uint16: fmi3SetUInt16TYPE = "fmi3SetUInt16",
    set_int32: fmi3SetInt32TYPE = "fmi3SetInt32",
    set_uint32: fmi3SetUInt32TYPE = "fmi3SetUInt32",
    set_int64: fmi3SetInt64TYPE = "fmi3SetInt64",
    set_uint64: fmi3SetUInt64TYPE = "fmi3SetUInt64",
    set_boolean: fmi3SetBooleanTYPE = "fmi3SetBoolean",
    set_string: fmi3SetStringTYPE = "fmi3SetString",
    set_binary: fmi3SetBinaryTYPE = "fmi3SetBinary",
    set_clock: fmi3SetClockTYPE = "fmi3SetClock",
    get_number_of_variable_dependencies: fmi3GetNumberOfVariableDependenciesTYPE = "fmi3GetNumberOfVariableDependencies",
    get_variable_dependencies: fmi3GetVariableDependenciesTYPE = "fmi3GetVariableDependencies",
    get_fmu_state: fmi3GetFMUStateTYPE = "fmi3GetFMUState",
    set_fmu_state: fmi3SetFMUStateTYPE = "fmi3SetFMUState",
    free_fmu_state: fmi3FreeFMUStateTYPE = "fmi3FreeFMUState",
    serialized_size: fmi3SerializedFMUStateSizeTYPE = "fmi3SerializedFMUStateSize",
    serialize: fmi3SerializeFMUStateTYPE = "fmi3SerializeFMUState",
    deserialize: fmi3DeserializeFMUStateTYPE = "fmi3DeserializeFMUState",
    get_directional_derivative: fmi3GetDirectionalDerivativeTYPE = "fmi3GetDirectionalDerivative",
    get_adjoint_derivative: fmi3GetAdjointDerivativeTYPE = "fmi3GetAdjointDerivative",
    enter_configuration_mode: fmi3EnterConfigurationModeTYPE = "fmi3EnterConfigurationMode",
    exit_configuration_mode: fmi3ExitConfigurationModeTYPE = "fmi3ExitConfigurationMode",
    get_interval_decimal: fmi3GetIntervalDecimalTYPE = "fmi3GetIntervalDecimal",
    get_interval_fraction: fmi3GetIntervalFractionTYPE = "fmi3GetIntervalFraction",
    get_shift_decimal: fmi3GetShiftDecimalTYPE = "fmi3GetShiftDecimal",
    get_shift_fraction: fmi3GetShiftFractionTYPE = "fmi3GetShiftFraction",
    set_interval_decimal: fmi3SetIntervalDecimalTYPE = "fmi3SetIntervalDecimal",
    set_interval_fraction: fmi3SetIntervalFractionTYPE = "fmi3SetIntervalFraction",
    set_shift_decimal: fmi3SetShiftDecimalTYPE = "fmi3SetShiftDecimal",
    set_shift_fraction: fmi3SetShiftFractionTYPE = "fmi3SetShiftFraction",
    evaluate_discrete_states: fmi3EvaluateDiscreteStatesTYPE = "fmi3EvaluateDiscreteStates",
    update_discrete_states: fmi3UpdateDiscreteStatesTYPE = "fmi3UpdateDiscreteStates",
    enter_continuous_time_mode: fmi3EnterContinuousTimeModeTYPE = "fmi3EnterContinuousTimeMode",
    completed_integrator_step: fmi3CompletedIntegratorStepTYPE = "fmi3CompletedIntegratorStep",
    set_time: fmi3SetTimeTYPE = "fmi3SetTime",
    set_continuous_states: fmi3SetContinuousStatesTYPE = "fmi3SetContinuousStates",
    get_continuous_state_derivatives: fmi3GetContinuousStateDerivativesTYPE = "fmi3GetContinuousStateDerivatives",
    get_event_indicators: fmi3GetEventIndicatorsTYPE = "fmi3GetEventIndicators",
    get_continuous_states: fmi3GetContinuousStatesTYPE = "fmi3GetContinuousStates",
    get_nominals_of_continuous_states: fmi3GetNominalsOfContinuousStatesTYPE = "fmi3GetNominalsOfContinuousStates",
    get_number_of_event_indicators: fmi3GetNumberOfEventIndicatorsTYPE = "fmi3GetNumberOfEventIndicators",
    get_number_of_continuous_states: fmi3GetNumberOfContinuousStatesTYPE = "fmi3GetNumberOfContinuousStates",
    enter_step_mode: fmi3EnterStepModeTYPE = "fmi3EnterStepMode",
    get_output_derivatives: fmi3GetOutputDerivativesTYPE = "fmi3GetOutputDerivatives",
    do_step: fmi3DoStepTYPE = "fmi3DoStep",
    activate_model_partition: fmi3ActivateModelPartitionTYPE = "fmi3ActivateModelPartition",
}
