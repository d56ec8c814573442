//! Builds the housing of a resolved [`Model`]: the generated box placed around its bearing
//! seats, or the imported matrices; then its seats and supports.
//!
//! Placement of a generated housing (the model gives only its size): the box is centred in x
//! and y on the ring seats, and its front wall's mid-plane lies at the lowest seat z; ring
//! seats become the bores (diameter = 2·radius) of whichever z-wall contains them. Nodes of a
//! generated housing are numbered 1, 2, … in generator order (see `gearvib housing export`).

use super::{HousingError, HousingSubsystem};
use crate::model::{GeneratedHousing, Housing, HousingSource, Model, SeatLocation, SupportLocation};
use crate::subsystem::StructuralDamping;
use gearvib_solid::{BoreSpec, HousingParams, Material, ZWall};

/// The housing of `model`, if it has one.
pub fn build_housing(model: &Model) -> Result<Option<HousingSubsystem>, HousingError> {
    let Some(h) = &model.housing else { return Ok(None) };
    let mut housing = match &h.source {
        HousingSource::Imported(files) => HousingSubsystem::import(
            &h.name,
            &files.mass,
            &files.stiffness,
            files.damping.as_deref(),
            Some(files.nodes.as_path()),
        )?,
        HousingSource::Generated(g) => {
            let params = params_of(h, g);
            let mut generated = HousingSubsystem::generate(&h.name, &params)?;
            // The generator names its bores bore-1, …; give them the model's seat names.
            let ring_names: Vec<&str> = h
                .seats
                .iter()
                .filter(|s| matches!(s.location, SeatLocation::Ring { .. }))
                .map(|s| s.name.as_str())
                .collect();
            for (seat, name) in generated.seats.iter_mut().zip(ring_names) {
                seat.name = name.to_string();
            }
            generated
        }
    };
    let generated = matches!(h.source, HousingSource::Generated(_));
    for s in &h.seats {
        match &s.location {
            SeatLocation::Node(id) => housing.add_node_seat(&s.name, *id as u64)?,
            SeatLocation::Ring { center, radius } if !generated => {
                // Bearings are narrower than their bore radius: collect the bore nodes within
                // one radius of the seat plane.
                housing.add_ring_seat(&s.name, *center, *radius, *radius)?
            }
            SeatLocation::Ring { .. } => {}
        }
    }
    for support in &h.supports {
        let id = match support.location {
            SupportLocation::Node(id) => id as u64,
            SupportLocation::Position(p) => housing
                .nearest_node(p)
                .map(|n| n.id)
                .ok_or(HousingError::NodesRequired("a support by position".into()))?,
        };
        housing.add_support(id, support.stiffness, support.damping)?;
    }
    housing.structural_damping = StructuralDamping::from(&h.damping);
    Ok(Some(housing))
}

/// The generator's parameters of a generated housing, if `model` has one: what
/// [`build_housing`] meshes. `gearvib check` validates them ([`HousingParams::validate`]:
/// sizes, bores inside the walls, bores apart) without meshing.
pub fn generated_params(model: &Model) -> Option<HousingParams> {
    let h = model.housing.as_ref()?;
    match &h.source {
        HousingSource::Generated(g) => Some(params_of(h, g)),
        HousingSource::Imported(_) => None,
    }
}

/// The box placed around the ring seats (see the module docs); the ring seats become the bores,
/// in seat order.
fn params_of(h: &Housing, g: &GeneratedHousing) -> HousingParams {
    let rings: Vec<([f64; 3], f64)> = h
        .seats
        .iter()
        .filter_map(|s| match s.location {
            SeatLocation::Ring { center, radius } => Some((center, radius)),
            SeatLocation::Node(_) => None,
        })
        .collect();
    let t = g.wall_thickness;
    let (cx, cy) = if rings.is_empty() {
        (0.0, 0.0)
    } else {
        let n = rings.len() as f64;
        (rings.iter().map(|r| r.0[0]).sum::<f64>() / n, rings.iter().map(|r| r.0[1]).sum::<f64>() / n)
    };
    let z_front = rings.iter().map(|r| r.0[2]).fold(f64::INFINITY, f64::min);
    let z0 = if z_front.is_finite() { z_front - 0.5 * t } else { 0.0 };
    let z_back_mid = z0 + g.length - 0.5 * t;
    let mut bores = Vec::new();
    for (center, radius) in &rings {
        let wall = if (center[2] - (z0 + 0.5 * t)).abs() <= (center[2] - z_back_mid).abs() {
            ZWall::Front
        } else {
            ZWall::Back
        };
        bores.push(BoreSpec { wall, x: center[0], y: center[1], diameter: 2.0 * radius });
    }
    HousingParams {
        origin: [cx - 0.5 * g.width, cy - 0.5 * g.height, z0],
        outer_size: [g.width, g.height, g.length],
        wall_thickness: t,
        element_size: g.element_size,
        material: Material {
            youngs_modulus: g.material.youngs_modulus,
            poisson_ratio: g.material.poisson_ratio,
            density: g.material.density,
        },
        bores,
        ..HousingParams::default()
    }
}
