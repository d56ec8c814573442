//! Physical plausibility: what is well-formed but cannot be a gear drive (refused), and what is
//! merely unusual for a steel machine (warned about). The thresholds and their reasons are
//! listed in docs/model-reference.md, section "Plausibility".
//!
//! The checks run on a model that passed validation, so every index resolves; they still use
//! `get` and skip what does not, so that no input can panic. With
//! [`ValidateOptions::plausibility`] off, refusals become warnings (research models).

use std::f64::consts::PI;
use std::ops::Range;

use serde_spanned::Spanned;

use crate::error::{short, ModelError, ModelWarning};
use crate::model::*;

/// Options of validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ValidateOptions {
    /// Refuse physically implausible models (the default). Off: every refusal of
    /// docs/model-reference.md "Plausibility" is reported as a warning instead.
    pub plausibility: bool,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions { plausibility: true }
    }
}

/// Shortest element relative to its outer diameter: `L ≥ d/50`.
///
/// A Timoshenko element of length L and diameter d is shear-stiff in proportion to d²/L and
/// bending-stiff to d⁴/L³; an element far shorter than its diameter adds a stiffness (d/L)² to
/// (d/L)³ times its neighbours' to the matrices without adding any beam physics (a slice that
/// thin is a rigid joint). At L = d/50 the stiffness ratio to a length-d neighbour is already
/// 50³ ≈ 10⁵, which costs the shift-inverted eigen solver five of its sixteen digits; a 1 µm
/// element on a 35 mm shaft (d/L = 3.5·10⁴, ratio ≈ 4·10¹³) loses all of them and `modes`
/// reports six rigid modes instead of the 13.8 Hz one. Shoulders and grooves of real shafts are
/// longer than d/50 (0.7 mm on a 35 mm shaft), so no real geometry needs shorter elements.
pub const MIN_ELEMENT_LENGTH_PER_DIAMETER: f64 = 1.0 / 50.0;

/// Largest radial offset of a bearing seat from its shaft's axis, relative to the seat radius
/// (ring seats) or to the shaft's outer diameter at the bearing node (shaft-on-shaft bearings).
///
/// Coaxiality tolerances of bearing seats (ISO 1101, IT5–IT7 for seats of 20–200 mm) are 5–30
/// µm, below 0.1 % of the seat radius; 1 % leaves ten times that for rounding in a model file,
/// while a seat meant for another shaft or given in the wrong unit is off by far more.
pub const MAX_SEAT_OFFSET_PER_RADIUS: f64 = 0.01;

/// Loosest relative tolerance of the integration that is not warned about: with rtol > 1e-3
/// the located contact switches (GD = 0) move by more than 0.1 % of a mesh period per switch,
/// which shifts the regime boundaries of a sweep visibly.
pub const LOOSEST_RTOL: f64 = 1e-3;

/// Ranges of machine-building values; a value outside is warned about. Each range spans the
/// materials and sizes of gear drives (polymer gears to tungsten carbide, instrument gears to
/// mill drives) widened by about a factor 10 each side, so that a value entered in the wrong
/// unit (mm instead of m, MPa or GPa instead of Pa, g/cm³ instead of kg/m³: a factor 10³ or
/// more) falls outside, while every real material and size stays inside.
pub mod ranges {
    /// Density, kg/m³ (polymers 900 ... tungsten 19 300).
    pub const DENSITY: (f64, f64) = (90.0, 2e5);
    /// Young's modulus, Pa (polymers 1 GPa ... carbides 700 GPa).
    pub const YOUNGS_MODULUS: (f64, f64) = (1e8, 1e13);
    /// Shaft section outer diameter, m (1 mm ... 1 m).
    pub const DIAMETER: (f64, f64) = (1e-4, 10.0);
    /// Axial length of a shaft, m (1 cm ... 10 m).
    pub const SHAFT_LENGTH: (f64, f64) = (1e-3, 100.0);
    /// Normal module, m (0.1 mm ... 50 mm); a module in mm (e.g. 3) is far above.
    pub const MODULE: (f64, f64) = (1e-5, 0.1);
    /// Face width, m (1 mm ... 1 m).
    pub const FACE_WIDTH: (f64, f64) = (1e-4, 10.0);
}

/// The transverse contact ratio ε_α of a validated mesh from the gears' toothing and the
/// shafts' axes (the same formulas as gearvib-coupling's `MeshGeometry`, ISO 21771), or `None`
/// where the pair cannot mesh at all (tips inside the base circles, centre distance not above
/// the base radii, tip interference): those are refused downstream with their own reasons.
pub fn transverse_contact_ratio(model: &Model, mesh: &Mesh) -> Option<f64> {
    let (si, sj) = (model.shafts.get(mesh.driving.shaft)?, model.shafts.get(mesh.driven.shaft)?);
    let (gi, gj) = (si.gears.get(mesh.driving.gear)?, sj.gears.get(mesh.driven.gear)?);
    let a = (sj.axis[0] - si.axis[0]).hypot(sj.axis[1] - si.axis[1]);
    let (mn, beta) = (gi.normal_module, gi.helix_angle);
    let alpha_t = (gi.pressure_angle.tan() / beta.cos()).atan();
    let mt = mn / beta.cos();
    let r = [0.5 * gi.teeth as f64 * mt, 0.5 * gj.teeth as f64 * mt];
    let rb = [r[0] * alpha_t.cos(), r[1] * alpha_t.cos()];
    let cos_alpha_w = (rb[0] + rb[1]) / a;
    if cos_alpha_w.is_nan() || cos_alpha_w >= 1.0 {
        return None;
    }
    let limit = a * cos_alpha_w.acos().sin();
    let tips = [
        r[0] + mn * (gi.addendum_coefficient + gi.profile_shift),
        r[1] + mn * (gj.addendum_coefficient + gj.profile_shift),
    ];
    let mut path = -limit;
    for (tip, base) in tips.into_iter().zip(rb) {
        if tip <= base {
            return None;
        }
        let partial = (tip * tip - base * base).sqrt();
        if partial > limit {
            return None;
        }
        path += partial;
    }
    let eps = path / (PI * mt * alpha_t.cos());
    eps.is_finite().then_some(eps)
}

pub(crate) struct Findings {
    pub errors: Vec<ModelError>,
    pub warnings: Vec<ModelWarning>,
}

struct Checker<'a> {
    src: Option<&'a str>,
    file: &'a str,
    options: ValidateOptions,
    found: Findings,
}

impl Checker<'_> {
    fn error(&self, path: &str, span: Range<usize>, message: String, expected: Option<String>) -> ModelError {
        let span = self.src.map(|_| span);
        ModelError::new(self.file, path, self.src, span, message, expected)
    }

    /// Not a gear drive: an error, or a warning with plausibility checks off.
    fn refuse<T>(&mut self, path: &str, v: &Spanned<T>, message: String, expected: String) {
        if self.options.plausibility {
            let e = self.error(path, v.span(), message, Some(expected));
            self.found.errors.push(e);
        } else {
            let message = format!("{message} (accepted: plausibility checks are off)");
            let e = self.error(path, v.span(), message, Some(expected));
            self.found.warnings.push(ModelWarning(e));
        }
    }

    /// Merely implausible: always a warning.
    fn warn<T>(&mut self, path: &str, v: &Spanned<T>, message: String, expected: String) {
        let e = self.error(path, v.span(), message, Some(expected));
        self.found.warnings.push(ModelWarning(e));
    }

    fn range(&mut self, path: &str, v: &Spanned<f64>, range: (f64, f64), what: &str) {
        let x = *v.get_ref();
        if x.is_finite() && (x < range.0 || x > range.1) {
            let key = path.rsplit('.').next().unwrap_or(path);
            self.warn(
                path,
                v,
                format!(
                    "{key} = {} is outside the range of steel machines ({} to {})",
                    short(x),
                    short(range.0),
                    short(range.1)
                ),
                format!("{what} in SI units (is it given in another unit?)"),
            );
        }
    }
}

/// All plausibility checks of a validated model.
pub(crate) fn check(model: &Model, src: Option<&str>, file: &str, options: ValidateOptions) -> Findings {
    let mut c = Checker { src, file, options, found: Findings { errors: Vec::new(), warnings: Vec::new() } };
    let f = &model.source;

    for (i, m) in f.material.iter().enumerate() {
        let p = format!("material[{i}]");
        c.range(&format!("{p}.density"), &m.density, ranges::DENSITY, "a density in kg/m^3");
        c.range(&format!("{p}.youngs_modulus"), &m.youngs_modulus, ranges::YOUNGS_MODULUS, "a modulus in Pa");
    }

    for (si, (shaft, def)) in model.shafts.iter().zip(&f.shaft).enumerate() {
        let p = format!("shaft[{si}]");
        if let (Some(first), Some(last), Some(v)) =
            (shaft.nodes.first(), shaft.nodes.last(), def.nodes.get_ref().last())
        {
            let length = last - first;
            if length < ranges::SHAFT_LENGTH.0 || length > ranges::SHAFT_LENGTH.1 {
                c.warn(
                    &format!("{p}.nodes"),
                    v,
                    format!(
                        "shaft `{}` is {} m long, outside the range of steel machines ({} to {} m)",
                        shaft.name,
                        short(length),
                        short(ranges::SHAFT_LENGTH.0),
                        short(ranges::SHAFT_LENGTH.1)
                    ),
                    "node positions in m (are they given in mm?)".into(),
                );
            }
        }
        for (j, s) in def.section.iter().enumerate() {
            c.range(
                &format!("{p}.section[{j}].outer_diameter"),
                &s.outer_diameter,
                ranges::DIAMETER,
                "a diameter in m",
            );
        }
        for (e, el) in shaft.elements.iter().enumerate() {
            let Some(v) = def.nodes.get_ref().get(e + 1) else { continue };
            let min = el.outer_diameter * MIN_ELEMENT_LENGTH_PER_DIAMETER;
            if el.length < min {
                c.refuse(
                    &format!("{p}.nodes[{}]", e + 1),
                    v,
                    format!(
                        "element {e} of shaft `{}` is {} m long, shorter than 1/50 of its diameter {} m: the \
                         stiffness matrix loses the low modes' digits",
                        shaft.name,
                        short(el.length),
                        short(el.outer_diameter)
                    ),
                    format!("nodes at least {} m apart (d/50), or merge the two nodes", short(min)),
                );
            }
        }
        for (j, g) in def.gear.iter().enumerate() {
            let gp = format!("{p}.gear[{j}]");
            c.range(&format!("{gp}.normal_module"), &g.normal_module, ranges::MODULE, "a module in m");
            c.range(&format!("{gp}.face_width"), &g.face_width, ranges::FACE_WIDTH, "a width in m");
        }
    }

    for (i, (b, def)) in model.bearings.iter().zip(&f.bearing).enumerate() {
        let (Some(outer_def), Endpoint::Node(outer)) = (&def.outer, &b.outer) else { continue };
        let Some(shaft) = model.shafts.get(b.inner.subsystem) else { continue };
        let NodeId::Index(node) = b.inner.node else { continue };
        let seat = match outer.node {
            NodeId::Seat(k) => model.housing.as_ref().and_then(|h| h.seats.get(k)).and_then(|s| match s.location {
                SeatLocation::Ring { center, radius } => Some(([center[0], center[1]], radius, "seat radius")),
                SeatLocation::Node(_) => None,
            }),
            NodeId::Index(_) => model.shafts.get(outer.subsystem).and_then(|other| {
                let d = shaft.elements.get(node.min(shaft.elements.len().saturating_sub(1)))?.outer_diameter;
                Some((other.axis, d, "shaft diameter"))
            }),
        };
        let Some((centre, scale, what)) = seat else { continue };
        let offset = (centre[0] - shaft.axis[0]).hypot(centre[1] - shaft.axis[1]);
        let tol = MAX_SEAT_OFFSET_PER_RADIUS * scale;
        if offset > tol {
            c.refuse(
                &format!("bearing[{i}].outer"),
                outer_def,
                format!(
                    "bearing `{}`: the outer race `{}` is {} m off the axis of shaft `{}` at [{}, {}] (more than 1 % \
                     of the {what} {} m): the seat is not coaxial with its shaft",
                    b.name,
                    outer_def.get_ref(),
                    short(offset),
                    shaft.name,
                    short(shaft.axis[0]),
                    short(shaft.axis[1]),
                    short(scale)
                ),
                format!("a seat centred on the shaft axis (within {} m)", short(tol)),
            );
        }
    }

    for (i, (m, def)) in model.meshes.iter().zip(&f.mesh).enumerate() {
        let p = format!("mesh[{i}]");
        if let Some(eps) = transverse_contact_ratio(model, m) {
            if eps < 1.0 {
                c.refuse(
                    &format!("{p}.driven"),
                    &def.driven,
                    format!(
                        "mesh `{}`: the transverse contact ratio is {} < 1, so the gears lose contact between one \
                         tooth pair and the next",
                        m.name,
                        short(eps)
                    ),
                    "a contact ratio of at least 1: shaft axes closer together, more teeth or a larger \
                     addendum_coefficient"
                        .into(),
                );
            }
        }
        if let Some(te) = &def.transmission_error {
            let amplitude: f64 = m.transmission_error.iter().map(|(a, _)| a).sum();
            if amplitude > m.backlash && m.backlash > 0.0 {
                c.warn(
                    &format!("{p}.transmission_error.amplitudes"),
                    &te.amplitudes,
                    format!(
                        "mesh `{}`: the transmission error's amplitudes add up to {} m, more than the backlash {} m",
                        m.name,
                        short(amplitude),
                        short(m.backlash)
                    ),
                    "an amplitude below the backlash (is it given in another unit?)".into(),
                );
            }
        }
    }

    if let Some(rtol) = f.analysis.as_ref().and_then(|a| a.rtol.as_ref()) {
        if *rtol.get_ref() > LOOSEST_RTOL {
            c.warn(
                "analysis.rtol",
                rtol,
                format!(
                    "rtol = {} is looser than {}: contact switches are located coarsely",
                    short(*rtol.get_ref()),
                    short(LOOSEST_RTOL)
                ),
                format!("a relative tolerance of at most {}", short(LOOSEST_RTOL)),
            );
        }
    }
    c.found
}

/// The values of subsystem `name` that lie outside the ranges of steel machines ([`ranges`]):
/// the likely causes when its matrices turn out non-finite or its eigen iteration fails, as
/// sentences that name the material or shaft and the key (`material `steel`: youngs_modulus =
/// 1e-300, outside 1e8 to 1e13`). Empty when nothing is out of range (or no such subsystem).
pub fn suspects(model: &Model, name: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut out_of = |what: String, key: &str, x: f64, range: (f64, f64)| {
        if !(x >= range.0 && x <= range.1) {
            let line = format!("{what}: {key} = {}, outside {} to {}", short(x), short(range.0), short(range.1));
            if !out.contains(&line) {
                out.push(line);
            }
        }
    };
    let Some(shaft) = model.shafts.iter().find(|s| s.name == name) else { return out };
    let materials =
        shaft.elements.iter().map(|e| &e.material).chain(shaft.gears.iter().filter_map(|g| g.material.as_ref()));
    for m in materials {
        out_of(format!("material `{}`", m.name), "density", m.density, ranges::DENSITY);
        out_of(format!("material `{}`", m.name), "youngs_modulus", m.youngs_modulus, ranges::YOUNGS_MODULUS);
        out_of(format!("material `{}`", m.name), "shear_modulus", m.shear_modulus, ranges::YOUNGS_MODULUS);
    }
    for e in &shaft.elements {
        out_of(format!("shaft `{name}`"), "outer_diameter", e.outer_diameter, ranges::DIAMETER);
    }
    out
}
