//! Builds the linear subsystems of a resolved [`Model`]: one per shaft and per lumped body.
//!
//! What goes into a subsystem is what is linear and attached to it alone: its beam elements,
//! discs, gears (fixed or free-rotating), lumped masses, springs to the ground or between two of
//! its own nodes, linear bearings to the ground and the torsional couplings to the outside
//! (motor, brake; SPEC §7). Everything that joins two subsystems, and every nonlinear coupling
//! (rolling-element bearings, gear meshes), is a coupling of the condensed model instead.

use super::builder::LinearSupport;
use super::disc::DiscInertia;
use super::{Material, Section, StructuralDamping, Subsystem, SubsystemBuilder, SubsystemKind};
use crate::model::{BearingModel, Endpoint, Model, NodeId, NodeRef};

/// The rotating and lumped subsystems of the model, shafts first, then bodies (the order of
/// [`NodeRef::subsystem`]). The housing, a stator from FE matrices, is built separately.
pub fn build_subsystems(model: &Model) -> Vec<Subsystem> {
    let shaft_ratios = model.shaft_speed_ratios();
    let gear_ratios = model.gear_speed_ratios();
    let mut out = Vec::new();
    for (si, shaft) in model.shafts.iter().enumerate() {
        let mut b = SubsystemBuilder::shaft(&shaft.name, shaft.axis, &shaft.nodes, shaft_ratios[si]);
        for (k, e) in shaft.elements.iter().enumerate() {
            let m = &e.material;
            b.add_beam(
                k,
                k + 1,
                &Section::new(e.outer_diameter, e.inner_diameter),
                &Material::new(m.density, m.youngs_modulus, m.shear_modulus),
            );
        }
        for d in &shaft.discs {
            b.add_disc(
                d.node,
                &DiscInertia { mass: d.mass, polar_inertia: d.polar_inertia, diametral_inertia: d.diametral_inertia },
            );
        }
        for (gi, g) in shaft.gears.iter().enumerate() {
            let inertia =
                DiscInertia { mass: g.mass, polar_inertia: g.polar_inertia, diametral_inertia: g.diametral_inertia };
            if g.free_rotating {
                b.add_free_gear(g.node, &g.name, &inertia, gear_ratios[si][gi]);
            } else {
                b.add_disc(g.node, &inertia);
            }
        }
        b.set_structural_damping(StructuralDamping::from(&shaft.damping));
        add_attachments(model, si, &mut b);
        out.push(b.build());
    }
    let first_body = model.shafts.len();
    for (bi, body) in model.bodies.iter().enumerate() {
        let ratio = body.speed_of.map_or(0.0, |s| shaft_ratios[s]);
        let mut b = SubsystemBuilder::new(&body.name, SubsystemKind::Body, vec![body.position], ratio);
        b.add_lumped_mass(0, body.mass, body.inertia);
        add_attachments(model, first_body + bi, &mut b);
        out.push(b.build());
    }
    out
}

/// Node index of `r` if it lies in subsystem `s`.
fn local(r: &NodeRef, s: usize) -> Option<usize> {
    match (r.subsystem == s, &r.node) {
        (true, NodeId::Index(k)) => Some(*k),
        _ => None,
    }
}

fn add_attachments(model: &Model, s: usize, b: &mut SubsystemBuilder) {
    for m in &model.masses {
        if let Some(k) = local(&m.node, s) {
            b.add_lumped_mass(k, m.mass, m.inertia);
        }
    }
    for sp in &model.springs {
        let Some(a) = local(&sp.node, s) else { continue };
        match &sp.to {
            Endpoint::Ground => b.add_ground_spring(a, sp.stiffness, sp.damping),
            Endpoint::Node(other) => {
                if let Some(c) = local(other, s) {
                    b.add_internal_spring(a, c, sp.stiffness, sp.damping);
                }
            }
        }
    }
    for bearing in &model.bearings {
        let (Some(a), Endpoint::Ground, BearingModel::Linear(l)) =
            (local(&bearing.inner, s), &bearing.outer, &bearing.model)
        else {
            continue;
        };
        b.add_linear_support(
            a,
            &LinearSupport {
                kxx: l.kxx,
                kyy: l.kyy,
                kxy: l.kxy,
                kyx: l.kyx,
                kzz: l.kzz,
                cxx: l.cxx,
                cyy: l.cyy,
                cxy: l.cxy,
                cyx: l.cyx,
                czz: l.czz,
                krx: l.krx,
                kry: l.kry,
            },
        );
    }
    for c in &model.couplings {
        if let Some(a) = local(&c.node, s) {
            b.add_torsional_coupling(a, c.torsional_stiffness, c.torsional_damping);
        }
    }
}

/// Couplings that join two subsystems or are nonlinear: they are not part of any subsystem's
/// matrices. Used by `gearvib check` to list what the condensed model will couple.
pub fn inter_subsystem_couplings(model: &Model) -> Vec<String> {
    let mut out = Vec::new();
    for sp in &model.springs {
        if let Endpoint::Node(other) = &sp.to {
            if other.subsystem != sp.node.subsystem {
                out.push(format!("spring {}", sp.name.clone().unwrap_or_default()));
            }
        }
    }
    for b in &model.bearings {
        let linear_to_ground = matches!((&b.outer, &b.model), (Endpoint::Ground, BearingModel::Linear(_)));
        if !linear_to_ground {
            out.push(format!("bearing {}", b.name));
        }
    }
    for m in &model.meshes {
        out.push(format!("mesh {}", m.name));
    }
    out
}
