//! Assembly of a subsystem from elements, in the DOF order of SPEC §1.
//!
//! Elements are added one by one (beam, disc, free gear, lumped mass, spring, linear bearing,
//! torsional coupling to the outside); `build` applies the structural damping and returns the
//! [`Subsystem`]. Every element knows its own matrices (ROSS style); the builder only scatters
//! them into the global ones.

use super::beam::timoshenko_element;
use super::disc::DiscInertia;
use super::material::{Material, Section};
use super::{DofLabel, StructuralDamping, Subsystem, SubsystemKind};
use faer::Mat;

/// Linear bearing (or any linear support) between a node and the ground: translational
/// stiffness/damping in x, y (with cross-coupling), z, and tilt stiffness (N/m, N s/m, N m/rad).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinearSupport {
    pub kxx: f64,
    pub kyy: f64,
    pub kxy: f64,
    pub kyx: f64,
    pub kzz: f64,
    pub cxx: f64,
    pub cyy: f64,
    pub cxy: f64,
    pub cyx: f64,
    pub czz: f64,
    pub krx: f64,
    pub kry: f64,
}

/// Collects elements and assembles M, B, G, K of one subsystem.
#[derive(Debug, Clone)]
pub struct SubsystemBuilder {
    name: String,
    kind: SubsystemKind,
    speed_ratio: f64,
    node_positions: Vec<[f64; 3]>,
    extra: Vec<DofLabel>,
    // Triplets (row, col, value) kept until `build`, because the DOF count grows with every
    // free-rotating gear.
    mass: Vec<(usize, usize, f64)>,
    stiffness: Vec<(usize, usize, f64)>,
    circulatory: Vec<(usize, usize, f64)>,
    damping: Vec<(usize, usize, f64)>,
    gyroscopic: Vec<(usize, usize, f64)>,
    structural_damping: StructuralDamping,
    /// Why the matrices are not finite: the first part that made them so, as described by
    /// [`SubsystemBuilder::note_non_finite`].
    non_finite: Option<String>,
}

impl SubsystemBuilder {
    /// `speed_ratio` is the subsystem's signed spin per unit driving speed (ω_s/ω₀, SPEC §3).
    pub fn new(name: impl Into<String>, kind: SubsystemKind, node_positions: Vec<[f64; 3]>, speed_ratio: f64) -> Self {
        Self {
            name: name.into(),
            kind,
            speed_ratio,
            node_positions,
            extra: Vec::new(),
            mass: Vec::new(),
            stiffness: Vec::new(),
            circulatory: Vec::new(),
            damping: Vec::new(),
            gyroscopic: Vec::new(),
            structural_damping: StructuralDamping::None,
            non_finite: None,
        }
    }

    /// A straight shaft along z: nodes at the given axial positions on the axis (x, y).
    pub fn shaft(name: impl Into<String>, axis: [f64; 2], z: &[f64], speed_ratio: f64) -> Self {
        let nodes = z.iter().map(|&z| [axis[0], axis[1], z]).collect();
        Self::new(name, SubsystemKind::Shaft, nodes, speed_ratio)
    }

    pub fn node_count(&self) -> usize {
        self.node_positions.len()
    }

    fn dof_count(&self) -> usize {
        6 * self.node_positions.len() + self.extra.len()
    }

    /// Timoshenko beam element between nodes `a` and `b` (its length is their axial distance).
    /// Returns which of its matrices are not finite (none for sound data), so that the caller,
    /// who knows the model keys behind `section` and `material`, can say why
    /// ([`SubsystemBuilder::note_non_finite`]).
    pub fn add_beam(&mut self, a: usize, b: usize, section: &Section, material: &Material) -> NonFiniteParts {
        let length = (self.node_positions[b][2] - self.node_positions[a][2]).abs();
        let e = timoshenko_element(length, section, material);
        let bad = |m: &[[f64; 12]; 12]| m.iter().flatten().any(|v| !v.is_finite());
        let parts = NonFiniteParts { mass: bad(&e.mass), stiffness: bad(&e.stiffness), gyroscopic: bad(&e.gyroscopic) };
        let map = |i: usize| if i < 6 { 6 * a + i } else { 6 * b + i - 6 };
        for i in 0..12 {
            for j in 0..12 {
                let (gi, gj) = (map(i), map(j));
                push(&mut self.mass, gi, gj, e.mass[i][j]);
                push(&mut self.stiffness, gi, gj, e.stiffness[i][j]);
                push(&mut self.gyroscopic, gi, gj, self.speed_ratio * e.gyroscopic[i][j]);
            }
        }
        parts
    }

    /// Records why the matrices are not finite (the first cause noted is kept): it becomes
    /// [`Subsystem::non_finite`] and the modal analysis reports it instead of a bare "non-finite
    /// entries".
    pub fn note_non_finite(&mut self, cause: impl FnOnce() -> String) {
        if self.non_finite.is_none() {
            self.non_finite = Some(cause());
        }
    }

    /// Rigid disc fixed to node `node`, spinning with the shaft.
    pub fn add_disc(&mut self, node: usize, disc: &DiscInertia) {
        let m = disc.mass_matrix();
        let g = disc.gyroscopic_matrix();
        for i in 0..6 {
            for j in 0..6 {
                push(&mut self.mass, 6 * node + i, 6 * node + j, m[i][j]);
                push(&mut self.gyroscopic, 6 * node + i, 6 * node + j, self.speed_ratio * g[i][j]);
            }
        }
    }

    /// A gear turning freely on node `node` (SPEC §2): its mass and diametral inertia move with
    /// the node's five non-torsional DOF, its polar inertia sits on a new rotation DOF that is
    /// not connected to the shaft's `rz`. `speed_ratio` is the gear's own spin per unit driving
    /// speed (it meshes at its own speed). Returns the index of the new DOF.
    pub fn add_free_gear(&mut self, node: usize, gear: &str, disc: &DiscInertia, speed_ratio: f64) -> usize {
        let dof = self.dof_count();
        self.extra.push(DofLabel::FreeGearRotation { node, gear: gear.to_string() });
        for c in 0..3 {
            push(&mut self.mass, 6 * node + c, 6 * node + c, disc.mass);
        }
        push(&mut self.mass, 6 * node + 3, 6 * node + 3, disc.diametral_inertia);
        push(&mut self.mass, 6 * node + 4, 6 * node + 4, disc.diametral_inertia);
        push(&mut self.mass, dof, dof, disc.polar_inertia);
        let g = disc.polar_inertia * speed_ratio;
        push(&mut self.gyroscopic, 6 * node + 3, 6 * node + 4, g);
        push(&mut self.gyroscopic, 6 * node + 4, 6 * node + 3, -g);
        dof
    }

    /// Point mass and rotary inertias [Ix, Iy, Iz] at a node (no gyroscopic effect).
    pub fn add_lumped_mass(&mut self, node: usize, mass: f64, inertia: [f64; 3]) {
        for c in 0..3 {
            push(&mut self.mass, 6 * node + c, 6 * node + c, mass);
            push(&mut self.mass, 6 * node + 3 + c, 6 * node + 3 + c, inertia[c]);
        }
    }

    /// Diagonal spring and damper per DOF from a node to the ground.
    pub fn add_ground_spring(&mut self, node: usize, stiffness: [f64; 6], damping: [f64; 6]) {
        for c in 0..6 {
            push(&mut self.stiffness, 6 * node + c, 6 * node + c, stiffness[c]);
            push(&mut self.damping, 6 * node + c, 6 * node + c, damping[c]);
        }
    }

    /// Diagonal spring and damper per DOF between two nodes of this subsystem.
    pub fn add_internal_spring(&mut self, a: usize, b: usize, stiffness: [f64; 6], damping: [f64; 6]) {
        for c in 0..6 {
            let (i, j) = (6 * a + c, 6 * b + c);
            for (list, v) in [(&mut self.stiffness, stiffness[c]), (&mut self.damping, damping[c])] {
                push(list, i, i, v);
                push(list, j, j, v);
                push(list, i, j, -v);
                push(list, j, i, -v);
            }
        }
    }

    /// Linear bearing from a node to the ground. Cross-coupling kxy ≠ kyx splits into a
    /// symmetric part (in K) and a circulatory part (kept apart: the undamped modal analysis
    /// needs a symmetric K, the Campbell analysis uses both).
    pub fn add_linear_support(&mut self, node: usize, s: &LinearSupport) {
        let (x, y, z) = (6 * node, 6 * node + 1, 6 * node + 2);
        let sym = 0.5 * (s.kxy + s.kyx);
        let skew = 0.5 * (s.kxy - s.kyx);
        push(&mut self.stiffness, x, x, s.kxx);
        push(&mut self.stiffness, y, y, s.kyy);
        push(&mut self.stiffness, x, y, sym);
        push(&mut self.stiffness, y, x, sym);
        push(&mut self.stiffness, z, z, s.kzz);
        push(&mut self.stiffness, 6 * node + 3, 6 * node + 3, s.krx);
        push(&mut self.stiffness, 6 * node + 4, 6 * node + 4, s.kry);
        push(&mut self.circulatory, x, y, skew);
        push(&mut self.circulatory, y, x, -skew);
        push(&mut self.damping, x, x, s.cxx);
        push(&mut self.damping, y, y, s.cyy);
        push(&mut self.damping, x, y, s.cxy);
        push(&mut self.damping, y, x, s.cyx);
        push(&mut self.damping, z, z, s.czz);
    }

    /// Torsional coupling to the outside (motor, brake): a torsional spring and damper from the
    /// node's `rz` to the ground in deviation coordinates (SPEC §7).
    pub fn add_torsional_coupling(&mut self, node: usize, stiffness: f64, damping: f64) {
        push(&mut self.stiffness, 6 * node + 5, 6 * node + 5, stiffness);
        push(&mut self.damping, 6 * node + 5, 6 * node + 5, damping);
    }

    pub fn set_structural_damping(&mut self, damping: StructuralDamping) {
        self.structural_damping = damping;
    }

    /// Assemble the dense matrices.
    pub fn build(self) -> Subsystem {
        let n = self.dof_count();
        let assemble = |triplets: &[(usize, usize, f64)]| {
            let mut m = Mat::<f64>::zeros(n, n);
            for &(i, j, v) in triplets {
                m[(i, j)] += v;
            }
            m
        };
        let mass = assemble(&self.mass);
        let stiffness = assemble(&self.stiffness);
        let mut damping = assemble(&self.damping);
        let gyroscopic = assemble(&self.gyroscopic);
        let circulatory =
            if self.circulatory.iter().any(|t| t.2 != 0.0) { Some(assemble(&self.circulatory)) } else { None };
        let mut modal_damping_ratios = None;
        match self.structural_damping {
            StructuralDamping::None => {}
            StructuralDamping::Proportional { alpha, beta } => {
                for i in 0..n {
                    for j in 0..n {
                        damping[(i, j)] += alpha * mass[(i, j)] + beta * stiffness[(i, j)];
                    }
                }
            }
            StructuralDamping::Modal { ratios } => modal_damping_ratios = Some(ratios),
        }
        let mut dofs: Vec<DofLabel> = (0..self.node_positions.len())
            .flat_map(|node| (0..6).map(move |component| DofLabel::Node { node, component }))
            .collect();
        dofs.extend(self.extra);
        Subsystem {
            name: self.name,
            kind: self.kind,
            node_positions: self.node_positions,
            dofs,
            mass,
            stiffness,
            circulatory,
            damping,
            modal_damping_ratios,
            gyroscopic,
            speed_ratio: self.speed_ratio,
            non_finite: self.non_finite,
        }
    }
}

/// Which matrices of an element came out with non-finite entries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NonFiniteParts {
    pub mass: bool,
    pub stiffness: bool,
    pub gyroscopic: bool,
}

impl NonFiniteParts {
    pub fn any(&self) -> bool {
        self.mass || self.stiffness || self.gyroscopic
    }

    /// `"a non-finite stiffness matrix"`, `"non-finite mass and stiffness matrices"`, for a
    /// message.
    pub fn phrase(&self) -> String {
        let names: Vec<&str> = [(self.mass, "mass"), (self.stiffness, "stiffness"), (self.gyroscopic, "gyroscopic")]
            .iter()
            .filter(|p| p.0)
            .map(|p| p.1)
            .collect();
        match names.as_slice() {
            [] => String::new(),
            [one] => format!("a non-finite {one} matrix"),
            [init @ .., last] => format!("non-finite {} and {last} matrices", init.join(", ")),
        }
    }
}

fn push(list: &mut Vec<(usize, usize, f64)>, i: usize, j: usize, v: f64) {
    if v != 0.0 {
        list.push((i, j, v));
    }
}
