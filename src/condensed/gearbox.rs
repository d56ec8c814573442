//! The nonlinear condensed gear drive of eq. (14): the linear condensed operator plus the gear
//! meshes and rolling-element bearings acting at their endpoints, the static load of the
//! torsional couplings (SPEC §7), the static state (16) and the right-hand side.
//!
//! Force split (eq. 3, 6): the linear operator K, D holds each mesh at its mean stiffness k̄ and
//! damping b, and each bearing at its tangent stiffness K_B at the static state with
//! B_B = β_B K_B — the linearised model that is exported, solved for the static state and used
//! for the frequency response. `rhs_dense` adds to it, per coupling, the difference between its
//! full law and that linear part (eq. 6). `rhs` gets the same function by structure: the
//! subsystem blocks without the couplings, then each coupling's full law (SPEC §5–6).

use super::excitation::{harmonic_loads, unbalance_loads, HarmonicLoad, UnbalanceLoad};
use super::{CondensedBuilder, CondensedLinear, CouplingRow, Endpoint, StructuredLinear};
use crate::couplings::{build_meshes, MeshSetupError};
use crate::housing::from_model::build_housing;
use crate::housing::HousingError;
use crate::modal::cache::ModeCache;
use crate::modal::sparse::SparseEigenError;
use crate::modal::{modal_analysis, EigenError};
use crate::model::file::{CouplingSide, RollingElement};
use crate::model::{AxialSupport, BearingModel, Endpoint as ModelEndpoint, Model, NodeId, NodeRef};
use crate::subsystem::from_model::build_subsystems;
use crate::subsystem::DofLabel;
use faer::Mat;
use gearvib_coupling::mesh::{Contact, Flank, FlankEvaluation, GearMesh, PairSet};
use gearvib_coupling::{AxialLaw, RollingBearing, RollingBearingData, RollingElementKind};

/// Why the condensed gearbox could not be built or solved.
#[derive(Debug, thiserror::Error)]
pub enum GearboxError {
    #[error(transparent)]
    Eigen(#[from] EigenError),
    #[error(transparent)]
    SparseEigen(#[from] SparseEigenError),
    #[error(transparent)]
    Housing(#[from] HousingError),
    #[error(transparent)]
    Mesh(#[from] MeshSetupError),
    #[error("bearing `{bearing}`: {message}")]
    Bearing { bearing: String, message: String },
    #[error("excitation `{excitation}`: {message}")]
    Excitation { excitation: String, message: String },
    #[error(
        "the speed can move from {} rad/s to a finite one of the same sense, not to {} rad/s",
        crate::model::short(*.from),
        crate::model::exact(*.to)
    )]
    Speed { from: f64, to: f64 },
    /// Newton found no static state (16). `diagnosis` says where the residual sits and which
    /// couplings and keys are suspect ([`Gearbox::static_failure_diagnosis`]).
    #[error(
        "the static state did not converge: residual ‖R‖ = {} after {iterations} Newton iterations (static load \
         ‖f_E‖ = {}){diagnosis}",
        crate::model::short(*.residual),
        crate::model::short(*.load)
    )]
    StaticState { residual: f64, iterations: usize, load: f64, diagnosis: String },
    /// A shaft that nothing holds axially carries an axial load (a helical mesh, an axial
    /// excitation): its static state would slide it until that load vanished.
    #[error(
        "shaft `{shaft}` is axially free, but {load} loads it axially: no bearing or spring holds its \
         axial position (rolling bearings with axial = \"free\", the default at contact_angle = 0, carry no \
         axial force), so its static state would slide it until that load vanished; {hint}"
    )]
    AxiallyFree {
        shaft: String,
        /// What loads it, e.g. "helical mesh `G1`".
        load: String,
        /// What to do, naming the shaft's bearings.
        hint: String,
    },
}

/// The hint of [`GearboxError::AxiallyFree`] for shaft `s`: which bearings could locate it.
fn axial_hint(model: &Model, s: usize) -> String {
    let on_shaft = |r: &NodeRef| r.subsystem == s;
    let names: Vec<&str> = model
        .bearings
        .iter()
        .filter(|b| on_shaft(&b.inner) || node_of(&b.outer).is_some_and(on_shaft))
        .map(|b| b.name.as_str())
        .collect();
    let what = "axial = \"locating\" (a ball bearing with its free contact angle as contact_angle, a roller \
                bearing with axial_stiffness and axial_clearance)";
    if names.is_empty() {
        format!("give it a bearing with {what}, or a bearing or spring with axial stiffness")
    } else {
        format!("set {what} on one of its bearings ({})", names.join(", "))
    }
}

/// Shafts that carry an axial load but that no bearing or spring of the model holds axially,
/// judged from the model alone (no condensation: what `gearvib check` can afford). A shaft is
/// loaded axially by a mesh of one of its gears with a helix angle ≠ 0 or by an excitation
/// along uz on one of its nodes; it is held by a rolling bearing whose `axial` is not "free",
/// a linear bearing with kzz > 0 or a spring with an axial stiffness > 0 at one of its nodes.
/// [`Gearbox::from_model`] decides on the condensed operator itself (the same verdict for
/// every model these rules describe).
pub fn axially_free_shafts(model: &Model) -> Vec<GearboxError> {
    let mut found = Vec::new();
    for (s, shaft) in model.shafts.iter().enumerate() {
        let on_shaft = |r: &NodeRef| r.subsystem == s;
        let touches = |a: &NodeRef, b: &ModelEndpoint| on_shaft(a) || node_of(b).is_some_and(on_shaft);
        let held = model.bearings.iter().any(|b| {
            touches(&b.inner, &b.outer)
                && match &b.model {
                    BearingModel::Linear(l) => l.kzz > 0.0,
                    BearingModel::Rolling(r) => r.axial != AxialSupport::Free,
                }
        }) || model.springs.iter().any(|sp| touches(&sp.node, &sp.to) && sp.stiffness[2] > 0.0);
        if held {
            continue;
        }
        let mesh = model.meshes.iter().find(|m| {
            [m.driving, m.driven].iter().any(|g| g.shaft == s && model.shafts[g.shaft].gears[g.gear].helix_angle != 0.0)
        });
        let load = match mesh {
            Some(m) => Some(format!("helical mesh `{}`", m.name)),
            None => {
                model.excitations.iter().enumerate().find(|(_, e)| on_shaft(&e.node) && e.component.index() == 2).map(
                    |(i, e)| format!("excitation `{}`", e.name.clone().unwrap_or_else(|| format!("excitation[{i}]"))),
                )
            }
        };
        if let Some(load) = load {
            found.push(GearboxError::AxiallyFree { shaft: shaft.name.clone(), load, hint: axial_hint(model, s) });
        }
    }
    found
}

/// Refuses a shaft whose rigid axial translation meets no stiffness in the condensed linear
/// operator while a helical mesh or an excitation loads it along that translation.
///
/// For each shaft whose modal basis contains its rigid axial translation t (all uz = 1), the
/// translation's modal coordinates are `a = Vᵀ M t` (exact then: `V a = t`), and `aᵀ K a` is
/// the axial stiffness that holds it, N/m. `K` here is the operator without the rolling
/// bearings and without the meshes' own `k̄ (c·a)²` (a mesh couples two shafts, it does not
/// hold them); a rolling bearing holds the shaft if its law carries axial load at all. The
/// shaft is free if the rest is below 1e-9 of the helical mesh's own axial stiffness
/// `k̄ (c·a)²` (for an excitation alone, of the stiffest retained mode's): the rigid mode's
/// round-off measured 1e-15–1e-17 of that on the helical reference gearbox (mesh 7.5e7 N/m
/// axially), the softest plausible axial restraint (1e3 N/m) is 1e-5 of it.
#[allow(clippy::too_many_arguments)]
fn check_axial_restraint(
    model: &Model,
    subsystems: &[crate::subsystem::Subsystem],
    bases: &[crate::modal::ModalBasis],
    offsets: &[usize],
    stiffness: &Mat<f64>,
    meshes: &[MeshCoupling],
    bearings: &[BearingCoupling],
    excitations: &[HarmonicLoad],
) -> Result<(), GearboxError> {
    let m = stiffness.nrows();
    for (s, shaft) in model.shafts.iter().enumerate() {
        let (sub, basis, offset) = (&subsystems[s], &bases[s], offsets[s]);
        let n = sub.dof_count();
        let axial: Vec<bool> = sub.dofs.iter().map(|d| matches!(d, DofLabel::Node { component: 2, .. })).collect();
        let mt: Vec<f64> =
            (0..n).map(|i| (0..n).filter(|&j| axial[j]).map(|j| sub.mass[(i, j)]).sum::<f64>()).collect();
        let mass: f64 = (0..n).filter(|&i| axial[i]).map(|i| mt[i]).sum();
        if mass <= 0.0 {
            continue;
        }
        let k = basis.vectors.ncols();
        let mut a = vec![0.0; m];
        for j in 0..k {
            a[offset + j] = (0..n).map(|i| basis.vectors[(i, j)] * mt[i]).sum();
        }
        // ‖t − V a‖²_M = tᵀMt − ‖a‖² (V is M-orthonormal): not in the basis means the shaft
        // itself holds the translation (a spring to the ground inside it).
        let captured: f64 = a.iter().map(|v| v * v).sum();
        if captured < (1.0 - 1e-6) * mass {
            continue;
        }
        let a_norm = captured.sqrt();
        let row_norm =
            |row: &CouplingRow| row.pieces.iter().flat_map(|(_, c)| c.iter()).map(|v| v * v).sum::<f64>().sqrt();
        let mut load = None;
        let mut mesh_axial = 0.0;
        let mut q = 0.0;
        for i in 0..k {
            for j in 0..k {
                q += a[offset + i] * stiffness[(offset + i, offset + j)] * a[offset + j];
            }
        }
        for mc in meshes {
            let along = mc.row.value(&a);
            q -= mc.mesh.mean_stiffness() * along * along;
            if along.abs() > 1e-9 * row_norm(&mc.row) * a_norm {
                mesh_axial += mc.mesh.mean_stiffness() * along * along;
                load.get_or_insert_with(|| format!("helical mesh `{}`", mc.name));
            }
        }
        for e in excitations {
            if e.row.value(&a).abs() > 1e-9 * row_norm(&e.row) * a_norm {
                load.get_or_insert_with(|| format!("excitation `{}`", e.name));
            }
        }
        let Some(load) = load else { continue };
        let held_by_bearing =
            bearings.iter().any(|b| b.bearing.carries_axial_load() && b.relative_displacement(&a)[2].abs() > 0.5);
        let k_ref = if mesh_axial > 0.0 {
            mesh_axial
        } else {
            (0..k).map(|i| stiffness[(offset + i, offset + i)]).fold(0.0, f64::max) * captured
        };
        if !held_by_bearing && q <= 1e-9 * k_ref {
            return Err(GearboxError::AxiallyFree { shaft: shaft.name.clone(), load, hint: axial_hint(model, s) });
        }
    }
    Ok(())
}

/// How many modes to keep and where to cache the housing's.
#[derive(Debug, Clone)]
pub struct GearboxOptions {
    /// m_s for every shaft and body (the paper's 30); `None`: the model's `analysis.modes`.
    pub shaft_modes: Option<usize>,
    /// m₃ of the housing; `None`: the model's `housing.modes`.
    pub housing_modes: Option<usize>,
    pub cache: Option<ModeCache>,
}

/// A mesh acting on the condensed coordinates: the front flanks' deformation d = c·x and
/// the back flanks' approach d_b = c_b·x (SPEC §5).
#[derive(Debug, Clone)]
pub struct MeshCoupling {
    pub name: String,
    pub mesh: GearMesh,
    /// c: the front (loaded) flanks' row, along their normal n; the linearised mesh K_G, B_G
    /// acts on it.
    pub row: CouplingRow,
    /// c_b: the back flanks' row, along their own normal n_b (the inverse mesh acts here).
    pub back_row: CouplingRow,
    /// Speed of the driving gear per unit driving-shaft speed ω₀ (tooth-count ratios).
    pub speed_ratio: f64,
}

/// A torsional coupling to the outside (motor, brake): a spring to the frame on the node's rz
/// with a pre-twist that makes the constant torque `static_torque` (SPEC §7).
#[derive(Debug, Clone)]
pub struct TorsionalCoupling {
    pub name: String,
    pub endpoint: Endpoint,
    pub stiffness: f64,
    /// k_t·Δφ with the sign of the load (drive: along the rotation; brake: against it), N·m.
    pub static_torque: f64,
    /// +1 or −1: the sign of `static_torque` per unit k_t·Δφ.
    pub sense: f64,
}

impl TorsionalCoupling {
    /// The torque the coupling applies to its shaft, k_t(Δφ − rz), N·m.
    pub fn torque(&self, x: &[f64]) -> f64 {
        self.static_torque - self.stiffness * self.endpoint.displacement(x)[5]
    }
}

impl MeshCoupling {
    /// GD and its rate at time t for the state y = [x; ẋ] (m = x.len()).
    pub fn gearing_deformation(&self, t: f64, y: &[f64], m: usize) -> (f64, f64) {
        self.mesh.gearing_deformation(t, self.row.value(&y[..m]), self.row.value(&y[m..]))
    }

    /// The full mesh law at t for displacement x and velocity v, contact taken from the state.
    #[inline]
    pub fn evaluate(&self, t: f64, x: &[f64], v: &[f64]) -> FlankEvaluation {
        let (d, dd, db, ddb) = self.approaches(x, v);
        self.mesh.evaluate_flanks(t, d, dd, db, ddb)
    }

    /// The mesh law on a fixed branch (contact and Cai pair set held within a step).
    #[inline]
    pub fn evaluate_on(&self, contact: Contact, pairs: PairSet, t: f64, x: &[f64], v: &[f64]) -> FlankEvaluation {
        let (d, dd, db, ddb) = self.approaches(x, v);
        self.mesh.evaluate_flanks_on(contact, pairs, t, d, dd, db, ddb)
    }

    #[inline]
    fn approaches(&self, x: &[f64], v: &[f64]) -> (f64, f64, f64, f64) {
        (self.row.value(x), self.row.value(v), self.back_row.value(x), self.back_row.value(v))
    }

    /// The switching functions `[GD, c − GD_b]` at t for the state y = [x; ẋ] (front contact
    /// where the first is positive, back contact where the second is not).
    #[inline]
    pub fn switching_functions(&self, t: f64, y: &[f64], m: usize) -> [f64; 2] {
        let (gd, _) = self.mesh.gearing_deformation(t, self.row.value(&y[..m]), 0.0);
        let (gd_b, _) = self.mesh.back_gearing_deformation(t, self.back_row.value(&y[..m]), 0.0);
        self.mesh.flank_switching_functions(gd, gd_b)
    }

    /// Adds the flanks' forces of an evaluation as generalised forces, `out −= c·F + c_b·F_b`.
    #[inline]
    fn add_law(&self, e: &FlankEvaluation, out: &mut [f64]) {
        add_row(&self.row, -e.force, out);
        if e.back_force != 0.0 {
            add_row(&self.back_row, -e.back_force, out);
        }
    }

    /// Adds a normal-force correction `extra` (N) along the front row, `out += c·extra`.
    fn add_force(&self, extra: f64, out: &mut [f64]) {
        add_row(&self.row, extra, out);
    }
}

/// `out += row·scale`.
#[inline]
fn add_row(row: &CouplingRow, scale: f64, out: &mut [f64]) {
    for (o, c) in &row.pieces {
        for (j, cj) in c.iter().enumerate() {
            out[o + j] += cj * scale;
        }
    }
}

/// A bearing between an inner-race endpoint and an outer one (or the ground).
#[derive(Debug, Clone)]
pub struct BearingCoupling {
    pub name: String,
    pub bearing: RollingBearing,
    pub inner: Endpoint,
    pub outer: Option<Endpoint>,
    /// K_B in the linear operator (tangent at the static state), N/m.
    pub linear_stiffness: [[f64; 3]; 3],
    /// B_B = β_B K_B, N s/m: the bearing's damping (eq. 4), part of its force law.
    pub linear_damping: [[f64; 3]; 3],
    /// Speed of the inner race per unit driving-shaft speed ω₀ (with the outer race's, it sets
    /// the cage speed).
    pub speed_ratio: f64,
    /// Speed of the outer race per unit ω₀: that of the shaft (or spinning body) it sits on,
    /// 0 in the housing, on the ground or on a non-rotating body.
    pub outer_speed_ratio: f64,
}

impl BearingCoupling {
    /// Relative translation Δ = u_inner − u_outer.
    pub fn relative_displacement(&self, x: &[f64]) -> [f64; 3] {
        let ui = self.inner.translation(x);
        let uo = self.outer.as_ref().map_or([0.0; 3], |o| o.translation(x));
        [ui[0] - uo[0], ui[1] - uo[1], ui[2] - uo[2]]
    }

    /// Rolling elements in contact (a contact line with deflection > 0; ribs not counted) at
    /// displacement x and time t; `scratch` holds at least one value per contact (no
    /// allocation here).
    pub fn loaded_elements(&self, t: f64, x: &[f64], scratch: &mut [f64]) -> usize {
        let deflections = self.element_deflections(t, x, scratch);
        self.bearing.loaded_elements(deflections)
    }

    /// Every contact's deflection (its switching function: one per rolling element, two for a
    /// locating bearing's ±α lines, plus two for ribs) at x and t, in the first
    /// `RollingBearing::contact_count` values of `scratch`.
    pub fn element_deflections<'s>(&self, t: f64, x: &[f64], scratch: &'s mut [f64]) -> &'s [f64] {
        let n = self.bearing.contact_count();
        self.bearing.deflections(t, &self.relative_displacement(x), &mut scratch[..n]);
        &scratch[..n]
    }

    /// The full law on the inner race: Hertz contact of every element plus the damping
    /// B_B Δ̇ (eq. 4), N.
    pub fn force(&self, t: f64, x: &[f64], v: &[f64]) -> [f64; 3] {
        let (delta, rate) = self.relative_pair(x, v);
        self.add_damping(self.bearing.force(t, &delta), &rate)
    }

    /// [`Self::force`] with the contacts held on the branches `loaded` (one per contact, see
    /// `RollingBearing::force_on_branch`).
    pub fn force_on_branch(&self, t: f64, x: &[f64], v: &[f64], loaded: &[bool]) -> [f64; 3] {
        let (delta, rate) = self.relative_pair(x, v);
        self.add_damping(self.bearing.force_on_branch(t, &delta, loaded), &rate)
    }

    /// Δ and Δ̇ in one pass over the rows.
    fn relative_pair(&self, x: &[f64], v: &[f64]) -> ([f64; 3], [f64; 3]) {
        let (mut delta, mut rate) = self.inner.translation_pair(x, v);
        if let Some(o) = &self.outer {
            let (d, r) = o.translation_pair(x, v);
            for c in 0..3 {
                delta[c] -= d[c];
                rate[c] -= r[c];
            }
        }
        (delta, rate)
    }

    /// `f − B_B Δ̇`.
    fn add_damping(&self, mut f: [f64; 3], rate: &[f64; 3]) -> [f64; 3] {
        for (fi, row) in f.iter_mut().zip(&self.linear_damping) {
            *fi -= row[0] * rate[0] + row[1] * rate[1] + row[2] * rate[2];
        }
        f
    }

    /// Adds `Rᵀ k R` of a 3 × 3 matrix on the relative translation (R = R_inner − R_outer) to an
    /// m × m operator.
    fn add_to_operator(&self, k: &[[f64; 3]; 3], target: &mut Mat<f64>) {
        let mut parts = vec![(&self.inner, 1.0)];
        if let Some(o) = &self.outer {
            parts.push((o, -1.0));
        }
        for &(a, sa) in &parts {
            for &(b, sb) in &parts {
                let (na, nb) = (a.rows.ncols(), b.rows.ncols());
                for i in 0..na {
                    // (k R_b)[:, j] contracted with R_a[:, i].
                    let ra = [a.rows[(0, i)], a.rows[(1, i)], a.rows[(2, i)]];
                    let w: [f64; 3] = std::array::from_fn(|q| (0..3).map(|p| ra[p] * k[p][q]).sum());
                    for j in 0..nb {
                        let v = w[0] * b.rows[(0, j)] + w[1] * b.rows[(1, j)] + w[2] * b.rows[(2, j)];
                        target[(a.offset + i, b.offset + j)] += sa * sb * v;
                    }
                }
            }
        }
    }

    /// Adds the force `f` on the inner race (and −f on the outer race) as generalised forces.
    fn add_force(&self, f: [f64; 3], out: &mut [f64]) {
        self.inner.add_translation_force(f, 1.0, out);
        if let Some(o) = &self.outer {
            o.add_translation_force(f, -1.0, out);
        }
    }
}

/// The radial springs (N/m on each bearing's relative displacement) that the static state's
/// fallback follows down to zero: from about a hundredth of a rolling bearing's tangent
/// stiffness by factors of 10 to the real problem (factors of 100 lost the path at 50 µm
/// clearance and 0.001 rad; 10 holds it).
const STATIC_PENALTIES: [f64; 10] = [1e7, 1e6, 1e5, 1e4, 1e3, 1e2, 1e1, 1e0, 1e-1, 0.0];

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// The condensed gear drive at one operating point.
#[derive(Debug, Clone)]
pub struct Gearbox {
    pub linear: CondensedLinear,
    /// Signed speed of the driving shaft ω₀, rad/s.
    pub omega0: f64,
    pub meshes: Vec<MeshCoupling>,
    pub bearings: Vec<BearingCoupling>,
    pub couplings: Vec<TorsionalCoupling>,
    /// Vᵀ f_E: the static torques of the couplings in condensed coordinates.
    pub static_load: Vec<f64>,
    /// The harmonic part of f_E(t) (`[[excitation]]`), added to the static load in the
    /// right-hand side.
    pub excitations: Vec<HarmonicLoad>,
    /// The `[[unbalance]]`s: forces turning with their shafts, added in the right-hand side
    /// like the excitations (zero-mean, outside the static state).
    pub unbalances: Vec<UnbalanceLoad>,
    /// Every housing seat as an endpoint (its RBE3 motion in condensed coordinates), by name:
    /// for recording a seat's motion.
    pub seats: Vec<(String, Endpoint)>,
    /// The housing's nodes (id, position, DOFs within the housing block), for recording the
    /// motion of any point of it (a sensor on the wall); empty without a housing.
    pub housing_nodes: Vec<crate::housing::HousingNode>,
    /// For each mesh with a free-rotating gear: the condensed coordinates of a unit rotation of
    /// that gear alone (its statically undetermined motion inside the backlash).
    pub free_gear_directions: Vec<(usize, Vec<f64>)>,
    /// K of the linear operator (incl. couplings) and D + ω₀G, m × m.
    pub stiffness: Mat<f64>,
    pub damping: Mat<f64>,
    /// The same operator without the meshes and rolling bearings, by structure: what the
    /// right-hand side applies, the couplings then adding their full laws.
    pub structured: StructuredLinear,
    /// K and D (without ω₀G) before the rolling bearings' K_B and B_B: what a load change
    /// starts from.
    base_stiffness: Mat<f64>,
    base_damping: Mat<f64>,
}

/// The static equilibrium (16) under the full coupling laws.
#[derive(Debug, Clone)]
pub struct StaticState {
    pub x: Vec<f64>,
    /// ‖residual‖ of the generalised forces.
    pub residual: f64,
    pub iterations: usize,
}

/// The node of a model endpoint (`None` for the ground).
fn node_of(e: &ModelEndpoint) -> Option<&NodeRef> {
    match e {
        ModelEndpoint::Ground => None,
        ModelEndpoint::Node(r) => Some(r),
    }
}

/// Speed per unit driving speed of a bearing race on `node`: the shaft's, or that of the shaft a
/// body spins with; 0 for the ground, the housing and bodies that do not spin.
fn race_speed_ratio(model: &Model, node: Option<&NodeRef>) -> f64 {
    let Some(r) = node else { return 0.0 };
    let shafts = model.shafts.len();
    let shaft = if r.subsystem < shafts {
        Some(r.subsystem)
    } else {
        model.bodies.get(r.subsystem - shafts).and_then(|body| body.speed_of)
    };
    shaft.map_or(0.0, |s| model.shaft_speed_ratios()[s])
}

fn bearing_data(b: &crate::model::RollingBearing) -> RollingBearingData {
    RollingBearingData {
        elements: b.elements,
        element_kind: match b.element {
            RollingElement::Ball => RollingElementKind::Ball,
            RollingElement::Roller => RollingElementKind::Roller,
        },
        contact_stiffness: b.contact_stiffness,
        clearance: b.clearance,
        contact_angle: b.contact_angle,
        pitch_diameter: b.pitch_diameter,
        element_diameter: b.element_diameter,
        damping_factor: b.damping_factor,
        initial_angle: b.initial_angle,
        // "free" (α = 0) and "one-sided" (α > 0) are the one-line law of SPEC §6 as it always
        // was, "one-sided-reverse" its mirror image; "locating" is the ±α lines, or the ribs of a
        // roller bearing with α = 0.
        axial: match b.axial {
            AxialSupport::Free | AxialSupport::OneSided => AxialLaw::OneSided,
            AxialSupport::OneSidedReverse => AxialLaw::OneSidedReverse,
            AxialSupport::Locating if b.contact_angle == 0.0 && b.element == RollingElement::Roller => {
                AxialLaw::Ribs { stiffness: b.axial_stiffness, clearance: b.axial_clearance }
            }
            AxialSupport::Locating => AxialLaw::Locating,
        },
    }
}

impl Gearbox {
    /// Condense `model` at its operating point and find its static state.
    pub fn from_model(model: &Model, options: &GearboxOptions) -> Result<(Self, StaticState), GearboxError> {
        Self::from_model_observed(model, options, &mut |_, _| {})
    }

    /// [`Gearbox::from_model`], telling `housing_progress` (with the housing's name) how far
    /// the reduction of a housing has got — the long step of condensing a drive with a large
    /// housing (crate::modal::sparse::LanczosProgress; nothing when the modes come from the
    /// cache). The observer does not change the result.
    pub fn from_model_observed(
        model: &Model,
        options: &GearboxOptions,
        housing_progress: &mut dyn FnMut(&str, &crate::modal::sparse::LanczosProgress),
    ) -> Result<(Self, StaticState), GearboxError> {
        let subsystems = build_subsystems(model);
        let shaft_modes = options.shaft_modes.unwrap_or(model.analysis.modes);
        let mut builder = CondensedBuilder::new();
        let mut blocks = Vec::new();
        let mut bases = Vec::new();
        for s in &subsystems {
            let basis = modal_analysis(s, Some(shaft_modes))?;
            blocks.push(builder.add_dense(s, &basis));
            bases.push(basis);
        }
        let housing = build_housing(model)?;
        let housing_block = match &housing {
            Some(h) => {
                let count = options.housing_modes.or(model.housing.as_ref().map(|h| h.modes)).unwrap_or(100);
                let modes = h.reduce_observed(count, options.cache.as_ref(), &mut |p| housing_progress(&h.name, p))?;
                Some(builder.add_sparse(&h.name, &modes.modes, h.damping.as_ref(), &h.structural_damping))
            }
            None => None,
        };
        let n_rotors = subsystems.len();
        // Endpoint of a node reference (a shaft/body node, or a housing seat).
        let endpoint = |b: &CondensedBuilder, r: &NodeRef| -> Option<Endpoint> {
            match (&r.node, r.subsystem < n_rotors) {
                (NodeId::Index(k), true) => Some(b.node_endpoint(
                    blocks[r.subsystem],
                    std::array::from_fn(|c| subsystems[r.subsystem].dof_index(*k, c)),
                )),
                (NodeId::Seat(i), false) => {
                    let h = housing.as_ref()?;
                    let name = &model.housing.as_ref()?.seats.get(*i)?.name;
                    let seat = h.seats.iter().find(|s| &s.name == name)?;
                    Some(b.seat_endpoint(housing_block?, &seat.link))
                }
                _ => None,
            }
        };

        // Meshes: the gear's endpoint uses its own rotation DOF if it turns freely.
        let built = build_meshes(model)?;
        let gear_ratios = model.gear_speed_ratios();
        let mut meshes = Vec::new();
        let mut free_gear_directions = Vec::new();
        for (m, bm) in model.meshes.iter().zip(built) {
            let gear_endpoint = |b: &CondensedBuilder, g: crate::model::GearRef| -> Endpoint {
                let shaft = &model.shafts[g.shaft];
                let gear = &shaft.gears[g.gear];
                let sub = &subsystems[g.shaft];
                let mut dofs: [Option<usize>; 6] = std::array::from_fn(|c| sub.dof_index(gear.node, c));
                if gear.free_rotating {
                    dofs[5] = sub
                        .dofs
                        .iter()
                        .position(|d| matches!(d, DofLabel::FreeGearRotation { gear: n, .. } if *n == gear.name));
                }
                b.node_endpoint(blocks[g.shaft], dofs)
            };
            let (ei, ej) = (gear_endpoint(&builder, m.driving), gear_endpoint(&builder, m.driven));
            let geometry = bm.mesh.geometry();
            let row = CouplingRow::from_endpoints(&ei, geometry.delta_driving(), &ej, geometry.delta_driven());
            let back = geometry.flank(Flank::Back);
            let back_row = CouplingRow::from_endpoints(&ei, back.delta_driving(), &ej, back.delta_driven());
            builder.add_scalar(row.clone(), bm.mesh.mean_stiffness(), m.damping);
            for g in [m.driving, m.driven] {
                let gear = &model.shafts[g.shaft].gears[g.gear];
                if !gear.free_rotating {
                    continue;
                }
                // a = Vᵀ M e_g: the modal coordinates of a unit rotation of the gear alone (exact
                // when that motion lies in the retained basis, as a rigid-body mode does).
                let sub = &subsystems[g.shaft];
                let Some(dof) = sub
                    .dofs
                    .iter()
                    .position(|d| matches!(d, DofLabel::FreeGearRotation { gear: n, .. } if *n == gear.name))
                else {
                    continue;
                };
                let basis = &bases[g.shaft];
                let offset = builder.block_offset(blocks[g.shaft]);
                let mut full = vec![0.0; offset + basis.vectors.ncols()];
                for j in 0..basis.vectors.ncols() {
                    full[offset + j] = (0..sub.dof_count()).map(|i| basis.vectors[(i, j)] * sub.mass[(i, dof)]).sum();
                }
                free_gear_directions.push((meshes.len(), full));
            }
            let speed_ratio = gear_ratios[m.driving.shaft][m.driving.gear];
            meshes.push(MeshCoupling { name: m.name.clone(), mesh: bm.mesh, row, back_row, speed_ratio });
        }

        // Rolling bearings (linear bearings to the ground are inside the shafts already; linear
        // bearings between subsystems are springs of the condensed model).
        let shaft_speeds = model.shaft_speeds();
        let mut bearings = Vec::new();
        for b in &model.bearings {
            let err = |message: String| GearboxError::Bearing { bearing: b.name.clone(), message };
            let inner =
                endpoint(&builder, &b.inner).ok_or_else(|| err("inner race is not on a shaft or body node".into()))?;
            let outer = match &b.outer {
                ModelEndpoint::Ground => None,
                ModelEndpoint::Node(r) => {
                    Some(endpoint(&builder, r).ok_or_else(|| err("outer race endpoint not found".into()))?)
                }
            };
            match &b.model {
                BearingModel::Linear(l) => {
                    if outer.is_some() {
                        let mut k = [[0.0; 6]; 6];
                        let mut c = [[0.0; 6]; 6];
                        (k[0][0], k[0][1], k[1][0], k[1][1], k[2][2], k[3][3], k[4][4]) =
                            (l.kxx, l.kxy, l.kyx, l.kyy, l.kzz, l.krx, l.kry);
                        (c[0][0], c[0][1], c[1][0], c[1][1], c[2][2]) = (l.cxx, l.cxy, l.cyx, l.cyy, l.czz);
                        builder.add_spring(inner, outer, k, c);
                    }
                }
                BearingModel::Rolling(r) => {
                    // Both races turn with what they sit on: the cage speed needs both.
                    let speed_ratio = race_speed_ratio(model, Some(&b.inner));
                    let outer_speed_ratio = race_speed_ratio(model, node_of(&b.outer));
                    let omega0 = model.operating.driving_speed();
                    let bearing =
                        RollingBearing::new(&bearing_data(r), speed_ratio * omega0, outer_speed_ratio * omega0)
                            .map_err(|e| err(e.to_string()))?;
                    bearings.push(BearingCoupling {
                        name: b.name.clone(),
                        bearing,
                        inner,
                        outer,
                        linear_stiffness: [[0.0; 3]; 3],
                        linear_damping: [[0.0; 3]; 3],
                        speed_ratio,
                        outer_speed_ratio,
                    });
                }
            }
        }

        // The couplings' senses: drive torque in the sense of rotation, brake torque against it
        // (SPEC §7); their torques are set with the load below.
        let base = builder.clone().build();
        let mut couplings = Vec::new();
        for c in &model.couplings {
            if let Some(e) = endpoint(&builder, &c.node) {
                let w = if c.node.subsystem < model.shafts.len() { shaft_speeds[c.node.subsystem] } else { 0.0 };
                let spin = if w != 0.0 { w.signum() } else { model.operating.spin };
                let sense = match c.side {
                    CouplingSide::Drive => spin,
                    CouplingSide::Brake => -spin,
                };
                couplings.push(TorsionalCoupling {
                    name: c.name.clone(),
                    endpoint: e,
                    stiffness: c.torsional_stiffness,
                    static_torque: 0.0,
                    sense,
                });
            }
        }

        let omega0 = model.operating.driving_speed();
        let excitations = harmonic_loads(model, &subsystems, housing.as_ref(), omega0, |r| endpoint(&builder, r))?;
        let unbalances = unbalance_loads(model, omega0, |r| endpoint(&builder, r))?;
        let structured = builder.structured(omega0);
        let seats = match (&housing, housing_block) {
            (Some(h), Some(block)) => {
                h.seats.iter().map(|seat| (seat.name.clone(), builder.seat_endpoint(block, &seat.link))).collect()
            }
            _ => Vec::new(),
        };
        let offsets: Vec<usize> = blocks.iter().map(|&b| builder.block_offset(b)).collect();
        check_axial_restraint(model, &subsystems, &bases, &offsets, &base.stiffness, &meshes, &bearings, &excitations)?;
        let m = base.size();
        let housing_nodes = housing.as_ref().map(|h| h.nodes.clone()).unwrap_or_default();
        let mut gearbox = Gearbox {
            seats,
            housing_nodes,
            structured,
            stiffness: base.stiffness.clone(),
            damping: Mat::zeros(m, m),
            base_stiffness: base.stiffness.clone(),
            base_damping: base.damping.clone(),
            linear: base,
            omega0,
            meshes,
            bearings,
            couplings,
            free_gear_directions: free_gear_directions
                .into_iter()
                .map(|(k, mut d)| {
                    d.resize(m, 0.0);
                    (k, d)
                })
                .collect(),
            static_load: vec![0.0; m],
            excitations,
            unbalances,
        };
        let state = gearbox.set_load(model.operating.load_twist)?;
        Ok((gearbox, state))
    }

    /// Loads the drive with the twist Δφ (rad) of its torsional couplings (SPEC §7) and finds
    /// the static state (16) there, without condensing again: the couplings' torques k_t Δφ,
    /// the static load, the static state, and the bearings' tangent stiffness K_B and damping
    /// B_B = β_B K_B at that state (in the linear operator and in the bearings' laws). What a
    /// load sweep changes per step; the modes and meshes stay.
    pub fn set_load(&mut self, twist: f64) -> Result<StaticState, GearboxError> {
        self.static_load.iter_mut().for_each(|v| *v = 0.0);
        for c in &mut self.couplings {
            c.static_torque = c.stiffness * twist * c.sense;
            for j in 0..c.endpoint.rows.ncols() {
                self.static_load[c.endpoint.offset + j] += c.endpoint.rows[(5, j)] * c.static_torque;
            }
        }
        // The static state with the bearings out of the linear operator (their laws act in
        // full), then the tangent K_B there.
        self.stiffness = self.base_stiffness.clone();
        for b in &mut self.bearings {
            b.linear_stiffness = [[0.0; 3]; 3];
            b.linear_damping = [[0.0; 3]; 3];
        }
        let state = self.static_state()?;
        let (mut k, mut d) = (self.base_stiffness.clone(), self.base_damping.clone());
        for b in &mut self.bearings {
            let delta = b.relative_displacement(&state.x);
            b.linear_stiffness = b.bearing.tangent_stiffness(0.0, &delta);
            b.linear_damping = b.bearing.damping_matrix(&b.linear_stiffness);
            b.add_to_operator(&b.linear_stiffness, &mut k);
            b.add_to_operator(&b.linear_damping, &mut d);
        }
        self.stiffness = k.clone();
        self.linear.stiffness = k;
        self.linear.damping = d;
        self.refresh_damping();
        Ok(state)
    }

    /// Changes the damping b of mesh `mesh` (N s/m) in its law and in the linear operator — the
    /// step of a damping sweep (the paper's Figs. 7–8), without condensing again.
    pub fn set_mesh_damping(&mut self, mesh: usize, damping: f64) -> Result<(), GearboxError> {
        let mc = &mut self.meshes[mesh];
        let change = damping - mc.mesh.law().damping();
        mc.mesh.law_mut().set_damping(damping).map_err(|source| MeshSetupError { mesh: mc.name.clone(), source })?;
        mc.row.add_outer_product(change, &mut self.linear.damping);
        mc.row.add_outer_product(change, &mut self.damping);
        Ok(())
    }

    /// Changes the backlash c of mesh `mesh` (m): it enters only the mesh's law, not the
    /// linear operator — the step of a backlash sweep.
    pub fn set_mesh_backlash(&mut self, mesh: usize, backlash: f64) -> Result<(), GearboxError> {
        let mc = &mut self.meshes[mesh];
        mc.mesh.law_mut().set_backlash(backlash).map_err(|source| MeshSetupError { mesh: mc.name.clone(), source })?;
        Ok(())
    }

    /// Scales the transmission-error amplitudes of mesh `mesh` to `scale` times the model's
    /// (the kinematic excitation of a TE sweep; the linear operator does not contain it).
    pub fn set_transmission_error_scale(&mut self, mesh: usize, scale: f64) -> Result<(), GearboxError> {
        let mc = &mut self.meshes[mesh];
        mc.mesh
            .transmission_error_mut()
            .set_amplitude_scale(scale)
            .map_err(|source| MeshSetupError { mesh: mc.name.clone(), source })?;
        Ok(())
    }

    pub fn size(&self) -> usize {
        self.stiffness.nrows()
    }

    /// Longest drive period [`Gearbox::drive_period`] looks for, in first-mesh periods: beyond
    /// it a record window long enough to see a drive period twice would be thousands of mesh
    /// periods, and the tooth numbers are effectively incommensurate.
    pub const MAX_DRIVE_PERIOD: usize = 1000;

    /// The drive period in periods of the first mesh: the smallest n ≤
    /// [`Gearbox::MAX_DRIVE_PERIOD`] such that n·T₁ is a whole number of periods of every
    /// mesh, of every harmonic excitation and of every shaft with an unbalance — the period
    /// after which the gear and load excitation repeats as a whole (23 on the reference
    /// gearbox: one revolution of the driving shaft, whose pinions have 23 and 30 teeth).
    /// `None` if there is none up to the limit (an excitation at a fixed frequency, say).
    /// The rolling bearings' roller passing is not counted: its frequency follows from the
    /// bearing geometry and is as good as never commensurate with the teeth, so it stays a
    /// blur on the drive period's samples.
    pub fn drive_period(&self) -> Option<usize> {
        let first = 1.0 / self.meshes.first()?.mesh.period();
        let mut hz: Vec<f64> = self.meshes.iter().map(|m| 1.0 / m.mesh.period()).collect();
        hz.extend(self.excitations.iter().map(|e| e.frequency_hz()));
        hz.extend(self.unbalances.iter().map(|u| (u.speed_ratio * self.omega0).abs() / (2.0 * std::f64::consts::PI)));
        // Frequency ratios of tooth and speed ratios are rational up to round-off.
        let whole = |x: f64| (x - x.round()).abs() <= 1e-9 * x.abs().max(1.0);
        (1..=Self::MAX_DRIVE_PERIOD).find(|&n| hz.iter().all(|f| whole(n as f64 * f / first)))
    }

    /// Moves the drive to another speed ω₀ (rad/s, signed like the model's) without condensing
    /// again: the speed enters only through the gyroscopic term ω₀G, the mesh periods (Cai's
    /// stiffness, transmission error), the cage speeds and the frequencies of excitations by
    /// order; modes, couplings and the static state (16) do not depend on it. What a speed
    /// sweep changes per step. The sense of rotation must stay (it decides which flanks carry
    /// the load).
    pub fn set_driving_speed(&mut self, omega0: f64) -> Result<(), GearboxError> {
        if !(omega0.is_finite() && omega0 != 0.0 && omega0.signum() == self.omega0.signum()) {
            return Err(GearboxError::Speed { from: self.omega0, to: omega0 });
        }
        for mc in &mut self.meshes {
            mc.mesh
                .set_driving_speed(mc.speed_ratio * omega0)
                .map_err(|source| MeshSetupError { mesh: mc.name.clone(), source })?;
        }
        for b in &mut self.bearings {
            b.bearing.set_race_speeds(b.speed_ratio * omega0, b.outer_speed_ratio * omega0);
        }
        for e in &mut self.excitations {
            e.set_driving_speed(omega0);
        }
        for u in &mut self.unbalances {
            u.set_driving_speed(omega0);
        }
        self.structured.set_speed(omega0);
        self.omega0 = omega0;
        self.refresh_damping();
        Ok(())
    }

    /// `damping = D + ω₀G` from the linear operator's parts at the current speed.
    fn refresh_damping(&mut self) {
        let m = self.size();
        let (d, g) = (&self.linear.damping, &self.linear.gyroscopic);
        self.damping = Mat::from_fn(m, m, |i, j| d[(i, j)] + self.omega0 * g[(i, j)]);
    }

    /// The right-hand side of eq. (14) in first-order form, `y = [x; ẋ]`, `dy = [ẋ; ẍ]`:
    /// `ẍ = Vᵀf_E(t) − K x − (D + ω₀G) ẋ + f_couplings(t, x, ẋ)`, f_E(t) the couplings' static
    /// torques plus the harmonic excitations and the unbalances' rotating forces.
    ///
    /// Evaluated by structure, not with the dense K and D: the subsystem blocks and linear
    /// springs through [`StructuredLinear`], then every mesh and rolling bearing adds its full
    /// force law at its endpoints (the linearised part k̄, b, K_B, B_B and the correction of
    /// eq. (6) cancel exactly, so neither is formed). Allocation-free.
    pub fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (x, v, acc) = self.structured_part(t, y, dy);
        for mc in &self.meshes {
            mc.add_law(&mc.evaluate(t, x, v), acc);
        }
        self.add_bearing_laws(t, x, v, acc);
    }

    /// [`Gearbox::rhs`] with each mesh held on a fixed branch (flank contact and Cai pair set)
    /// and each rolling-bearing contact on its side (`loaded`: one flag per contact, the
    /// bearings' contacts one after another), as the integrator requires between located
    /// switches (SPEC §8).
    pub fn rhs_on_branch(&self, t: f64, y: &[f64], dy: &mut [f64], branch: &[(Contact, PairSet)], loaded: &[bool]) {
        let (x, v, acc) = self.structured_part(t, y, dy);
        for (mc, &(contact, pairs)) in self.meshes.iter().zip(branch) {
            mc.add_law(&mc.evaluate_on(contact, pairs, t, x, v), acc);
        }
        let mut at = 0;
        for b in &self.bearings {
            let n = b.bearing.contact_count();
            b.add_force(b.force_on_branch(t, x, v, &loaded[at..at + n]), acc);
            at += n;
        }
    }

    /// The central difference `(f(y + h w) − f(y − h w)) / (2h)` of [`Gearbox::rhs_on_branch`]
    /// along a tangent `w = [w_x; w_v]`, by structure: the linear part `[w_v; −K_s w_x −
    /// D_s w_v]` and the bearings' damping are applied exactly (they are linear), and only the
    /// coupling laws are differenced, on their few coordinates — a mesh's approaches `d ± h
    /// c·w`, a bearing's relative translation `Δ ± h R w` (both linear in the state). The
    /// same difference as two full right-hand sides, up to rounding (the linear part even
    /// without its cancellation), at about the cost of one: what a variational equation
    /// needs per tangent and stage.
    #[allow(clippy::too_many_arguments)]
    pub fn rhs_difference_on_branch(
        &self,
        t: f64,
        y: &[f64],
        w: &[f64],
        h: f64,
        branch: &[(Contact, PairSet)],
        loaded: &[bool],
        out: &mut [f64],
    ) {
        let m = self.size();
        let (x, v) = y.split_at(m);
        let (wx, wv) = w.split_at(m);
        let (dx, acc) = out.split_at_mut(m);
        dx.copy_from_slice(wv);
        acc.fill(0.0);
        self.structured.subtract(wx, wv, acc);
        let scale = 0.5 / h;
        for (mc, &(contact, pairs)) in self.meshes.iter().zip(branch) {
            let (d, dd, db, ddb) = mc.approaches(x, v);
            let (wd, wdd, wdb, wddb) = mc.approaches(wx, wv);
            let plus =
                mc.mesh.evaluate_flanks_on(contact, pairs, t, d + h * wd, dd + h * wdd, db + h * wdb, ddb + h * wddb);
            let minus =
                mc.mesh.evaluate_flanks_on(contact, pairs, t, d - h * wd, dd - h * wdd, db - h * wdb, ddb - h * wddb);
            add_row(&mc.row, -(plus.force - minus.force) * scale, acc);
            let back = plus.back_force - minus.back_force;
            if back != 0.0 {
                add_row(&mc.back_row, -back * scale, acc);
            }
        }
        let mut at = 0;
        for b in &self.bearings {
            let n = b.bearing.contact_count();
            let (delta, _) = b.relative_pair(x, v);
            let (dw, rate_w) = b.relative_pair(wx, wv);
            let shifted = |sign: f64| -> [f64; 3] { std::array::from_fn(|c| delta[c] + sign * h * dw[c]) };
            let fp = b.bearing.force_on_branch(t, &shifted(1.0), &loaded[at..at + n]);
            let fm = b.bearing.force_on_branch(t, &shifted(-1.0), &loaded[at..at + n]);
            let diff: [f64; 3] = std::array::from_fn(|c| (fp[c] - fm[c]) * scale);
            b.add_force(b.add_damping(diff, &rate_w), acc);
            at += n;
        }
    }

    /// `dy = [ẋ; Vᵀf_E(t) − K_s x − D_s ẋ]` by structure; returns x, ẋ and the acceleration
    /// part of `dy` for the couplings to add to.
    fn structured_part<'a>(&self, t: f64, y: &'a [f64], dy: &'a mut [f64]) -> (&'a [f64], &'a [f64], &'a mut [f64]) {
        let m = self.size();
        let (x, v) = y.split_at(m);
        let (dx, acc) = dy.split_at_mut(m);
        dx.copy_from_slice(v);
        acc.copy_from_slice(&self.static_load);
        self.excitations.iter().for_each(|e| e.add_load(t, acc));
        self.unbalances.iter().for_each(|u| u.add_load(t, acc));
        self.structured.subtract(x, v, acc);
        (x, v, acc)
    }

    /// Every rolling bearing's full law, Hertz contact plus its damping B_B Δ̇.
    fn add_bearing_laws(&self, t: f64, x: &[f64], v: &[f64], out: &mut [f64]) {
        for b in &self.bearings {
            b.add_force(b.force(t, x, v), out);
        }
    }

    /// The right-hand side through the assembled dense K and D plus the coupling corrections
    /// of eq. (6) — the textbook form of (14), kept as the reference that [`Gearbox::rhs`] is
    /// tested against and as the benchmark's floor.
    pub fn rhs_dense(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let m = self.size();
        self.linear_part(t, y, dy);
        self.add_coupling_forces(t, &y[..m], &y[m..], &mut dy[m..]);
    }

    /// `dy = [ẋ; Vᵀf_E(t) − K x − (D + ω₀G) ẋ]`: the linear part, by two dense products
    /// straight into `dy`.
    fn linear_part(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        use faer::linalg::matmul::matmul;
        use faer::{Accum, MatMut, MatRef, Par};
        let m = self.size();
        let (x, v) = y.split_at(m);
        let (dx, acc) = dy.split_at_mut(m);
        dx.copy_from_slice(v);
        acc.copy_from_slice(&self.static_load);
        self.excitations.iter().for_each(|e| e.add_load(t, acc));
        self.unbalances.iter().for_each(|u| u.add_load(t, acc));
        let mut out = MatMut::from_column_major_slice_mut(acc, m, 1);
        matmul(
            out.as_mut(),
            Accum::Add,
            self.stiffness.as_ref(),
            MatRef::from_column_major_slice(x, m, 1),
            -1.0,
            Par::Seq,
        );
        matmul(
            out.as_mut(),
            Accum::Add,
            self.damping.as_ref(),
            MatRef::from_column_major_slice(v, m, 1),
            -1.0,
            Par::Seq,
        );
    }

    /// The bearings' remainders `F_Hertz(Δ) + K_B Δ` as generalised forces.
    fn add_bearing_forces(&self, t: f64, x: &[f64], out: &mut [f64]) {
        for b in &self.bearings {
            let delta = b.relative_displacement(x);
            b.add_force(b.bearing.remainder(t, &delta, &b.linear_stiffness), out);
        }
    }

    /// Generalised coupling forces beyond the linear operator, for displacement x and velocity
    /// v at time t, added into `out` (allocation-free).
    pub fn add_coupling_forces(&self, t: f64, x: &[f64], v: &[f64], out: &mut [f64]) {
        for mc in &self.meshes {
            let (d, dd) = (mc.row.value(x), mc.row.value(v));
            let e = mc.evaluate(t, x, v);
            // Linear part in the operator: k̄ d + b ḋ along the front row; the law gives F
            // there and F_b along the back row.
            mc.add_force(mc.mesh.mean_stiffness() * d + mc.mesh.law().damping() * dd, out);
            mc.add_law(&e, out);
        }
        self.add_bearing_forces(t, x, out);
    }

    /// Static residual R(x) = f_E − K x + f_couplings(x) of eq. (16): the static load only, no
    /// kinematic excitation — meshes at their mean stiffness without transmission error (its
    /// rate at t = 0 would otherwise act through the mesh damping, eq. 7), bearings at t = 0.
    ///
    /// `penalty` (N/m) adds a radial spring −penalty·(Δx, Δy) on every bearing's relative
    /// displacement: the continuation of [`Self::static_state`] for a shaft that floats in its
    /// clearance; 0 for the real residual.
    fn static_residual(&self, x: &[f64], penalty: f64, out: &mut [f64]) {
        let m = self.size();
        for i in 0..m {
            let kx: f64 = (0..m).map(|j| self.stiffness[(i, j)] * x[j]).sum();
            out[i] = self.static_load[i] - kx;
        }
        for mc in &self.meshes {
            let (d, d_b) = (mc.row.value(x), mc.back_row.value(x));
            let (k, law) = (mc.mesh.mean_stiffness(), mc.mesh.law());
            let f = law.flank_forces(law.contact(d, d_b), k, d, 0.0, d_b, 0.0);
            mc.add_force(k * d - f.front, out);
            add_row(&mc.back_row, -f.back, out);
        }
        self.add_bearing_forces(0.0, x, out);
        if penalty > 0.0 {
            for b in &self.bearings {
                let delta = b.relative_displacement(x);
                b.add_force([-penalty * delta[0], -penalty * delta[1], 0.0], out);
            }
        }
    }

    /// Why no static state was found, as `; ...` clauses in the model's terms: where the
    /// residual R is largest (block and mode), the coupling it pulls hardest on, and the states
    /// of the couplings that point at a key (an unloaded bearing and its clearance, a bearing
    /// without contact angle under an axial residual, an open mesh and its backlash, a mesh
    /// deformed by more than a tooth depth, the load twist).
    ///
    /// R is the unbalanced generalised force in mass-normalised modal coordinates, so `rows·R`
    /// at a point is the acceleration that force would give it (m/s²): comparable between
    /// bearings and meshes, and its direction tells an axial from a radial imbalance.
    pub fn static_failure_diagnosis(&self, x: &[f64], r: &[f64]) -> String {
        use crate::model::{exact, short};
        let mut clauses = Vec::new();
        let largest = r.iter().enumerate().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        if let Some((i, _)) = largest {
            if let Some(b) = self.linear.blocks.iter().find(|b| i >= b.offset && i < b.offset + b.count()) {
                let k = i - b.offset;
                let top = b.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l.abs()));
                let lambda = b.eigenvalues[k];
                let kind = if lambda.abs() <= 1e-10 * top {
                    "a rigid-body mode: only the couplings hold it".to_string()
                } else {
                    format!("{} Hz", short(lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)))
                };
                clauses.push(format!("the residual is largest in mode {} of `{}` ({kind})", k + 1, b.name));
            }
        }
        // The coupling the residual pulls hardest on, by the acceleration it gives there.
        let direction = |a: &[f64; 3]| {
            if a[2].abs() > a[0].hypot(a[1]) {
                "axially"
            } else {
                "radially"
            }
        };
        let bearing_pull: Vec<[f64; 3]> = self.bearings.iter().map(|b| b.relative_displacement(r)).collect();
        let mut pull: Vec<(f64, String)> = self
            .bearings
            .iter()
            .zip(&bearing_pull)
            .map(|(b, a)| {
                let size = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                (size, format!("bearing `{}` ({} m/s² between its races, {})", b.name, short(size), direction(a)))
            })
            .collect();
        pull.extend(self.meshes.iter().map(|mc| {
            let a = mc.row.value(r).abs();
            (a, format!("mesh `{}` ({} m/s² along its line of action)", mc.name, short(a)))
        }));
        if let Some((size, what)) = pull.iter().max_by(|a, b| a.0.total_cmp(&b.0)) {
            if *size > 0.0 {
                clauses.push(format!("it pulls hardest on {what}"));
            }
        }
        let mut suspects = Vec::new();
        let mut scratch = Vec::new();
        for (b, a) in self.bearings.iter().zip(&bearing_pull) {
            let data = b.bearing.data();
            let n = b.bearing.element_count();
            scratch.resize(n, 0.0);
            let loaded = b.loaded_elements(0.0, x, &mut scratch);
            let delta = b.relative_displacement(x);
            let (axial, radial) = (delta[2].abs(), delta[0].hypot(delta[1]));
            if data.clearance < 0.0 {
                suspects.push(format!("bearing `{}`: clearance = {} m is a preload", b.name, exact(data.clearance)));
            }
            // Hertz deflections are micrometres: races a millimetre apart beyond the clearance
            // mean that nothing holds that direction.
            let far = 1e-3 + data.clearance.max(0.0);
            if data.contact_angle == 0.0 && (axial > far || a[2].abs() > a[0].hypot(a[1])) {
                suspects.push(format!(
                    "bearing `{}` has contact_angle = 0 and carries no axial load, yet its races have moved {} m \
                     apart axially: an axial force (a helical mesh?) that nothing holds",
                    b.name,
                    short(axial)
                ));
            } else if axial.max(radial) > far {
                suspects.push(format!(
                    "the races of bearing `{}` have moved {} m apart {}: nothing holds that direction",
                    b.name,
                    short(axial.max(radial)),
                    if axial > radial { "axially" } else { "radially" }
                ));
            }
            if loaded == 0 {
                suspects.push(format!(
                    "bearing `{}` has none of its {n} elements in contact (clearance = {} m, radial displacement {} m)",
                    b.name,
                    exact(data.clearance),
                    short(delta[0].hypot(delta[1]))
                ));
            }
        }
        for mc in &self.meshes {
            let law = mc.mesh.law();
            let (d, d_b) = (mc.row.value(x), mc.back_row.value(x));
            let depth = 2.25 * mc.mesh.geometry().data().normal_module;
            if !law.contact(d, d_b).front && !law.contact(d, d_b).back {
                suspects.push(format!(
                    "mesh `{}` carries no load: its deformation {} m lies inside its backlash = {} m",
                    mc.name,
                    short(d),
                    exact(law.backlash())
                ));
            } else if d.abs() > depth {
                suspects.push(format!(
                    "mesh `{}` deforms by {} m, more than a tooth depth ({} m)",
                    mc.name,
                    short(d),
                    short(depth)
                ));
            }
        }
        if let Some(c) = self.couplings.iter().find(|c| c.stiffness * c.sense != 0.0) {
            let twist = c.static_torque / (c.stiffness * c.sense);
            let torques: Vec<String> =
                self.couplings.iter().map(|c| format!("`{}` {} N m", c.name, short(c.static_torque))).collect();
            suspects.push(format!(
                "operating.load_twist = {} rad (--load) loads the couplings with {}",
                exact(twist),
                torques.join(", ")
            ));
        }
        if !suspects.is_empty() {
            clauses.push(format!("suspects: {}", suspects.join("; ")));
        }
        clauses.iter().map(|c| format!("; {c}")).collect()
    }

    /// Puts every free-rotating gear in the middle of its backlash (GD = −c/2). Such a gear is
    /// held by nothing but its mesh, so its static position is undetermined, and its mesh can
    /// carry no static force. Held there, the mesh stays open: Newton never meets the mesh
    /// law's kink at GD = 0. Left free, Newton pushed the gear onto that kink and, with the
    /// couplings 0.77 times as stiff as the reference gearbox's, stalled at 5e-7 of the load
    /// at several light loads. Moving the gear along its own rotation changes no other force.
    fn centre_free_gears(&self, x: &mut [f64]) {
        for (k, dir) in &self.free_gear_directions {
            let mc = &self.meshes[*k];
            let slope = mc.row.value(dir);
            if slope.abs() > 0.0 {
                let (gd, _) = mc.mesh.gearing_deformation(0.0, mc.row.value(x), 0.0);
                let alpha = (-0.5 * mc.mesh.law().backlash() - gd) / slope;
                for (xi, di) in x.iter_mut().zip(dir) {
                    *xi += alpha * di;
                }
            }
        }
    }

    /// Newton (Levenberg–Marquardt damped, finite-difference Jacobian) on the full coupling laws
    /// from the linear solution of (16), every free gear held in the middle of its backlash
    /// ([`Self::centre_free_gears`]). Other rigid directions held only by contacts that are
    /// open stay where the linear solution put them.
    pub fn static_state(&self) -> Result<StaticState, GearboxError> {
        let m = self.size();
        // Residual targets relative to the load, with an absolute floor for an unloaded drive
        // (whose residual is round-off of the internal forces, ~1e-13 N).
        let scale = self.static_load.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let (target, accept) = ((1e-13 * scale).max(1e-12), (1e-6 * scale).max(1e-9));
        // First guess: K x = f_E with a little regularisation for rigid directions. K is the
        // operator without the bearings' tangent stiffness, whatever the current linearisation:
        // the residual is the same function either way, but a guess from a tangent K_B taken at
        // another load (a load sweep's chain start) left Newton stuck at 10 N on the reference
        // gearbox at Δφ = 0.001.
        let k_max = (0..m).map(|i| self.base_stiffness[(i, i)].abs()).fold(0.0f64, f64::max).max(1.0);
        let reg = Mat::from_fn(m, m, |i, j| self.base_stiffness[(i, j)] + if i == j { 1e-9 * k_max } else { 0.0 });
        let rhs = Mat::from_fn(m, 1, |i, _| self.static_load[i]);
        let mut x: Vec<f64> = {
            let lu = reg.partial_piv_lu();
            let sol = faer::linalg::solvers::Solve::solve(&lu, &rhs);
            (0..m).map(|i| sol[(i, 0)]).collect()
        };
        let guess = x.clone();
        let (res, mut iterations) = self.static_newton(&mut x, 0.0, target, accept, k_max);
        if res.is_nan() || res > accept {
            // A shaft whose mesh pushes it across a large bearing clearance at light load: Newton
            // overshoots back from deep contact into the clearance, where no roller touches,
            // the residual does not change along the shaft's radial motion, and the damped
            // step finds no descent. A radial spring on every bearing (`penalty`, N/m) gives
            // that motion a stiffness; followed down to zero from the first guess, the shaft
            // reaches its contact with the spring still there to guide Newton.
            x = guess;
            for penalty in STATIC_PENALTIES {
                iterations += self.static_newton(&mut x, penalty, target, accept, k_max).1;
            }
        }
        let mut r = vec![0.0; m];
        self.static_residual(&x, 0.0, &mut r);
        let res_final = norm(&r);
        if res_final.is_nan() || res_final > accept {
            let load = norm(&self.static_load);
            let diagnosis = self.static_failure_diagnosis(&x, &r);
            return Err(GearboxError::StaticState { residual: res_final, iterations, load, diagnosis });
        }
        Ok(StaticState { x, residual: res_final, iterations })
    }

    /// Levenberg–Marquardt Newton on the static residual with a radial `penalty` spring on
    /// every bearing (0: the real problem), from `x` (overwritten with the result), free gears
    /// held mid-backlash. Returns the residual norm reached and the iterations taken.
    fn static_newton(&self, x: &mut Vec<f64>, penalty: f64, target: f64, accept: f64, k_max: f64) -> (f64, usize) {
        let m = self.size();
        self.centre_free_gears(x);
        let mut r = vec![0.0; m];
        self.static_residual(x, penalty, &mut r);
        let mut res = norm(&r);
        let mut lambda = 1e-6 * k_max;
        let mut iterations = 0;
        let mut history: Vec<f64> = Vec::new();
        while res > target && iterations < 60 {
            // Stagnation below 1e-6 of the load: the Hertz laws (exponent 10/9 especially) are not
            // twice differentiable at the load-zone boundary, which caps Newton's last digits.
            if res < accept && history.len() >= 3 && res > 0.9 * history[history.len() - 3] {
                break;
            }
            history.push(res);
            iterations += 1;
            // Jacobian J = ∂R/∂x by forward differences.
            let mut jac = Mat::<f64>::zeros(m, m);
            let mut xp = x.clone();
            let mut rp = vec![0.0; m];
            for j in 0..m {
                let h = 1e-7 * (x[j].abs() + 1e-9);
                xp[j] = x[j] + h;
                self.static_residual(&xp, penalty, &mut rp);
                for i in 0..m {
                    jac[(i, j)] = (rp[i] - r[i]) / h;
                }
                xp[j] = x[j];
            }
            // (−J + λI) δ = R
            let mut accepted = false;
            for _ in 0..20 {
                let a = Mat::from_fn(m, m, |i, j| -jac[(i, j)] + if i == j { lambda } else { 0.0 });
                let lu = a.partial_piv_lu();
                let step = faer::linalg::solvers::Solve::solve(&lu, &Mat::from_fn(m, 1, |i, _| r[i]));
                let mut trial: Vec<f64> = (0..m).map(|i| x[i] + step[(i, 0)]).collect();
                self.centre_free_gears(&mut trial);
                let mut rt = vec![0.0; m];
                self.static_residual(&trial, penalty, &mut rt);
                let rn = norm(&rt);
                if rn.is_finite() && rn < res {
                    *x = trial;
                    r = rt;
                    res = rn;
                    lambda = (lambda * 0.3).max(1e-12 * k_max);
                    accepted = true;
                    break;
                }
                lambda *= 10.0;
            }
            if std::env::var_os("GEARVIB_STATIC_TRACE").is_some() {
                eprintln!("static: penalty {penalty:e} N/m, iteration {iterations} residual {res:e} lambda {lambda:e}");
            }
            if !accepted {
                break;
            }
        }
        (res, iterations)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Speeds far outside any drive's print in short form, not in 309 digits.
    #[test]
    fn speed_errors_print_numbers_short() {
        let text = GearboxError::Speed { from: 1e308, to: -1e-300 }.to_string();
        assert_eq!(text, "the speed can move from 1e308 rad/s to a finite one of the same sense, not to -1e-300 rad/s");
        let text = crate::linear::LinearError::Singular { frequency_hz: 1e308, rpm: 1.0 / 3.0 }.to_string();
        assert!(text.contains("at 1e308 Hz (0.333333 rpm)"), "{text}");
    }
}
