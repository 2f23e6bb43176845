//! The built FMUs: where they are, importing them with the `fmi` crate, and loading a binary's
//! 34 exports with their header types.

use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use fmi_sys::fmi2::*;

/// The environment variable that points every test, bench and example at the FMUs of
/// another build (the Python harness reads the same one).
pub const DIST_ENV: &str = "ASTSMC_DIST";

/// `$ASTSMC_DIST` if set, else the repository's `dist/`.
pub fn dist_dir() -> PathBuf {
    std::env::var_os(DIST_ENV).map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../dist"),
        PathBuf::from,
    )
}

/// `<dist>/<id>.fmu`; panics (fails the test) if it is missing.
pub fn fmu_path(id: &str) -> PathBuf {
    let p = dist_dir().join(format!("{id}.fmu"));
    assert!(
        p.exists(),
        "{} is missing: run ./build-fmu.sh first",
        p.display()
    );
    p
}

/// Imports (extracts) `<dist>/<id>.fmu` into a folder of its own, as a Rust importer would.
pub fn import(id: &str) -> Fmi2Import {
    import_path(&fmu_path(id))
}

/// Imports the FMU archive at `fmu`.
pub fn import_path(fmu: &Path) -> Fmi2Import {
    import_any(fmu)
}

/// Imports the FMU archive at `fmu` with the importer of its FMI version (2 or 3).
pub fn import_any<I: FmiImport>(fmu: &Path) -> I {
    fmi::import::from_path(fmu)
        .unwrap_or_else(|e| panic!("{} does not import: {e:?}", fmu.display()))
}

/// The extracted `binaries/<platform>/<id>.so` of an imported FMU.
pub fn shared_lib(imp: &Fmi2Import, id: &str) -> PathBuf {
    shared_lib_of(imp, id)
}

/// The extracted binary `<id>` of an imported FMU of either FMI version.
pub fn shared_lib_of<I: FmiImport>(imp: &I, id: &str) -> PathBuf {
    let so = imp
        .archive_path()
        .join(imp.shared_lib_path(id).expect("a binary for this platform"));
    assert!(so.exists(), "the FMU has no {}", so.display());
    so
}

/// The function type inside a header's `Option<fn>` type alias.
pub trait FnType {
    type F: Copy;
}
impl<F: Copy> FnType for Option<F> {
    type F = F;
}

/// Declares the table of a face's exports once: the struct of typed function pointers, the
/// names it looks up and the loader, the same for FMI 2 ([`Api`]) and FMI 3
/// ([`crate::dist3::Api3`]).
macro_rules! exports {
    (
        $api:ident ($header:literal) from $import:ty, via $import_fn:path, $lib_fn:path;
        $symbols:ident: $($field:ident: $ty:ident = $name:literal,)*
    ) => {
        #[doc = concat!("The exports of one loaded copy of an FMU binary, each with the type the \
            FMI ", $header, " header declares (fmi-sys); [`", stringify!($symbols), "`] names them.")]
        pub struct $api {
            _lib: libloading::Library,
            /// The extracted archive the library was loaded from (removed on drop, after
            /// the library is unloaded).
            pub fmu: Option<$import>,
            $(pub $field: <$ty as $crate::dist::FnType>::F,)*
        }

        /// The names looked up, in the header's order.
        pub const $symbols: &[&str] = &[$($name),*];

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
                    $(let $field = *lib
                        .get::<<$ty as $crate::dist::FnType>::F>(concat!($name, "\0").as_bytes())
                        .unwrap_or_else(|e| panic!("{} is not exported: {e}", $name));)*
                    $api { _lib: lib, fmu, $($field,)* }
                }
            }
        }
    };
}
pub(crate) use exports;

exports! {
    Api ("2.0") from Fmi2Import, via import, shared_lib;
    SYMBOLS:
    get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
    get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
    set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
    instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
    free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
    setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
    enter_init: fmi2EnterInitializationModeTYPE = "fmi2EnterInitializationMode",
    exit_init: fmi2ExitInitializationModeTYPE = "fmi2ExitInitializationMode",
    terminate: fmi2TerminateTYPE = "fmi2Terminate",
    reset: fmi2ResetTYPE = "fmi2Reset",
    get_real: fmi2GetRealTYPE = "fmi2GetReal",
    get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
    get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
    get_string: fmi2GetStringTYPE = "fmi2GetString",
    set_real: fmi2SetRealTYPE = "fmi2SetReal",
    set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
    set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
    set_string: fmi2SetStringTYPE = "fmi2SetString",
    get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    serialized_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    serialize: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    deserialize: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    do_step: fmi2DoStepTYPE = "fmi2DoStep",
    cancel_step: fmi2CancelStepTYPE = "fmi2CancelStep",
    get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
    get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
}
