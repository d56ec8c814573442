//! The time-dependent part of the external excitation f_E(t) of eq. (1) and (14): harmonic
//! forces and torques `F(t) = A cos(ω t + φ)` on one DOF of a node (`[[excitation]]` of the
//! model file), beside the constant torques of the couplings (SPEC §7).
//!
//! A force on DOF c of a point acts on the condensed coordinates as `Vᵀ e_c F(t)`: the point's
//! endpoint row c of V (the same row that gives the DOF's displacement `u_c = row·x`), so the
//! right-hand side adds one short row per excitation, allocation-free. The forcing is smooth in
//! t: it declares no events. Being zero-mean, it does not enter the static state (16).
//!
//! The frequency is fixed (`frequency_hz`) or an order of the driving shaft's speed,
//! `ω = order·|ω₀|`, which [`HarmonicLoad::set_driving_speed`] moves along in a speed sweep.
//! The phase is taken from the absolute time, `ω t + φ`, as for the transmission error: a run
//! continued at another speed keeps t, so a sweep that changes ω changes the phase at the
//! switch unless the step ends on a whole number of periods.

use super::gearbox::GearboxError;
use super::{CouplingRow, Endpoint};
use crate::housing::HousingSubsystem;
use crate::model::{ExcitationFrequency, Model, NodeDof, NodeId, NodeRef};
use crate::subsystem::Subsystem;
use std::f64::consts::PI;

/// One harmonic force or torque on the condensed coordinates.
#[derive(Debug, Clone)]
pub struct HarmonicLoad {
    /// The model's name, or `excitation[i]` for an unnamed one.
    pub name: String,
    /// Where it acts, as in the model file (`"pinion-shaft:0"`).
    pub node: String,
    pub component: NodeDof,
    /// A, N or N·m.
    pub amplitude: f64,
    /// φ, rad.
    pub phase: f64,
    /// Fixed, or following the driving speed.
    pub frequency: ExcitationFrequency,
    /// The DOF as a linear function of x, `u_c = row·x`: its transpose is the load direction
    /// `Vᵀ e_c`.
    pub row: CouplingRow,
    /// ω/2π at the current driving speed, Hz.
    hz: f64,
}

impl HarmonicLoad {
    /// The load of `component` at `endpoint` (whose row of that component is the direction),
    /// at driving speed `omega0` (rad/s, either sign).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: String,
        node: String,
        endpoint: &Endpoint,
        component: NodeDof,
        amplitude: f64,
        phase: f64,
        frequency: ExcitationFrequency,
        omega0: f64,
    ) -> Self {
        let c = component.index();
        let coefficients = (0..endpoint.rows.ncols()).map(|j| endpoint.rows[(c, j)]).collect();
        let row = CouplingRow { pieces: vec![(endpoint.offset, coefficients)] };
        let hz = frequency.angular_frequency(omega0) / (2.0 * PI);
        Self { name, node, component, amplitude, phase, frequency, row, hz }
    }

    /// Moves an order-based frequency to the driving speed `omega0` (rad/s); a fixed frequency
    /// stays.
    pub fn set_driving_speed(&mut self, omega0: f64) {
        self.hz = self.frequency.angular_frequency(omega0) / (2.0 * PI);
    }

    /// ω at the current speed, rad/s.
    pub fn angular_frequency(&self) -> f64 {
        2.0 * PI * self.hz
    }

    /// ω/2π at the current speed, Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.hz
    }

    /// `F(t) = A cos(ω t + φ)`, N or N·m. The angle is reduced to one cycle first
    /// (`ω t = 2π·frac(t ω/2π)`), so that long runs lose no phase to a large argument.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        let cycles = self.hz * t;
        self.amplitude * (2.0 * PI * (cycles - cycles.floor()) + self.phase).cos()
    }

    /// `out += Vᵀ e_c F(t)`: the load as generalised forces (allocation-free).
    #[inline]
    pub fn add_load(&self, t: f64, out: &mut [f64]) {
        let f = self.value(t);
        for (o, c) in &self.row.pieces {
            for (oj, cj) in out[*o..*o + c.len()].iter_mut().zip(c) {
                *oj += cj * f;
            }
        }
    }
}

/// A mass unbalance `m e` on a shaft node, turning with its shaft (`[[unbalance]]`): the
/// rotating force `m e Ω² (cos θ, sin θ)` on the node's ux, uy with θ = Ω t + φ, Ω the shaft's
/// signed speed (so it turns with the shaft, whichever its sense). Like [`HarmonicLoad`], its
/// generalised force is the endpoint's ux and uy rows of V, its angle is taken from the absolute
/// time and reduced to one turn first, and it declares no events.
#[derive(Debug, Clone)]
pub struct UnbalanceLoad {
    /// The model's name, or `unbalance[i]`.
    pub name: String,
    /// The node as in the model file (`"rotor:3"`).
    pub node: String,
    /// Index of the shaft it turns with.
    pub shaft: usize,
    /// m·e, kg m.
    pub magnitude: f64,
    /// φ, rad.
    pub phase: f64,
    /// Ω/ω₀ of its shaft (signed).
    pub speed_ratio: f64,
    /// The node's ux and uy as linear functions of x.
    pub row_x: CouplingRow,
    pub row_y: CouplingRow,
    /// Ω at the current driving speed, rad/s (signed).
    omega: f64,
}

impl UnbalanceLoad {
    /// The unbalance at `endpoint` (a shaft node) of the shaft turning at `speed_ratio`·ω₀.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: String,
        node: String,
        shaft: usize,
        endpoint: &Endpoint,
        magnitude: f64,
        phase: f64,
        speed_ratio: f64,
        omega0: f64,
    ) -> Self {
        let row = |c: usize| CouplingRow {
            pieces: vec![(endpoint.offset, (0..endpoint.rows.ncols()).map(|j| endpoint.rows[(c, j)]).collect())],
        };
        Self {
            name,
            node,
            shaft,
            magnitude,
            phase,
            speed_ratio,
            row_x: row(0),
            row_y: row(1),
            omega: speed_ratio * omega0,
        }
    }

    /// Moves the shaft's speed with the driving speed ω₀ (rad/s).
    pub fn set_driving_speed(&mut self, omega0: f64) {
        self.omega = self.speed_ratio * omega0;
    }

    /// The shaft's signed speed Ω, rad/s.
    pub fn shaft_speed(&self) -> f64 {
        self.omega
    }

    /// |F| = m e Ω², N.
    pub fn force_amplitude(&self) -> f64 {
        self.magnitude * self.omega * self.omega
    }

    /// `(F_x, F_y)` at time t, N.
    #[inline]
    pub fn force(&self, t: f64) -> (f64, f64) {
        let cycles = self.omega * t / (2.0 * PI);
        let (s, c) = (2.0 * PI * (cycles - cycles.floor()) + self.phase).sin_cos();
        let f = self.force_amplitude();
        (f * c, f * s)
    }

    /// The complex amplitudes `(F̂_x, F̂_y)` of the force at the frequency |Ω|, `F(t) = Re(F̂ e^{i|Ω|t})`:
    /// `F̂_x = F e^{isφ}`, `F̂_y = −i s F e^{isφ}`, s the sense of Ω (forward whirl in the sense of
    /// the shaft).
    pub fn complex_amplitudes(&self) -> ([f64; 2], [f64; 2]) {
        let s = if self.omega < 0.0 { -1.0 } else { 1.0 };
        let f = self.force_amplitude();
        let (re, im) = (f * self.phase.cos(), f * s * self.phase.sin());
        ([re, im], [s * im, -s * re])
    }

    /// `out += Vᵀ(e_x F_x + e_y F_y)` at time t (allocation-free).
    #[inline]
    pub fn add_load(&self, t: f64, out: &mut [f64]) {
        let (fx, fy) = self.force(t);
        for (row, f) in [(&self.row_x, fx), (&self.row_y, fy)] {
            for (o, c) in &row.pieces {
                for (oj, cj) in out[*o..*o + c.len()].iter_mut().zip(c) {
                    *oj += cj * f;
                }
            }
        }
    }
}

/// The model's `[[unbalance]]`s at driving speed `omega0`.
pub(super) fn unbalance_loads(
    model: &Model,
    omega0: f64,
    endpoint: impl Fn(&NodeRef) -> Option<Endpoint>,
) -> Result<Vec<UnbalanceLoad>, GearboxError> {
    let ratios = model.shaft_speed_ratios();
    model
        .unbalances
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let name = u.name.clone().unwrap_or_else(|| format!("unbalance[{i}]"));
            let node = model.node_label(&u.node);
            let at = endpoint(&u.node).ok_or_else(|| GearboxError::Excitation {
                excitation: name.clone(),
                message: format!("`{node}` is not a shaft node of the condensed model"),
            })?;
            let ratio = ratios.get(u.node.subsystem).copied().unwrap_or(0.0);
            Ok(UnbalanceLoad::new(name, node, u.node.subsystem, &at, u.magnitude, u.phase, ratio, omega0))
        })
        .collect()
}

/// Whether the point `r` has DOF `c`: every shaft and body node has all six (the subsystem
/// says so); a housing seat on one node of an imported housing lacks the rotations its node
/// table does not give (an empty row of its link).
fn dof_exists(
    model: &Model,
    subsystems: &[Subsystem],
    housing: Option<&HousingSubsystem>,
    r: &NodeRef,
    c: NodeDof,
) -> bool {
    match &r.node {
        NodeId::Index(k) => subsystems.get(r.subsystem).is_some_and(|s| s.dof_index(*k, c.index()).is_some()),
        NodeId::Seat(i) => {
            let name = model.housing.as_ref().and_then(|h| h.seats.get(*i)).map(|s| s.name.as_str());
            housing
                .and_then(|h| h.seats.iter().find(|s| Some(s.name.as_str()) == name))
                .is_some_and(|s| !s.link.rows[c.index()].is_empty())
        }
    }
}

/// The model's `[[excitation]]`s at driving speed `omega0`; `endpoint` gives the rows of V at a
/// point. An excitation on a DOF the point does not have is an error, not a silent zero.
pub(super) fn harmonic_loads(
    model: &Model,
    subsystems: &[Subsystem],
    housing: Option<&HousingSubsystem>,
    omega0: f64,
    endpoint: impl Fn(&NodeRef) -> Option<Endpoint>,
) -> Result<Vec<HarmonicLoad>, GearboxError> {
    model
        .excitations
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let name = e.name.clone().unwrap_or_else(|| format!("excitation[{i}]"));
            let node = model.node_label(&e.node);
            let err = |message: String| GearboxError::Excitation { excitation: name.clone(), message };
            if !dof_exists(model, subsystems, housing, &e.node, e.component) {
                return Err(err(format!("`{node}` has no DOF {}", e.component.name())));
            }
            let at = endpoint(&e.node).ok_or_else(|| err(format!("`{node}` is not a node of the condensed model")))?;
            Ok(HarmonicLoad::new(name.clone(), node, &at, e.component, e.amplitude, e.phase, e.frequency, omega0))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    fn load(frequency: ExcitationFrequency, omega0: f64) -> HarmonicLoad {
        // A 2-mode block at offset 1 whose rz row is [0.5, −2].
        let rows = Mat::from_fn(6, 2, |c, j| if c == 5 { [0.5, -2.0][j] } else { 0.0 });
        let e = Endpoint::new(0, 1, rows);
        HarmonicLoad::new("t".into(), "s:0".into(), &e, NodeDof::Rz, 3.0, 0.25, frequency, omega0)
    }

    #[test]
    fn the_load_is_the_endpoint_row_times_the_cosine() {
        let l = load(ExcitationFrequency::Fixed(50.0), 100.0);
        let t = 0.0123;
        let f = 3.0 * (2.0 * PI * 50.0 * t + 0.25).cos();
        // The angle reduction changes only the last bits (2π·50·t ≈ 3.9 rad, ulp 4e-16): 1e-13
        // of A is far above them and far below any wrong phase or frequency.
        assert!((l.value(t) - f).abs() < 1e-13 * 3.0, "{} vs {f}", l.value(t));
        let mut out = [1.0, 0.0, 0.0, 7.0];
        l.add_load(t, &mut out);
        assert_eq!(out[0], 1.0);
        assert_eq!(out[3], 7.0);
        assert!((out[1] - 0.5 * f).abs() < 1e-13 && (out[2] + 2.0 * f).abs() < 1e-13);
    }

    #[test]
    fn an_unbalance_turns_with_its_shaft_and_its_complex_amplitude_is_its_force() {
        let rows = Mat::from_fn(6, 2, |c, j| [[1.0, 0.5], [-0.25, 2.0], [0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]][c][j]);
        let e = Endpoint::new(0, 0, rows);
        for ratio in [0.7, -0.4] {
            let u = UnbalanceLoad::new("u".into(), "s:0".into(), 0, &e, 2e-3, 0.9, ratio, 300.0);
            let w = ratio * 300.0;
            let (fx_hat, fy_hat) = u.complex_amplitudes();
            for t in [0.0, 1.3e-3, 0.0271] {
                let (fx, fy) = u.force(t);
                let f = 2e-3 * w * w;
                // The turning force, and Re(F̂ e^{i|Ω|t}) of its complex amplitude: the same
                // function (round-off of a few ulp of f ≈ 90 N).
                assert!(
                    (fx - f * (w * t + 0.9).cos()).abs() < 1e-12 * f
                        && (fy - f * (w * t + 0.9).sin()).abs() < 1e-12 * f
                );
                let (c, s) = ((w.abs() * t).cos(), (w.abs() * t).sin());
                assert!((fx - (fx_hat[0] * c - fx_hat[1] * s)).abs() < 1e-12 * f, "ratio {ratio} t {t}");
                assert!((fy - (fy_hat[0] * c - fy_hat[1] * s)).abs() < 1e-12 * f, "ratio {ratio} t {t}");
            }
            let mut out = [0.0; 2];
            u.add_load(0.0, &mut out);
            let (fx, fy) = u.force(0.0);
            assert!((out[0] - (fx - 0.25 * fy)).abs() < 1e-12 && (out[1] - (0.5 * fx + 2.0 * fy)).abs() < 1e-12);
        }
    }

    #[test]
    fn an_order_follows_the_driving_speed_and_a_fixed_frequency_does_not() {
        let mut order = load(ExcitationFrequency::Order(23.0), -300.0);
        let mut fixed = load(ExcitationFrequency::Fixed(50.0), -300.0);
        // Exact up to the round trip through ω/2π: a few ulp.
        assert!((order.angular_frequency() - 23.0 * 300.0).abs() < 1e-12 * 23.0 * 300.0);
        order.set_driving_speed(-450.0);
        fixed.set_driving_speed(-450.0);
        assert!((order.angular_frequency() - 23.0 * 450.0).abs() < 1e-12 * 23.0 * 450.0);
        assert!((fixed.frequency_hz() - 50.0).abs() < 1e-12);
    }
}
