//! The rigid-body algorithms allocate nothing per call: the model is parsed once at set-up,
//! and each call's scratch lives on the stack (a `Workspace`). A per-thread counting
//! allocator counts the heap allocations made while counting is switched on; a count, not a
//! time.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use astsmc_fmu::dynamics::Manipulator;
use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
use astsmc_fmu::robots::Builtin;
use nalgebra::SVector;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

struct Counting;

impl Counting {
    fn note() {
        if COUNTING.try_with(Cell::get).unwrap_or(false) {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting only touches
// const-initialized thread-locals, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        Self::note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        Self::note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        Self::note();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations_in<T>(f: impl FnOnce() -> T) -> (u64, T) {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    let out = std::hint::black_box(f());
    COUNTING.with(|c| c.set(false));
    (ALLOCATIONS.with(Cell::get), out)
}

fn check<const N: usize>(b: Builtin) {
    let chain: Chain<N> = b.description().unwrap().chain().unwrap();
    let q = SVector::<f64, N>::from_fn(|i, _| 0.1 * i as f64 - 0.3);
    let dq = SVector::<f64, N>::from_fn(|i, _| 0.5 - 0.2 * i as f64);
    let ddq = SVector::<f64, N>::from_element(0.7);
    let mut ws = Workspace::<N>::default();
    let (n, _) = allocations_in(|| {
        let mut acc = 0.0;
        for _ in 0..10 {
            acc += chain.rnea(&mut ws, &q, &dq, &ddq).sum();
            acc += chain.crba(&mut ws, &q).sum();
            acc += chain.coriolis_matrix(&mut ws, &q, &dq).sum();
            acc += chain.gravity_torque(&mut ws, &q).sum();
            acc += chain.terms_with(&mut ws, &q, &dq).m.sum();
            acc += chain.aba(&mut ws, &q, &dq, &ddq).unwrap().sum();
            acc += chain
                .forward_dynamics(&mut ws, &q, &dq, &ddq)
                .unwrap()
                .sum();
            acc += chain.friction_torque(&dq).sum();
            acc += chain.terms(&q, &dq).c.sum();
            acc += chain.mass_matrix(&q).sum();
            acc += chain.kinetic_energy(&mut ws, &q, &dq) + chain.potential_energy(&mut ws, &q);
        }
        acc
    });
    assert_eq!(n, 0, "{}: {n} allocations", b.name());
}

#[test]
fn the_algorithms_allocate_nothing() {
    check::<6>(Builtin::Puma560);
    check::<7>(Builtin::Panda);
    check::<6>(Builtin::Ur5);
    check::<2>(Builtin::TwoLink);
}

#[test]
fn the_counter_sees_an_allocation() {
    // The check above can fail: parsing a description allocates.
    let (n, d) = allocations_in(|| Builtin::TwoLink.description().unwrap());
    assert!(n > 0);
    assert_eq!(d.dof(), 2);
}
