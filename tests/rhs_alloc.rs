//! The right-hand side of the condensed gearbox must not allocate (SPEC §8): counted with a
//! global allocator wrapper in this test binary.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn right_hand_side_does_not_allocate() {
    let (gearbox, state) = common::reference_gearbox();
    let m = gearbox.size();
    let mut y = vec![0.0; 2 * m];
    y[..m].copy_from_slice(&state.x);
    y[m] = 1e-3;
    let mut dy = vec![0.0; 2 * m];
    gearbox.rhs(0.0, &y, &mut dy);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 0..1000 {
        gearbox.rhs(1e-5 * k as f64, &y, &mut dy);
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "the right-hand side allocated {} times in 1000 calls", after - before);
    assert!(dy.iter().all(|v| v.is_finite()));
}
