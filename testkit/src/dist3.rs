//! The built FMI 3.0 FMUs (`dist/fmi3/<id>.fmu`): importing them with the `fmi` crate, and
//! loading a binary's 75 FMI 3 exports with their header types ([`Api3`], declared in
//! [`crate::exports`]).

use std::path::{Path, PathBuf};

use crate::dist::{fmu_path, import_any, shared_lib_of};
pub use crate::exports::{Api3, SYMBOLS3};
use fmi::fmi3::import::Fmi3Import;
use fmi::traits::FmiImport;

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
