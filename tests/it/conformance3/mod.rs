//! FMI 3.0 Co-Simulation conformance matrix, through the raw C API of the built FMUs: the
//! twin of [`crate::conformance`] for the FMI 3 face.
//!
//! What is loaded: for every model in `MODELS`, the `binaries/x86_64-linux/<id>.so` extracted
//! from `dist/fmi3/<id>.fmu`; a missing FMU fails the test.
//!
//! The allowed calls are written out here from the standard (FMI 3.0 sections 2.3 and 4.2),
//! independently of the layer's masks. Every one of the 71 functions that take an instance is
//! called in every reachable state, and the status is checked; the state afterwards is
//! identified by probe calls on fresh copies of the same sequence and compared with the state
//! the standard prescribes. Reachable: Instantiated, Initialization Mode, Step Mode (with and
//! without event mode), Event Mode (the controller, which has a clock, under
//! `eventModeUsed`), Terminated (by `fmi3Terminate` and by an error). Configuration Mode does
//! not exist (no structural parameters), Intermediate Update Mode is never entered, and no
//! call returns `fmi3Fatal`.
//!
//! Then: null pointers for every pointer argument, value references (unknown, an array's
//! inner element, the clock, time), type mismatches and `nValues`, NaN/±Inf for every Float64
//! input and parameter, FMU states (foreign pointers, corrupted bytes, bytes of the FMI 2
//! face), instantiation arguments, and logging. The logger is the test kit's FMI 3 logger.
#![cfg(all(target_arch = "x86_64", target_os = "linux"))]

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use astsmc_fmu::fmi::model::{Causality, VarType};
use astsmc_fmu::fmi::v3::variables::{Layout3, Variable3};
use astsmc_testkit::cases::{Case, Cases};
use astsmc_testkit::inst2::Inst2;
use astsmc_testkit::inst3::{ERROR, Inst3, OK};
use astsmc_testkit::matrix::{
    FromState, assert_told_apart, per_model, state_afterwards, state_note,
};
use astsmc_testkit::{Api, Api3, ModelEntry, Recorder, Sink, dist3::SYMBOLS3, layout3, logger3};
use fmi_sys::fmi3::*;

const H: f64 = 1e-3;

fn models() -> &'static [ModelEntry] {
    assert!(!astsmc_testkit::models().is_empty());
    astsmc_testkit::models()
}

/// Extracts `dist/fmi3/<id>.fmu` and loads its binary; panics (fails) if the FMU is missing.
fn load(m: &ModelEntry) -> Api3 {
    Api3::from_dist(m.identifier)
}

mod fmu_states;
mod instantiation;
mod matrix;
mod me_matrix;
mod null_pointers;
mod table;
mod values;

use matrix::*;
use table::St::*;
use table::*;
