//! The integration tests: one binary, one module per concern (`cargo test --test it`; a
//! filter picks a module, e.g. `cargo test --test it conformance::`). Most need the FMUs that
//! `./build-fmu.sh` builds into `dist/` (see `astsmc_testkit::dist`); `./test.sh` runs it first.
//!
//! The binary's global allocator is the test kit's counting allocator, for the allocation
//! counts ([`zero_alloc`], [`rigid_body_zero_alloc`], [`robot_plant`], [`closed_loop`]). It
//! counts per thread and only inside `allocations_in`, so those counts stay exact while the
//! other tests run on the harness's other threads; everywhere else it is the system allocator.

#[global_allocator]
static ALLOCATOR: astsmc_testkit::CountingAllocator = astsmc_testkit::CountingAllocator;

mod cartesian_fmu;
mod clocked;
mod closed_loop;
mod common;
mod conformance;
mod conformance3;
mod controller_robustness;
mod fmi3_described;
mod fmi3_import;
mod fmu_import;
mod model_description;
mod model_exchange;
mod model_exchange3;
#[cfg(target_os = "linux")]
mod no_syscall;
mod package;
mod plant_stops;
mod rigid_body;
mod rigid_body_derivatives;
mod rigid_body_zero_alloc;
mod robot_descriptions;
mod robot_fmus;
mod robot_plant;
mod sampling;
mod stop_warning;
mod threads_determinism;
mod urdf_chains;
mod zero_alloc;
