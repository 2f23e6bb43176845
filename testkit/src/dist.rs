//! The built FMUs: where they are, importing them with the `fmi` crate, and loading a binary's
//! 44 exports with their header types ([`Api`], declared in [`crate::exports`]).

use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;

pub use crate::exports::{Api, SYMBOLS};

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
