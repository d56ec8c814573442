//! Undamped, non-rotating modes of one subsystem, their classification and rigid-body detection.

use super::eigen::{generalized_symmetric_eigen, EigenError};
use crate::subsystem::{DofKind, Subsystem};
use faer::Mat;
use std::f64::consts::PI;

/// What a mode mostly moves, by its kinetic-energy share.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeKind {
    RigidBody,
    Lateral,
    Axial,
    Torsional,
}

/// One undamped mode.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModeInfo {
    pub frequency_hz: f64,
    /// λ = ω² (rad²/s²); may be slightly negative round-off for rigid-body modes.
    pub eigenvalue: f64,
    pub kind: ModeKind,
    /// Kinetic-energy shares `v_i (M v)_i` summed over lateral, axial and torsional DOF (sum 1).
    pub lateral_share: f64,
    pub axial_share: f64,
    pub torsional_share: f64,
}

/// The lowest modes of a subsystem: the modal basis `ᵐV_s`, `ᵐΛ_s` of eq. (12).
#[derive(Debug, Clone)]
pub struct ModalBasis {
    pub subsystem: String,
    pub modes: Vec<ModeInfo>,
    /// Mass-normalised mode shapes, one column per mode (n_s × m_s).
    pub vectors: Mat<f64>,
    pub rigid_body_count: usize,
}

impl ModalBasis {
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.modes.iter().map(|m| m.frequency_hz).collect()
    }

    /// Highest retained frequency (the validity limit of the condensed model).
    pub fn highest_frequency_hz(&self) -> f64 {
        self.modes.last().map_or(0.0, |m| m.frequency_hz)
    }
}

/// The `count` lowest modes of `subsystem` (all if `None`).
pub fn modal_analysis(subsystem: &Subsystem, count: Option<usize>) -> Result<ModalBasis, EigenError> {
    let eig = generalized_symmetric_eigen(subsystem.stiffness.as_ref(), subsystem.mass.as_ref(), &subsystem.name)
        .map_err(|e| e.explained(subsystem.non_finite.as_ref()))?;
    let n = subsystem.dof_count();
    let keep = count.unwrap_or(n).min(n);
    let kinds: Vec<DofKind> = subsystem.dofs.iter().map(|d| d.kind()).collect();
    let mut modes = Vec::with_capacity(keep);
    for k in 0..keep {
        let lambda = eig.eigenvalues[k];
        let v = eig.vectors.col(k);
        let mv = &subsystem.mass * v;
        let (mut lat, mut ax, mut tor) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let e = v[i] * mv[i];
            match kinds[i] {
                DofKind::Lateral => lat += e,
                DofKind::Axial => ax += e,
                DofKind::Torsional => tor += e,
            }
        }
        let total = lat + ax + tor;
        let (lat, ax, tor) = (lat / total, ax / total, tor / total);
        let is_rigid = k < eig.rigid_body_count;
        let kind = if is_rigid {
            ModeKind::RigidBody
        } else if lat >= ax && lat >= tor {
            ModeKind::Lateral
        } else if ax >= tor {
            ModeKind::Axial
        } else {
            ModeKind::Torsional
        };
        let frequency_hz = if is_rigid { 0.0 } else { lambda.max(0.0).sqrt() / (2.0 * PI) };
        modes.push(ModeInfo {
            frequency_hz,
            eigenvalue: lambda,
            kind,
            lateral_share: lat,
            axial_share: ax,
            torsional_share: tor,
        });
    }
    let vectors = eig.vectors.subcols(0, keep).to_owned();
    Ok(ModalBasis {
        subsystem: subsystem.name.clone(),
        modes,
        vectors,
        rigid_body_count: eig.rigid_body_count.min(keep),
    })
}
