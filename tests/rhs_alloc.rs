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

/// The count is global: the tests of this binary take turns so that one's set-up does not land
/// in another's count.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// How often `calls` allocates (the caller holds `SERIAL`).
fn allocations_during(calls: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    calls();
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

/// 1000 calls of the gearbox's right-hand side at `y` (after one that may set up) allocate
/// nothing, and give finite derivatives.
fn assert_rhs_does_not_allocate(gearbox: &gearvib::condensed::gearbox::Gearbox, y: &[f64]) {
    let mut dy = vec![0.0; y.len()];
    gearbox.rhs(0.0, y, &mut dy);
    let n = allocations_during(|| {
        for k in 0..1000 {
            gearbox.rhs(1e-5 * k as f64, y, &mut dy);
        }
    });
    assert_eq!(n, 0, "the right-hand side allocated {n} times in 1000 calls");
    assert!(dy.iter().all(|v| v.is_finite()));
}

/// The same for what the integrator calls while stepping: the simulation adapter's
/// branch-held right-hand side and its switching functions.
fn assert_adapter_does_not_allocate(gearbox: &gearvib::condensed::gearbox::Gearbox, y: &[f64]) {
    use gearvib_ode::System;
    let mut system = gearvib::simulate::GearboxSystem::new(gearbox, 0.0, y);
    let mut dy = vec![0.0; y.len()];
    let mut g = vec![0.0; system.switching_count()];
    system.rhs(0.0, y, &mut dy);
    system.switching(0.0, y, &mut g);
    let n = allocations_during(|| {
        for k in 0..1000 {
            let t = 1e-5 * k as f64;
            system.rhs(t, y, &mut dy);
            system.switching(t, y, &mut g);
        }
    });
    assert_eq!(n, 0, "the adapter allocated {n} times in 1000 steps' calls");
    assert!(g.iter().all(|v| v.is_finite()) && dy.iter().all(|v| v.is_finite()));
}

#[test]
fn right_hand_side_does_not_allocate() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (mut gearbox, state) = common::reference_gearbox();
    // With a harmonic excitation too (the reference gearbox has none): a torque of the mesh
    // order on the motor coupling's node.
    let e = gearbox.couplings[0].endpoint.clone();
    gearbox.excitations.push(gearvib::condensed::excitation::HarmonicLoad::new(
        "ripple".into(),
        "driving:0".into(),
        &e,
        gearvib::model::NodeDof::Rz,
        10.0,
        0.2,
        gearvib::model::ExcitationFrequency::Order(23.0),
        gearbox.omega0,
    ));
    let m = gearbox.size();
    let mut y = vec![0.0; 2 * m];
    y[..m].copy_from_slice(&state.x);
    y[m] = 1e-3;
    assert_rhs_does_not_allocate(&gearbox, &y);
}

/// The same for what the integrator calls while stepping: the branch-held right-hand side and
/// the 84 switching functions of the simulation adapter.
#[test]
fn simulation_adapter_does_not_allocate_while_stepping() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (gearbox, state) = common::reference_gearbox();
    let m = gearbox.size();
    let mut y = common::at_rest(&state.x);
    y[m + 3] = 1e-3;
    assert_adapter_does_not_allocate(&gearbox, &y);
}

/// A support dashpot makes the housing's modal damping a dense 100 × 100 block (VᵀCV couples
/// its modes), which the structured right-hand side applies as a dense block: still no
/// allocation. The dashpot changes neither K nor M, so the cached reduction is reused.
#[test]
fn right_hand_side_with_a_damped_housing_support_does_not_allocate() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    use gearvib::model::{Support, SupportLocation};
    let mut model = common::reference_model();
    let housing = model.housing.as_mut().unwrap();
    housing.supports.push(Support {
        location: SupportLocation::Node(12),
        stiffness: [0.0; 6],
        damping: [250.0, 250.0, 250.0, 0.0, 0.0, 0.0],
    });
    let (gearbox, state) = common::condense(&model);
    let block = gearbox.linear.blocks.iter().find(|b| b.name == "housing").unwrap();
    let (o, n) = (block.offset, block.count());
    let coupled = (0..n).any(|i| (0..n).any(|j| i != j && gearbox.linear.damping[(o + i, o + j)] != 0.0));
    assert!(coupled, "the dashpot couples the housing modes");
    let m = gearbox.size();
    let mut y = common::at_rest(&state.x);
    y[m + o] = 1e-3;
    assert_rhs_does_not_allocate(&gearbox, &y);
}

/// The locating laws (a ribbed roller bearing, a ball bearing with ±α lines: 2N + N + 2
/// contacts) on the helical copy of the reference gearbox: the right-hand side, the
/// branch-held one and the switching functions still allocate nothing.
#[test]
fn locating_bearings_do_not_allocate() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let text = common::helical_reference_text(true, 0.2617993877991494);
    let model = gearvib::model::Model::from_toml_str(&text, "helical.toml").unwrap();
    let options = gearvib::condensed::gearbox::GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
    let (gearbox, state) = gearvib::condensed::gearbox::Gearbox::from_model(&model, &options).unwrap();
    let m = gearbox.size();
    let mut y = common::at_rest(&state.x);
    y[m + 3] = 1e-3;
    let contacts: usize = gearbox.bearings.iter().map(|b| b.bearing.contact_count()).sum();
    assert_eq!(contacts, 22 + 20 + 24 + 20);
    assert_rhs_does_not_allocate(&gearbox, &y);
    assert_adapter_does_not_allocate(&gearbox, &y);
}
