//! The exports of the two FMI faces, each as its header declares it: one table per face, in
//! one declaration. Each entry names the header's function-pointer type; the C name is that
//! type's name without `TYPE` (the headers name every one so), so it is written once.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi3::import::Fmi3Import;
use fmi_sys::fmi2::*;
use fmi_sys::fmi3::*;

use crate::dist::{import, shared_lib};
use crate::dist3::{import3, shared_lib3};

/// The function type inside a header's `Option<fn>` type alias.
pub trait FnType {
    type F: Copy;
}
impl<F: Copy> FnType for Option<F> {
    type F = F;
}

/// The C name of the function a header's type alias `<name>TYPE` declares.
const fn c_name(type_alias: &'static str) -> &'static str {
    let (name, suffix) = type_alias.split_at(type_alias.len() - 4);
    assert!(
        matches!(suffix.as_bytes(), b"TYPE"),
        "a header's function type is named <function>TYPE"
    );
    name
}

/// Declares, for each face, the struct of typed function pointers, the names it looks up and
/// the loader.
macro_rules! exports {
    ($(
        $api:ident ($header:literal) from $import:ty, via $import_fn:path, $lib_fn:path;
        $symbols:ident: [$($field:ident: $ty:ident,)*]
    )*) => {$(
        #[doc = concat!("The exports of one loaded copy of an FMU binary, each with the type the \
            FMI ", $header, " header declares (fmi-sys); [`", stringify!($symbols), "`] names them.")]
        pub struct $api {
            /// The loaded library (None for the crate's own functions, linked in).
            _lib: Option<libloading::Library>,
            /// The extracted archive the library was loaded from (removed on drop, after
            /// the library is unloaded).
            pub fmu: Option<$import>,
            $(pub $field: <$ty as FnType>::F,)*
        }

        #[doc = concat!("The names [`", stringify!($api), "`] looks up, in the header's order.")]
        pub const $symbols: &[&str] = &[$(c_name(stringify!($ty))),*];

        impl $api {
            /// Loads the shared library at `path`; panics if it or one of the exports is
            /// missing.
            pub fn open(path: &std::path::Path) -> $api {
                Self::load(None, path)
            }

            /// Extracts the dist FMU `id` into a folder of its own and loads its binary;
            /// panics (fails the test) if the FMU is missing. Each call loads another copy
            /// under another file name.
            pub fn from_dist(id: &str) -> $api {
                let imp = $import_fn(id);
                let so = $lib_fn(&imp, id);
                Self::load(Some(imp), &so)
            }

            fn load(fmu: Option<$import>, path: &std::path::Path) -> $api {
                // SAFETY: loading an FMU binary runs its initializers (Rust's own, for ours);
                // each symbol is read with the exact type the face's header declares.
                unsafe {
                    let lib = libloading::Library::new(path)
                        .unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()));
                    $(let $field = {
                        const NAME: &str = c_name(stringify!($ty));
                        *lib.get::<<$ty as FnType>::F>(NAME.as_bytes())
                            .unwrap_or_else(|e| panic!("{NAME} is not exported: {e}"))
                    };)*
                    $api { _lib: Some(lib), fmu, $($field,)* }
                }
            }
        }
    )*};
}

exports! {
    Api ("2.0") from Fmi2Import, via import, shared_lib;
    SYMBOLS: [
        get_types_platform: fmi2GetTypesPlatformTYPE,
        get_version: fmi2GetVersionTYPE,
        set_debug_logging: fmi2SetDebugLoggingTYPE,
        instantiate: fmi2InstantiateTYPE,
        free_instance: fmi2FreeInstanceTYPE,
        setup_experiment: fmi2SetupExperimentTYPE,
        enter_init: fmi2EnterInitializationModeTYPE,
        exit_init: fmi2ExitInitializationModeTYPE,
        terminate: fmi2TerminateTYPE,
        reset: fmi2ResetTYPE,
        get_real: fmi2GetRealTYPE,
        get_integer: fmi2GetIntegerTYPE,
        get_boolean: fmi2GetBooleanTYPE,
        get_string: fmi2GetStringTYPE,
        set_real: fmi2SetRealTYPE,
        set_integer: fmi2SetIntegerTYPE,
        set_boolean: fmi2SetBooleanTYPE,
        set_string: fmi2SetStringTYPE,
        get_fmu_state: fmi2GetFMUstateTYPE,
        set_fmu_state: fmi2SetFMUstateTYPE,
        free_fmu_state: fmi2FreeFMUstateTYPE,
        serialized_size: fmi2SerializedFMUstateSizeTYPE,
        serialize: fmi2SerializeFMUstateTYPE,
        deserialize: fmi2DeSerializeFMUstateTYPE,
        get_directional_derivative: fmi2GetDirectionalDerivativeTYPE,
        set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE,
        get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE,
        do_step: fmi2DoStepTYPE,
        cancel_step: fmi2CancelStepTYPE,
        get_status: fmi2GetStatusTYPE,
        get_real_status: fmi2GetRealStatusTYPE,
        get_integer_status: fmi2GetIntegerStatusTYPE,
        get_boolean_status: fmi2GetBooleanStatusTYPE,
        get_string_status: fmi2GetStringStatusTYPE,
        enter_event_mode: fmi2EnterEventModeTYPE,
        new_discrete_states: fmi2NewDiscreteStatesTYPE,
        enter_continuous_time_mode: fmi2EnterContinuousTimeModeTYPE,
        completed_integrator_step: fmi2CompletedIntegratorStepTYPE,
        set_time: fmi2SetTimeTYPE,
        set_continuous_states: fmi2SetContinuousStatesTYPE,
        get_event_indicators: fmi2GetEventIndicatorsTYPE,
        get_continuous_states: fmi2GetContinuousStatesTYPE,
        get_derivatives: fmi2GetDerivativesTYPE,
        get_nominals: fmi2GetNominalsOfContinuousStatesTYPE,
    ]

    Api3 ("3.0") from Fmi3Import, via import3, shared_lib3;
    SYMBOLS3: [
        get_version: fmi3GetVersionTYPE,
        set_debug_logging: fmi3SetDebugLoggingTYPE,
        instantiate_me: fmi3InstantiateModelExchangeTYPE,
        instantiate_cs: fmi3InstantiateCoSimulationTYPE,
        instantiate_se: fmi3InstantiateScheduledExecutionTYPE,
        free_instance: fmi3FreeInstanceTYPE,
        enter_init: fmi3EnterInitializationModeTYPE,
        exit_init: fmi3ExitInitializationModeTYPE,
        enter_event_mode: fmi3EnterEventModeTYPE,
        terminate: fmi3TerminateTYPE,
        reset: fmi3ResetTYPE,
        get_float32: fmi3GetFloat32TYPE,
        get_float64: fmi3GetFloat64TYPE,
        get_int8: fmi3GetInt8TYPE,
        get_uint8: fmi3GetUInt8TYPE,
        get_int16: fmi3GetInt16TYPE,
        get_uint16: fmi3GetUInt16TYPE,
        get_int32: fmi3GetInt32TYPE,
        get_uint32: fmi3GetUInt32TYPE,
        get_int64: fmi3GetInt64TYPE,
        get_uint64: fmi3GetUInt64TYPE,
        get_boolean: fmi3GetBooleanTYPE,
        get_string: fmi3GetStringTYPE,
        get_binary: fmi3GetBinaryTYPE,
        get_clock: fmi3GetClockTYPE,
        set_float32: fmi3SetFloat32TYPE,
        set_float64: fmi3SetFloat64TYPE,
        set_int8: fmi3SetInt8TYPE,
        set_uint8: fmi3SetUInt8TYPE,
        set_int16: fmi3SetInt16TYPE,
        set_uint16: fmi3SetUInt16TYPE,
        set_int32: fmi3SetInt32TYPE,
        set_uint32: fmi3SetUInt32TYPE,
        set_int64: fmi3SetInt64TYPE,
        set_uint64: fmi3SetUInt64TYPE,
        set_boolean: fmi3SetBooleanTYPE,
        set_string: fmi3SetStringTYPE,
        set_binary: fmi3SetBinaryTYPE,
        set_clock: fmi3SetClockTYPE,
        get_number_of_variable_dependencies: fmi3GetNumberOfVariableDependenciesTYPE,
        get_variable_dependencies: fmi3GetVariableDependenciesTYPE,
        get_fmu_state: fmi3GetFMUStateTYPE,
        set_fmu_state: fmi3SetFMUStateTYPE,
        free_fmu_state: fmi3FreeFMUStateTYPE,
        serialized_size: fmi3SerializedFMUStateSizeTYPE,
        serialize: fmi3SerializeFMUStateTYPE,
        deserialize: fmi3DeserializeFMUStateTYPE,
        get_directional_derivative: fmi3GetDirectionalDerivativeTYPE,
        get_adjoint_derivative: fmi3GetAdjointDerivativeTYPE,
        enter_configuration_mode: fmi3EnterConfigurationModeTYPE,
        exit_configuration_mode: fmi3ExitConfigurationModeTYPE,
        get_interval_decimal: fmi3GetIntervalDecimalTYPE,
        get_interval_fraction: fmi3GetIntervalFractionTYPE,
        get_shift_decimal: fmi3GetShiftDecimalTYPE,
        get_shift_fraction: fmi3GetShiftFractionTYPE,
        set_interval_decimal: fmi3SetIntervalDecimalTYPE,
        set_interval_fraction: fmi3SetIntervalFractionTYPE,
        set_shift_decimal: fmi3SetShiftDecimalTYPE,
        set_shift_fraction: fmi3SetShiftFractionTYPE,
        evaluate_discrete_states: fmi3EvaluateDiscreteStatesTYPE,
        update_discrete_states: fmi3UpdateDiscreteStatesTYPE,
        enter_continuous_time_mode: fmi3EnterContinuousTimeModeTYPE,
        completed_integrator_step: fmi3CompletedIntegratorStepTYPE,
        set_time: fmi3SetTimeTYPE,
        set_continuous_states: fmi3SetContinuousStatesTYPE,
        get_continuous_state_derivatives: fmi3GetContinuousStateDerivativesTYPE,
        get_event_indicators: fmi3GetEventIndicatorsTYPE,
        get_continuous_states: fmi3GetContinuousStatesTYPE,
        get_nominals_of_continuous_states: fmi3GetNominalsOfContinuousStatesTYPE,
        get_number_of_event_indicators: fmi3GetNumberOfEventIndicatorsTYPE,
        get_number_of_continuous_states: fmi3GetNumberOfContinuousStatesTYPE,
        enter_step_mode: fmi3EnterStepModeTYPE,
        get_output_derivatives: fmi3GetOutputDerivativesTYPE,
        do_step: fmi3DoStepTYPE,
        activate_model_partition: fmi3ActivateModelPartitionTYPE,
    ]
}

impl Api {
    /// The crate's own FMI 2 functions, linked into this binary (the crate is also an rlib):
    /// the calls run in-process, so the binary's `#[global_allocator]` sees their
    /// allocations (the zero-allocation tests).
    pub fn in_process() -> Api {
        use astsmc_fmu::fmi::v2::ffi as f;
        Api {
            _lib: None,
            fmu: None,
            instantiate: astsmc_fmu::fmi2Instantiate,
            get_types_platform: f::fmi2GetTypesPlatform,
            get_version: f::fmi2GetVersion,
            set_debug_logging: f::fmi2SetDebugLogging,
            free_instance: f::fmi2FreeInstance,
            setup_experiment: f::fmi2SetupExperiment,
            enter_init: f::fmi2EnterInitializationMode,
            exit_init: f::fmi2ExitInitializationMode,
            terminate: f::fmi2Terminate,
            reset: f::fmi2Reset,
            get_real: f::fmi2GetReal,
            get_integer: f::fmi2GetInteger,
            get_boolean: f::fmi2GetBoolean,
            get_string: f::fmi2GetString,
            set_real: f::fmi2SetReal,
            set_integer: f::fmi2SetInteger,
            set_boolean: f::fmi2SetBoolean,
            set_string: f::fmi2SetString,
            get_fmu_state: f::fmi2GetFMUstate,
            set_fmu_state: f::fmi2SetFMUstate,
            free_fmu_state: f::fmi2FreeFMUstate,
            serialized_size: f::fmi2SerializedFMUstateSize,
            serialize: f::fmi2SerializeFMUstate,
            deserialize: f::fmi2DeSerializeFMUstate,
            get_directional_derivative: f::fmi2GetDirectionalDerivative,
            set_real_input_derivatives: f::fmi2SetRealInputDerivatives,
            get_real_output_derivatives: f::fmi2GetRealOutputDerivatives,
            do_step: f::fmi2DoStep,
            cancel_step: f::fmi2CancelStep,
            get_status: f::fmi2GetStatus,
            get_real_status: f::fmi2GetRealStatus,
            get_integer_status: f::fmi2GetIntegerStatus,
            get_boolean_status: f::fmi2GetBooleanStatus,
            get_string_status: f::fmi2GetStringStatus,
            enter_event_mode: f::fmi2EnterEventMode,
            new_discrete_states: f::fmi2NewDiscreteStates,
            enter_continuous_time_mode: f::fmi2EnterContinuousTimeMode,
            completed_integrator_step: f::fmi2CompletedIntegratorStep,
            set_time: f::fmi2SetTime,
            set_continuous_states: f::fmi2SetContinuousStates,
            get_event_indicators: f::fmi2GetEventIndicators,
            get_continuous_states: f::fmi2GetContinuousStates,
            get_derivatives: f::fmi2GetDerivatives,
            get_nominals: f::fmi2GetNominalsOfContinuousStates,
        }
    }
}

impl Api3 {
    /// The crate's own FMI 3 functions, linked into this binary, as [`Api::in_process`] does
    /// for FMI 2 (the zero-allocation tests).
    pub fn in_process() -> Api3 {
        use astsmc_fmu::fmi::v3::ffi as f;
        Api3 {
            _lib: None,
            fmu: None,
            get_version: f::fmi3GetVersion,
            set_debug_logging: f::fmi3SetDebugLogging,
            instantiate_me: astsmc_fmu::fmi3InstantiateModelExchange,
            instantiate_cs: astsmc_fmu::fmi3InstantiateCoSimulation,
            instantiate_se: f::fmi3InstantiateScheduledExecution,
            free_instance: f::fmi3FreeInstance,
            enter_init: f::fmi3EnterInitializationMode,
            exit_init: f::fmi3ExitInitializationMode,
            enter_event_mode: f::fmi3EnterEventMode,
            terminate: f::fmi3Terminate,
            reset: f::fmi3Reset,
            get_float32: f::fmi3GetFloat32,
            get_float64: f::fmi3GetFloat64,
            get_int8: f::fmi3GetInt8,
            get_uint8: f::fmi3GetUInt8,
            get_int16: f::fmi3GetInt16,
            get_uint16: f::fmi3GetUInt16,
            get_int32: f::fmi3GetInt32,
            get_uint32: f::fmi3GetUInt32,
            get_int64: f::fmi3GetInt64,
            get_uint64: f::fmi3GetUInt64,
            get_boolean: f::fmi3GetBoolean,
            get_string: f::fmi3GetString,
            get_binary: f::fmi3GetBinary,
            get_clock: f::fmi3GetClock,
            set_float32: f::fmi3SetFloat32,
            set_float64: f::fmi3SetFloat64,
            set_int8: f::fmi3SetInt8,
            set_uint8: f::fmi3SetUInt8,
            set_int16: f::fmi3SetInt16,
            set_uint16: f::fmi3SetUInt16,
            set_int32: f::fmi3SetInt32,
            set_uint32: f::fmi3SetUInt32,
            set_int64: f::fmi3SetInt64,
            set_uint64: f::fmi3SetUInt64,
            set_boolean: f::fmi3SetBoolean,
            set_string: f::fmi3SetString,
            set_binary: f::fmi3SetBinary,
            set_clock: f::fmi3SetClock,
            get_number_of_variable_dependencies: f::fmi3GetNumberOfVariableDependencies,
            get_variable_dependencies: f::fmi3GetVariableDependencies,
            get_fmu_state: f::fmi3GetFMUState,
            set_fmu_state: f::fmi3SetFMUState,
            free_fmu_state: f::fmi3FreeFMUState,
            serialized_size: f::fmi3SerializedFMUStateSize,
            serialize: f::fmi3SerializeFMUState,
            deserialize: f::fmi3DeserializeFMUState,
            get_directional_derivative: f::fmi3GetDirectionalDerivative,
            get_adjoint_derivative: f::fmi3GetAdjointDerivative,
            enter_configuration_mode: f::fmi3EnterConfigurationMode,
            exit_configuration_mode: f::fmi3ExitConfigurationMode,
            get_interval_decimal: f::fmi3GetIntervalDecimal,
            get_interval_fraction: f::fmi3GetIntervalFraction,
            get_shift_decimal: f::fmi3GetShiftDecimal,
            get_shift_fraction: f::fmi3GetShiftFraction,
            set_interval_decimal: f::fmi3SetIntervalDecimal,
            set_interval_fraction: f::fmi3SetIntervalFraction,
            set_shift_decimal: f::fmi3SetShiftDecimal,
            set_shift_fraction: f::fmi3SetShiftFraction,
            evaluate_discrete_states: f::fmi3EvaluateDiscreteStates,
            update_discrete_states: f::fmi3UpdateDiscreteStates,
            enter_continuous_time_mode: f::fmi3EnterContinuousTimeMode,
            completed_integrator_step: f::fmi3CompletedIntegratorStep,
            set_time: f::fmi3SetTime,
            set_continuous_states: f::fmi3SetContinuousStates,
            get_continuous_state_derivatives: f::fmi3GetContinuousStateDerivatives,
            get_event_indicators: f::fmi3GetEventIndicators,
            get_continuous_states: f::fmi3GetContinuousStates,
            get_nominals_of_continuous_states: f::fmi3GetNominalsOfContinuousStates,
            get_number_of_event_indicators: f::fmi3GetNumberOfEventIndicators,
            get_number_of_continuous_states: f::fmi3GetNumberOfContinuousStates,
            enter_step_mode: f::fmi3EnterStepMode,
            get_output_derivatives: f::fmi3GetOutputDerivatives,
            do_step: f::fmi3DoStep,
            activate_model_partition: f::fmi3ActivateModelPartition,
        }
    }
}
