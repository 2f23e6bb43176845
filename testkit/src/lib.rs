//! Test support for `astsmc_fmu`, shared by its integration tests, benchmarks and examples and
//! by the fuzz targets (`fuzz/`), so that each helper is written once:
//!
//! - [`dist`] (feature `fmu`, default): where the built FMUs are (`dist/<id>.fmu`, or
//!   `$ASTSMC_DIST/<id>.fmu` for the FMUs of another build), importing them with the `fmi`
//!   crate, and loading a binary's 44 exports ([`dist::Api`]); [`dist3`], the same for the
//!   FMI 3.0 FMUs of `dist/fmi3/` ([`dist3::Api3`], 75 exports), both export tables declared
//!   together in [`exports`] (with [`Api::in_process`], the crate's own FMI 2 functions
//!   linked in), and [`inst2`] and [`inst3`], one instance of such a binary driven call by
//!   call, side by side;
//! - [`mod@logger`]: an FMI logger that formats each message with the C library, and receivers
//!   that record or count the calls;
//! - [`registry`]: the models and their value references (the one place the kit reads the
//!   crate's model registry);
//! - [`alloc_count`]: a counting global allocator for the zero-allocation tests;
//! - [`cases`]: named test cases reported together (the conformance matrices);
//! - [`timing`] and [`stats`]: the thread's CPU clock and order statistics for the benches.
//!
//! Why this crate has `unsafe` although the product keeps it to its FFI modules (`src/fmi/ffi*.rs`): test support
//! must do what an importer does, and that is unsafe by nature: load a shared library and call
//! its C functions (`libloading`), receive C callbacks with raw pointers (the logger), read
//! the CPU clock (`clock_gettime`). Each block says why it is sound. None of it is linked into
//! the FMU binary.

pub mod alloc_count;
pub mod cases;
#[cfg(feature = "fmu")]
pub mod dist;
#[cfg(feature = "fmu")]
pub mod dist3;
#[cfg(feature = "fmu")]
pub mod exports;
#[cfg(feature = "fmu")]
pub mod inst2;
#[cfg(feature = "fmu")]
pub mod inst3;
pub mod logger;
pub mod matrix;
pub mod registry;
pub mod stats;
pub mod timing;

pub use alloc_count::{CountingAllocator, allocations_in};
#[cfg(feature = "fmu")]
pub use dist::{Api, dist_dir, fmu_path, import, shared_lib};
#[cfg(feature = "fmu")]
pub use dist3::{Api3, fmu3_path, import3, resource_path3, shared_lib3};
pub use logger::{Counter, LogCall, Receiver, Record, Recorder, Sink, logger, logger3};
pub use registry::{
    Model, ModelEntry, ModelInfo, TempDir, float64s3, layout3, model, models, n_vrs, names, reals,
    robot_model, stage_robot, vr_of, vr3_of, vrs_where,
};
