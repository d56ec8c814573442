//! Builds the linear subsystems of a resolved [`Model`]: one per shaft and per lumped body.
//!
//! What goes into a subsystem is what is linear and attached to it alone: its beam elements,
//! discs, gears (fixed or free-rotating), lumped masses, springs to the ground or between two of
//! its own nodes, linear bearings to the ground and the torsional couplings to the outside
//! (motor, brake; SPEC §7). Everything that joins two subsystems, and every nonlinear coupling
//! (rolling-element bearings, gear meshes), is a coupling of the condensed model instead.

use super::beam::shear_parameter;
use super::builder::{LinearSupport, NonFiniteParts};
use super::disc::DiscInertia;
use super::{Material, Section, StructuralDamping, Subsystem, SubsystemBuilder, SubsystemKind};
use crate::model::{exact, short, BearingModel, Endpoint, Model, NodeId, NodeRef, Shaft};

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
            let section = Section::new(e.outer_diameter, e.inner_diameter);
            let material = Material::new(m.density, m.youngs_modulus, m.shear_modulus);
            let bad = b.add_beam(k, k + 1, &section, &material);
            if bad.any() {
                b.note_non_finite(|| element_diagnosis(shaft, k, bad, &section, &material));
            }
        }
        for (di, d) in shaft.discs.iter().enumerate() {
            let inertia =
                DiscInertia { mass: d.mass, polar_inertia: d.polar_inertia, diametral_inertia: d.diametral_inertia };
            if !inertia_is_finite(&inertia) {
                let name = d.name.clone().map_or_else(|| format!("disc {di}"), |n| format!("disc `{n}`"));
                b.note_non_finite(|| inertia_diagnosis(&shaft.name, &name, d.node, &inertia, None));
            }
            b.add_disc(d.node, &inertia);
        }
        for (gi, g) in shaft.gears.iter().enumerate() {
            let inertia =
                DiscInertia { mass: g.mass, polar_inertia: g.polar_inertia, diametral_inertia: g.diametral_inertia };
            if !inertia_is_finite(&inertia) {
                let density = g.material.as_ref().map(|m| (m.name.as_str(), m.density));
                b.note_non_finite(|| {
                    inertia_diagnosis(&shaft.name, &format!("gear `{}`", g.name), g.node, &inertia, density)
                });
            }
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

fn inertia_is_finite(d: &DiscInertia) -> bool {
    d.mass.is_finite() && d.polar_inertia.is_finite() && d.diametral_inertia.is_finite()
}

/// Why a disc's or gear's inertia is not finite: its values, and for a gear the density it was
/// computed from.
fn inertia_diagnosis(shaft: &str, what: &str, node: usize, d: &DiscInertia, density: Option<(&str, f64)>) -> String {
    let mut text = format!(
        "the inertia of {what} at node {node} of shaft `{shaft}` is not finite (mass = {} kg, polar_inertia = {} \
         kg m^2, diametral_inertia = {} kg m^2)",
        short(d.mass),
        short(d.polar_inertia),
        short(d.diametral_inertia)
    );
    if let Some((material, rho)) = density {
        text += &format!("; it comes from density = {} of material `{material}` and the gear's dimensions", short(rho));
    }
    text
}

/// Why beam element `k` of `shaft` has non-finite matrices, in the model's keys: the first
/// quantity of the Timoshenko element (SPEC §2) that is degenerate — the section's area and
/// second moment (outer_diameter, inner_diameter), Cowper's shear coefficient from Poisson's
/// ratio ν = E/(2G) − 1 (youngs_modulus, shear_modulus), the shear parameter
/// Φ = 12EI/(κGAL²), or else the products E·I/L³ and ρ·A·L that overflow.
fn element_diagnosis(shaft: &Shaft, k: usize, bad: NonFiniteParts, section: &Section, material: &Material) -> String {
    let e = &shaft.elements[k];
    let m = &e.material;
    let length = (shaft.nodes[k + 1] - shaft.nodes[k]).abs();
    let head = format!(
        "beam element {k} of shaft `{}` (nodes {k} to {}, length {} m) has {}",
        shaft.name,
        k + 1,
        short(length),
        bad.phrase()
    );
    let diameters =
        format!("outer_diameter = {}, inner_diameter = {}", exact(e.outer_diameter), exact(e.inner_diameter));
    let moduli = format!(
        "youngs_modulus = {}, shear_modulus = {} of material `{}`",
        exact(m.youngs_modulus),
        exact(m.shear_modulus),
        m.name
    );
    let (area, moment) = (section.area(), section.area_moment());
    let nu = material.poisson_ratio();
    let kappa = section.cowper_shear_coefficient(nu);
    let phi = shear_parameter(length, section, material);
    let cause = if !(area.is_finite() && area > 0.0 && moment.is_finite() && moment > 0.0) {
        format!(
            "its section ({diameters}) gives the area A = {} m^2 and the second moment I = {} m^4, which must be \
             finite and positive",
            short(area),
            short(moment)
        )
    } else if !(kappa.is_finite() && kappa > 0.0) {
        format!(
            "{moduli} give Poisson's ratio youngs_modulus / (2 shear_modulus) - 1 = {}, and with it the shear \
             coefficient {} (a ratio in (-1, 0.5] is needed)",
            short(nu),
            short(kappa)
        )
    } else if !phi.is_finite() {
        format!("the shear parameter 12 E I / (kappa G A L^2) = {} is not finite ({moduli}, {diameters})", short(phi))
    } else if bad.stiffness {
        format!("E I / L^3 and E A / L overflow or vanish ({moduli}, {diameters})")
    } else {
        format!(
            "density = {} of material `{}` with the section ({diameters}) gives a mass rho A L = {} kg",
            exact(m.density),
            m.name,
            short(m.density * area * length)
        )
    };
    format!("{head}: {cause}")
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::modal_analysis;

    /// The modal analysis error of the Friswell rotor with `from` replaced by `to` in its file.
    fn failure(edits: &[(&str, &str)]) -> String {
        let mut text = include_str!("../../examples/friswell-5.9.1.toml").to_string();
        for (from, to) in edits {
            assert!(text.contains(from), "{from}");
            text = text.replacen(from, to, 1);
        }
        let model = Model::from_toml_str(&text, "rotor.toml").unwrap();
        let subsystems = build_subsystems(&model);
        modal_analysis(&subsystems[0], Some(4)).unwrap_err().to_string()
    }

    fn says(text: &str, parts: &[&str]) {
        for p in parts {
            assert!(text.contains(p), "expected `{p}` in: {text}");
        }
        assert!(!text.contains("00000000"), "a number in long form: {text}");
    }

    #[test]
    fn a_vanishing_youngs_modulus_is_named_with_its_material_and_element() {
        // ν = E/(2G) − 1 rounds to −1: Cowper's κ = 0 and Φ = 0/0.
        let text = failure(&[("youngs_modulus = 211e9", "youngs_modulus = 1e-300")]);
        says(
            &text,
            &[
                "matrices of `rotor` contain non-finite entries: beam element 0 of shaft `rotor` (nodes 0 to 1",
                "youngs_modulus = 1e-300",
                "material `steel`",
                "Poisson's ratio",
            ],
        );
    }

    #[test]
    fn a_vanishing_diameter_is_named_with_its_section_values() {
        // d⁴ = 1e-1200 underflows to 0: A = I = 0 and Φ = 0/0.
        let text = failure(&[("outer_diameter = 0.05     # m", "outer_diameter = 1e-300")]);
        says(&text, &["beam element 0 of shaft `rotor`", "outer_diameter = 1e-300", "area A = 0 m^2"]);
    }

    #[test]
    fn an_overflowing_mass_names_the_density() {
        // ρ A L = 1e308 · 78.5 m² · 0.25 m overflows; the stiffness stays finite.
        let text = failure(&[
            ("density = 7810.0", "density = 1e308"),
            ("outer_diameter = 0.05     # m", "outer_diameter = 10"),
            ("inner_diameter = 0.05 ", "inner_diameter = 0.0 "),
        ]);
        says(&text, &["non-finite mass and gyroscopic matrices", "density = 1e308 of material `steel`", "= inf kg"]);
        assert!(!text.contains("stiffness"), "{text}");
    }

    #[test]
    fn sound_matrices_carry_no_diagnosis() {
        let model = Model::from_toml_str(include_str!("../../examples/friswell-5.9.1.toml"), "rotor.toml").unwrap();
        assert!(build_subsystems(&model).iter().all(|s| s.non_finite.is_none()));
    }
}
