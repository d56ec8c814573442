//! Linear analysis of the whole drive: the coupled modes, the Campbell (interference) diagram
//! and the frequency response of the condensed model's linear operator — the operator that
//! `simulate` starts from (meshes at their mean stiffness k̄ and damping b, rolling bearings at
//! their static tangent stiffness K_B with B_B = β_B K_B, every subsystem in its retained modes).
//!
//! In the condensed coordinates x (mass-normalised, M = I) the drive is
//! `ẍ + (D + ω₀G) ẋ + K x = f(t)`. The undamped coupled modes solve `K φ = ω² φ` (the
//! symmetric part of K; a skew part of cross-coupled linear springs acts as circulatory
//! stiffness); the damped ones come from the first-order form in those coupled modal
//! coordinates, scaled and with exact rigid roots deflated, as for a single rotor
//! ([`crate::modal::campbell::ModalStateSpace`]).
//!
//! A mode is described per block of x (one block per subsystem): its share of the modal kinetic
//! energy `|x_b|²/|x|²` (the blocks are mass-normalised), of the strain energy
//! `x_bᴴΛ_b x_b / xᴴKx` (the rest is in the couplings: meshes, bearings, springs), its type
//! (lateral, axial, torsional by the rotors' kinetic energy per DOF kind, or housing when the
//! housing carries most of it) and, for rotors, the physical deflection `u = V_b x_b` at the
//! nodes and the whirl of the dominant shaft's orbit.
//!
//! Architecture invariant: this module reads a [`Gearbox`] and the model and never changes
//! them; the speed enters only as ω₀ in `D + ω₀G` (K and D do not depend on it).

pub mod campbell;
pub mod response;

use crate::condensed::gearbox::Gearbox;
use crate::modal::campbell::{whirl_of, DofPair, ModalStateSpace};
use crate::modal::{generalized_symmetric_eigen, EigenError, Whirl};
use crate::model::Model;
use crate::subsystem::from_model::build_subsystems;
use crate::subsystem::{DofKind, Subsystem};
use faer::{c64, Mat};
use std::f64::consts::PI;

/// Why a linear analysis of the drive failed.
#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    #[error(transparent)]
    Eigen(#[from] EigenError),
    #[error(transparent)]
    Gearbox(#[from] crate::condensed::gearbox::GearboxError),
    #[error(
        "the dynamic stiffness matrix is singular at {} Hz ({} rpm): an undamped resonance",
        crate::model::short(*.frequency_hz),
        crate::model::short(*.rpm)
    )]
    Singular { frequency_hz: f64, rpm: f64 },
    #[error("{0}")]
    Input(String),
}

/// What a block of the condensed coordinates is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BlockKind {
    Shaft,
    Body,
    Housing,
}

/// One block of x: a subsystem in its retained modes.
#[derive(Debug, Clone)]
pub struct Block {
    pub name: String,
    pub kind: BlockKind,
    pub offset: usize,
    pub count: usize,
    /// The subsystem (shafts and bodies): its mass matrix and DOF labels map the block back to
    /// physical DOF; the housing has none here (its shapes stay modal).
    pub subsystem: Option<Subsystem>,
    /// The block's retained mode shapes V_b (n_s × m_b), mass-normalised.
    pub vectors: Mat<f64>,
    /// Λ_b, rad²/s².
    pub eigenvalues: Vec<f64>,
}

/// How a mode shape is distributed over the drive.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModeClass {
    /// "lateral", "axial", "torsional", "housing" or "rigid-body".
    pub kind: String,
    /// The block with the largest kinetic-energy share.
    pub dominant: String,
    /// Kinetic-energy share per block (sum 1), in block order.
    pub kinetic_shares: Vec<f64>,
    /// Strain-energy share per block; the couplings (meshes, bearings, springs) hold
    /// `coupling_strain_share`; together 1 (0 for a rigid mode).
    pub strain_shares: Vec<f64>,
    pub coupling_strain_share: f64,
    /// Kinetic energy of the rotors by DOF kind, as shares of the whole mode's (the housing's
    /// share is the rest).
    pub lateral_share: f64,
    pub axial_share: f64,
    pub torsional_share: f64,
    /// Whirl of the dominant rotor's orbit relative to its own spin (damped modes; `none` for
    /// an undamped mode, whose orbits are lines).
    pub whirl: Whirl,
    /// The rotor whose orbit decides the whirl (the one with the most kinetic energy).
    pub whirl_shaft: Option<String>,
}

/// A mode of the coupled drive, undamped or damped.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CoupledMode {
    /// Undamped natural frequency, Hz (the damped mode's |λ|/2π for a damped one).
    pub frequency_hz: f64,
    /// Damped natural frequency Im λ/2π, Hz.
    pub damped_frequency_hz: f64,
    /// ζ = −Re λ/|λ|.
    pub damping_ratio: f64,
    /// δ = −2π Re λ/Im λ.
    pub log_decrement: f64,
    #[serde(flatten)]
    pub class: ModeClass,
    /// Shape in the condensed coordinates x (not serialised: written as NPY).
    #[serde(skip)]
    pub shape: Vec<c64>,
}

/// The drive's linear operator with everything needed to describe its modes.
#[derive(Debug, Clone)]
pub struct LinearDrive {
    pub blocks: Vec<Block>,
    /// K (symmetric part), D and G per unit ω₀ of the condensed drive, m × m.
    pub stiffness: Mat<f64>,
    pub damping: Mat<f64>,
    pub gyroscopic: Mat<f64>,
    /// Undamped coupled modes: ω² ascending and the mass-normalised shapes Φ (m × m).
    pub eigenvalues: Vec<f64>,
    pub vectors: Mat<f64>,
    pub rigid_body_count: usize,
    /// Sense of the driving shaft about +z (±1) and each block's spin per unit ω₀.
    pub spin: f64,
    pub speed_ratios: Vec<f64>,
    space: ModalStateSpace,
}

impl LinearDrive {
    /// The linear operator of `gearbox` (condensed from `model`).
    pub fn new(model: &Model, gearbox: &Gearbox) -> Result<Self, LinearError> {
        let lin = &gearbox.linear;
        let m = lin.size();
        let subsystems = build_subsystems(model);
        let housing_name = model.housing.as_ref().map(|h| h.name.as_str());
        let shaft_count = model.shafts.len();
        let blocks: Vec<Block> = lin
            .blocks
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let sub = subsystems.get(i).filter(|s| s.name == b.name).cloned();
                let kind = if sub.is_none() && Some(b.name.as_str()) == housing_name {
                    BlockKind::Housing
                } else if i < shaft_count {
                    BlockKind::Shaft
                } else {
                    BlockKind::Body
                };
                Block {
                    name: b.name.clone(),
                    kind,
                    offset: b.offset,
                    count: b.count(),
                    subsystem: sub,
                    vectors: b.vectors.clone(),
                    eigenvalues: b.eigenvalues.clone(),
                }
            })
            .collect();
        let k = &lin.stiffness;
        let sym = Mat::from_fn(m, m, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]));
        let skew = Mat::from_fn(m, m, |i, j| 0.5 * (k[(i, j)] - k[(j, i)]));
        let eig = generalized_symmetric_eigen(sym.as_ref(), Mat::<f64>::identity(m, m).as_ref(), "the drive")?;
        let phi = &eig.vectors;
        // A skew part is round-off unless a cross-coupled linear spring joins two subsystems.
        let circulatory = (skew.norm_max() > 1e-12 * sym.norm_max()).then(|| phi.transpose() * &skew * phi);
        let space = ModalStateSpace::new(
            &eig.eigenvalues,
            eig.rigid_body_count,
            phi.transpose() * &lin.damping * phi,
            phi.transpose() * &lin.gyroscopic * phi,
            circulatory,
        );
        let speed_ratios = blocks.iter().map(|b| b.subsystem.as_ref().map_or(0.0, |s| s.speed_ratio)).collect();
        Ok(Self {
            blocks,
            stiffness: sym,
            damping: lin.damping.clone(),
            gyroscopic: lin.gyroscopic.clone(),
            rigid_body_count: eig.rigid_body_count,
            eigenvalues: eig.eigenvalues,
            vectors: eig.vectors,
            spin: model.operating.spin,
            speed_ratios,
            space,
        })
    }

    pub fn size(&self) -> usize {
        self.stiffness.nrows()
    }

    /// The undamped coupled modes (all m), ascending.
    pub fn undamped_modes(&self) -> Vec<CoupledMode> {
        let m = self.size();
        (0..m)
            .map(|k| {
                let shape: Vec<c64> = (0..m).map(|i| c64::new(self.vectors[(i, k)], 0.0)).collect();
                let rigid = k < self.rigid_body_count;
                let f = if rigid { 0.0 } else { self.eigenvalues[k].max(0.0).sqrt() / (2.0 * PI) };
                let mut class = self.classify(&shape, None);
                if rigid {
                    class.kind = "rigid-body".into();
                }
                CoupledMode {
                    frequency_hz: f,
                    damped_frequency_hz: f,
                    damping_ratio: 0.0,
                    log_decrement: 0.0,
                    class,
                    shape,
                }
            })
            .collect()
    }

    /// The damped modes at driving speed ω₀ (rad/s, signed), ascending in damped frequency,
    /// with their shapes in x (normalised to |x| = 1).
    pub fn damped_modes(&self, omega0: f64) -> Result<Vec<CoupledMode>, LinearError> {
        let m = self.size();
        let mut out: Vec<CoupledMode> = self
            .space
            .roots(omega0, "the drive")?
            .into_iter()
            .map(|(root, q)| {
                let mut shape: Vec<c64> = (0..m)
                    .map(|i| {
                        q.iter().enumerate().fold(c64::new(0.0, 0.0), |acc, (j, qj)| acc + *qj * self.vectors[(i, j)])
                    })
                    .collect();
                normalise(&mut shape);
                let class = self.classify(&shape, Some(omega0));
                let modulus = root.norm();
                CoupledMode {
                    frequency_hz: modulus / (2.0 * PI),
                    damped_frequency_hz: root.im / (2.0 * PI),
                    damping_ratio: -root.re / modulus,
                    log_decrement: -2.0 * PI * root.re / root.im,
                    class,
                    shape,
                }
            })
            .collect();
        out.sort_by(|a, b| a.damped_frequency_hz.total_cmp(&b.damped_frequency_hz));
        Ok(out)
    }

    /// Energy shares, type, dominant block and (for `Some(ω₀)`, a damped mode) whirl of a
    /// shape in x.
    pub fn classify(&self, x: &[c64], omega0: Option<f64>) -> ModeClass {
        let total_kinetic: f64 = x.iter().map(|v| v.norm_sqr()).sum::<f64>().max(f64::MIN_POSITIVE);
        let kinetic: Vec<f64> = self
            .blocks
            .iter()
            .map(|b| x[b.offset..b.offset + b.count].iter().map(|v| v.norm_sqr()).sum::<f64>() / total_kinetic)
            .collect();
        // xᴴKx (K symmetric: real).
        let m = self.size();
        let mut total_strain = 0.0;
        for j in 0..m {
            if x[j] == c64::new(0.0, 0.0) {
                continue;
            }
            let kx: c64 = (0..m).fold(c64::new(0.0, 0.0), |a, i| a + x[i] * self.stiffness[(i, j)]);
            total_strain += (x[j].conj() * kx).re;
        }
        let strain: Vec<f64> = self
            .blocks
            .iter()
            .map(|b| {
                let e: f64 = (0..b.count).map(|i| b.eigenvalues[i] * x[b.offset + i].norm_sqr()).sum();
                if total_strain > 0.0 {
                    e / total_strain
                } else {
                    0.0
                }
            })
            .collect();
        let coupling_strain_share = if total_strain > 0.0 { 1.0 - strain.iter().sum::<f64>() } else { 0.0 };
        let (mut lat, mut ax, mut tor) = (0.0, 0.0, 0.0);
        let mut best_rotor: Option<(usize, f64)> = None;
        for (bi, b) in self.blocks.iter().enumerate() {
            let Some(s) = &b.subsystem else { continue };
            if best_rotor.is_none_or(|(_, e)| kinetic[bi] > e) {
                best_rotor = Some((bi, kinetic[bi]));
            }
            let u = self.physical(bi, x);
            let n = u.len();
            for i in 0..n {
                if u[i] == c64::new(0.0, 0.0) {
                    continue;
                }
                let mu: c64 = (0..n).fold(c64::new(0.0, 0.0), |a, j| a + u[j] * s.mass[(i, j)]);
                let e = (u[i].conj() * mu).re / total_kinetic;
                match s.dofs[i].kind() {
                    DofKind::Lateral => lat += e,
                    DofKind::Axial => ax += e,
                    DofKind::Torsional => tor += e,
                }
            }
        }
        let dominant = kinetic
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(String::new(), |(i, _)| self.blocks[i].name.clone());
        let housing_share: f64 =
            self.blocks.iter().zip(&kinetic).filter(|(b, _)| b.kind == BlockKind::Housing).map(|(_, e)| e).sum();
        let kind = if housing_share > lat.max(ax).max(tor) {
            "housing"
        } else if lat >= ax && lat >= tor {
            "lateral"
        } else if ax >= tor {
            "axial"
        } else {
            "torsional"
        };
        let (whirl, whirl_shaft) = match (omega0, best_rotor) {
            (Some(_), Some((bi, _))) => {
                let s = self.blocks[bi].subsystem.as_ref().expect("a rotor block has its subsystem");
                let u = self.physical(bi, x);
                let pairs = |cx: usize, cy: usize| -> Vec<DofPair> {
                    (0..s.node_count()).map(|k| (s.dof_index(k, cx), s.dof_index(k, cy))).collect()
                };
                let sense = (self.spin * s.speed_ratio).signum();
                (whirl_of(|i| u[i], &pairs(0, 1), &pairs(3, 4), u.len(), sense), Some(s.name.clone()))
            }
            _ => (Whirl::None, None),
        };
        ModeClass {
            kind: kind.into(),
            dominant,
            kinetic_shares: kinetic,
            strain_shares: strain,
            coupling_strain_share,
            lateral_share: lat,
            axial_share: ax,
            torsional_share: tor,
            whirl,
            whirl_shaft,
        }
    }

    /// The physical DOF `u = V_b x_b` of rotor block `block` for a shape x (empty for the
    /// housing).
    pub fn physical(&self, block: usize, x: &[c64]) -> Vec<c64> {
        let b = &self.blocks[block];
        if b.subsystem.is_none() {
            return Vec::new();
        }
        let xs = &x[b.offset..b.offset + b.count];
        (0..b.vectors.nrows())
            .map(|r| xs.iter().enumerate().fold(c64::new(0.0, 0.0), |a, (j, v)| a + *v * b.vectors[(r, j)]))
            .collect()
    }

    /// The six node DOF `[ux, uy, uz, rx, ry, rz]` of every node of rotor block `block` (absent
    /// DOF are 0), with the nodes' axial positions z.
    pub fn node_deflections(&self, block: usize, x: &[c64]) -> Vec<(f64, [c64; 6])> {
        let Some(s) = &self.blocks[block].subsystem else { return Vec::new() };
        let u = self.physical(block, x);
        (0..s.node_count())
            .map(|k| {
                let d = std::array::from_fn(|c| s.dof_index(k, c).map_or(c64::new(0.0, 0.0), |i| u[i]));
                (s.node_positions[k][2], d)
            })
            .collect()
    }
}

/// Scales x to unit norm with its largest component real and positive (a reproducible phase).
pub fn normalise(x: &mut [c64]) {
    let norm = x.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
    let Some(big) = x.iter().copied().max_by(|a, b| a.norm_sqr().total_cmp(&b.norm_sqr())) else { return };
    if norm == 0.0 || big.norm() == 0.0 {
        return;
    }
    let rot = big.conj() / (big.norm() * norm);
    for v in x.iter_mut() {
        *v *= rot;
    }
}

/// The modal assurance criterion of two complex shapes, |aᴴb|²/(|a|²|b|²) (the condensed
/// coordinates are mass-normalised, so this is the mass-weighted MAC).
pub fn mac(a: &[c64], b: &[c64]) -> f64 {
    let ab = a.iter().zip(b).fold(c64::new(0.0, 0.0), |s, (x, y)| s + x.conj() * y);
    let (na, nb): (f64, f64) = (a.iter().map(|v| v.norm_sqr()).sum(), b.iter().map(|v| v.norm_sqr()).sum());
    if na == 0.0 || nb == 0.0 {
        return 0.0;
    }
    ab.norm_sqr() / (na * nb)
}

/// Pairs each mode of `from` with one of `to` by descending MAC (greedy: the best pair first,
/// then the best among the rest); `result[i]` is the index in `to` with its MAC, `None` when
/// `to` ran out.
pub fn match_by_mac(from: &[&[c64]], to: &[&[c64]]) -> Vec<Option<(usize, f64)>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(from.len() * to.len());
    for (i, a) in from.iter().enumerate() {
        for (j, b) in to.iter().enumerate() {
            pairs.push((mac(a, b), i, j));
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out = vec![None; from.len()];
    let mut used = vec![false; to.len()];
    for (value, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some((j, value));
            used[j] = true;
        }
    }
    out
}
