//! `gearvib check MODEL`: validate and summarise a model file.

use super::{load_model, CliError};
use gearvib::condensed::gearbox::axially_free_shafts;
use gearvib::model::file::{CouplingSide, RollingElement};
use gearvib::model::{
    AxialSupport, BearingModel, Damping, ExcitationFrequency, HousingSource, MeshStiffness, Model, ModelError,
    ModelErrors, SupportLocation,
};
use gearvib::subsystem::from_model::{build_subsystems, inter_subsystem_couplings};
use std::path::PathBuf;

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct CheckArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis, no operating speed): each refusal becomes a warning.
    /// For research models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    /// Also write summary.json (the subsystems, their DOF, the shafts' speeds) and model.toml
    /// to this folder [default: none, print only] — a record of the model as checked. Unlike
    /// the analysis commands (default gearvib-out/<command>), `check` writes only when asked:
    /// it validates, and runs in editors and CI hooks where a folder per call would be litter.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

pub fn run(args: &CheckArgs) -> Result<(), CliError> {
    args.memory.apply();
    let (model, source) = load_model(&args.model, !args.no_plausibility)?;
    let refused = setup_errors(&model, &args.model.display().to_string(), Some(&source.text));
    if !refused.is_empty() {
        return Err(CliError::Model(ModelErrors(refused)));
    }
    // A shaft under axial load (helical mesh, axial excitation) that no bearing or spring holds
    // axially has no static state; `check` judges it from the model (without condensing), as
    // `Gearbox::from_model` would refuse it.
    let mut free = axially_free_shafts(&model).into_iter();
    if let Some(first) = free.next() {
        for more in free {
            eprintln!("error: {more}");
        }
        return Err(first.into());
    }
    let subsystems = build_subsystems(&model);
    say!("model `{}` ({}) is valid", model.name, args.model.display());
    if let Some(d) = &model.description {
        say!("  {d}");
    }
    say!("subsystems:");
    let mut total = 0;
    for s in &subsystems {
        let shaft = model.shafts.iter().find(|sh| sh.name == s.name);
        let elements = shaft.map_or(0, |sh| sh.elements.len());
        let damping = shaft.map_or(String::new(), |sh| format!(", damping {}", damping_label(&sh.damping)));
        say!(
            "  {:<16} {:<7} {:>4} nodes {:>5} DOF {:>4} beam elements{damping}",
            s.name,
            format!("{:?}", s.kind).to_lowercase(),
            s.node_count(),
            s.dof_count(),
            elements
        );
        total += s.dof_count();
    }
    if let Some(h) = &model.housing {
        let source = match &h.source {
            HousingSource::Generated(g) => format!(
                "generated {} x {} x {} m, walls {} m, elements {} m",
                num(g.width),
                num(g.height),
                num(g.length),
                num(g.wall_thickness),
                num(g.element_size)
            ),
            HousingSource::Imported(files) => format!("imported from {}", files.mass.display()),
        };
        say!("  {:<16} housing {source}: reduced to {} modes, damping {}", h.name, h.modes, damping_label(&h.damping));
    }
    say!("  total {total} DOF in the rotating and lumped subsystems");
    list_inertias(&model);
    list_couplings(&model);
    let couplings = inter_subsystem_couplings(&model);
    say!(
        "couplings between subsystems: {}",
        if couplings.is_empty() { "none".to_string() } else { couplings.join(", ") }
    );
    if !model.excitations.is_empty() {
        say!("excitations:");
        for (i, e) in model.excitations.iter().enumerate() {
            let name = e.name.clone().unwrap_or_else(|| format!("excitation[{i}]"));
            let frequency = match e.frequency {
                ExcitationFrequency::Fixed(hz) => format!("{} Hz", num(hz)),
                ExcitationFrequency::Order(order) => format!(
                    "order {order} ({:.2} Hz at {} rpm)",
                    e.frequency.angular_frequency(model.operating.driving_speed()) / (2.0 * std::f64::consts::PI),
                    model.operating.speed_rpm
                ),
            };
            let unit = if e.component.index() < 3 { "N" } else { "N m" };
            say!(
                "  {:<16} {} {} amplitude {} {unit}, phase {} rad, {frequency}",
                name,
                model.node_label(&e.node),
                e.component.name(),
                e.amplitude,
                e.phase
            );
        }
    }
    if !model.unbalances.is_empty() {
        say!("unbalances (turning with their shafts):");
        let speeds = model.shaft_speeds();
        for (i, u) in model.unbalances.iter().enumerate() {
            let name = u.name.clone().unwrap_or_else(|| format!("unbalance[{i}]"));
            // m e Ω² at the operating speed of the unbalance's shaft.
            let omega = speeds.get(u.node.subsystem).copied().unwrap_or(0.0);
            say!(
                "  {:<16} {} m·e = {} kg m, phase {} rad: {} N at {} rpm",
                name,
                model.node_label(&u.node),
                u.magnitude,
                u.phase,
                gearvib::model::short(u.magnitude * omega * omega),
                model.operating.speed_rpm
            );
        }
    }
    say!("speeds at {} rpm of the driving shaft:", model.operating.speed_rpm);
    let speeds = model.shaft_speeds();
    for (shaft, omega) in model.shafts.iter().zip(&speeds) {
        say!("  {:<16} {:>10.2} rpm {:>10.3} rad/s", shaft.name, omega * 60.0 / (2.0 * std::f64::consts::PI), omega);
    }
    if let Some(out) = &args.out {
        #[derive(serde::Serialize)]
        struct Subsystem {
            name: String,
            dof: usize,
        }
        #[derive(serde::Serialize)]
        struct Results {
            valid: bool,
            subsystems: Vec<Subsystem>,
            couplings: Vec<String>,
            shaft_speeds_rad_s: Vec<f64>,
        }
        let results = Results {
            valid: true,
            subsystems: subsystems.iter().map(|s| Subsystem { name: s.name.clone(), dof: s.dof_count() }).collect(),
            couplings,
            shaft_speeds_rad_s: speeds,
        };
        let dir = super::output_dir(out)?;
        super::summary::Summary::new("check", Some(&source), args).results(&results).write(dir.path())?;
        super::publish(dir)?;
    }
    Ok(())
}

/// A number to four significant digits, trailing zeros dropped: `2.22`, `2.497e-3`, `1e6`.
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let trim = |m: &str| -> String {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            m.to_string()
        }
    };
    let a = x.abs();
    if (1e-3..1e4).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        trim(&format!("{x:.decimals$}"))
    } else {
        let s = format!("{x:.3e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{exponent}", trim(mantissa))
    }
}

/// Every disc and gear of every shaft, every body and point mass, with mass and inertias.
fn list_inertias(model: &Model) {
    say!("discs and gears (mass m, polar inertia I_p, diametral inertia I_d):");
    let mut any = false;
    for shaft in &model.shafts {
        for (i, d) in shaft.discs.iter().enumerate() {
            any = true;
            let name = d.name.clone().unwrap_or_else(|| format!("{}.disc[{i}]", shaft.name));
            say!(
                "  {:<16} disc  {:<14} m = {} kg, I_p = {} kg m^2, I_d = {} kg m^2",
                name,
                format!("{}:{}", shaft.name, d.node),
                num(d.mass),
                num(d.polar_inertia),
                num(d.diametral_inertia)
            );
        }
        for g in &shaft.gears {
            any = true;
            say!(
                "  {:<16} gear  {:<14} m = {} kg, I_p = {} kg m^2, I_d = {} kg m^2, {} teeth{}",
                g.name,
                format!("{}:{}", shaft.name, g.node),
                num(g.mass),
                num(g.polar_inertia),
                num(g.diametral_inertia),
                g.teeth,
                if g.free_rotating { ", free-rotating" } else { "" }
            );
        }
    }
    if !any {
        say!("  none");
    }
    if !model.bodies.is_empty() || !model.masses.is_empty() {
        say!("bodies and point masses (m; I_x, I_y, I_z):");
        for b in &model.bodies {
            let [ix, iy, iz] = b.inertia;
            let spin = b.speed_of.map_or(String::new(), |s| format!(", spins with {}", model.shafts[s].name));
            say!("  {:<16} body  m = {} kg; {}, {}, {} kg m^2{spin}", b.name, num(b.mass), num(ix), num(iy), num(iz));
        }
        for (i, p) in model.masses.iter().enumerate() {
            let name = p.name.clone().unwrap_or_else(|| format!("mass[{i}]"));
            let [ix, iy, iz] = p.inertia;
            say!(
                "  {:<16} mass  {:<14} m = {} kg; {}, {}, {} kg m^2",
                name,
                model.node_label(&p.node),
                num(p.mass),
                num(ix),
                num(iy),
                num(iz)
            );
        }
    }
}

/// Every bearing (linear and rolling), spring, mesh and torsional coupling with its parameters.
fn list_couplings(model: &Model) {
    let gear = |g: &gearvib::model::GearRef| model.shafts[g.shaft].gears[g.gear].name.clone();
    if model.bearings.is_empty() {
        say!("bearings: none");
    } else {
        say!("bearings (inner race -> outer race):");
    }
    for b in &model.bearings {
        let ends = format!("{} -> {}", model.node_label(&b.inner), model.endpoint_label(&b.outer));
        let details = match &b.model {
            BearingModel::Linear(l) => {
                let terms: Vec<String> = [
                    ("kxx", l.kxx, "N/m"),
                    ("kyy", l.kyy, "N/m"),
                    ("kxy", l.kxy, "N/m"),
                    ("kyx", l.kyx, "N/m"),
                    ("kzz", l.kzz, "N/m"),
                    ("cxx", l.cxx, "N s/m"),
                    ("cyy", l.cyy, "N s/m"),
                    ("cxy", l.cxy, "N s/m"),
                    ("cyx", l.cyx, "N s/m"),
                    ("czz", l.czz, "N s/m"),
                    ("krx", l.krx, "N m/rad"),
                    ("kry", l.kry, "N m/rad"),
                ]
                .iter()
                .filter(|t| t.1 != 0.0)
                .map(|(key, v, unit)| format!("{key} = {} {unit}", num(*v)))
                .collect();
                if terms.is_empty() {
                    "linear, all coefficients 0".to_string()
                } else {
                    format!("linear, {}", terms.join(", "))
                }
            }
            BearingModel::Rolling(r) => format!(
                "rolling, {} {}s, k_c = {} N/m^{}, clearance = {} m per element (diametral {} m), \
                 alpha = {} rad, d_m = {} m, D = {} m, beta_B = {} s, axial {}",
                r.elements,
                match r.element {
                    RollingElement::Ball => "ball",
                    RollingElement::Roller => "roller",
                },
                num(r.contact_stiffness),
                match r.element {
                    RollingElement::Ball => "(3/2)",
                    RollingElement::Roller => "(10/9)",
                },
                num(r.clearance),
                num(2.0 * r.clearance),
                num(r.contact_angle),
                num(r.pitch_diameter),
                num(r.element_diameter),
                num(r.damping_factor),
                match r.axial {
                    AxialSupport::Free => "free".to_string(),
                    AxialSupport::OneSided => "one-sided (carries the inner race's +z displacement)".to_string(),
                    AxialSupport::OneSidedReverse => {
                        "one-sided-reverse (carries the inner race's -z displacement)".to_string()
                    }
                    AxialSupport::Locating if r.axial_stiffness > 0.0 => format!(
                        "locating (ribs: k_a = {} N/m, axial play {} m)",
                        num(r.axial_stiffness),
                        num(r.axial_clearance)
                    ),
                    AxialSupport::Locating => "locating (contact lines at +alpha and -alpha)".to_string(),
                }
            ),
        };
        say!("  {:<16} {ends}: {details}", b.name);
    }
    if !model.springs.is_empty() {
        say!("springs ([x, y, z, rx, ry, rz]):");
        for (i, sp) in model.springs.iter().enumerate() {
            let name = sp.name.clone().unwrap_or_else(|| format!("spring[{i}]"));
            let list = |v: &[f64; 6]| v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ");
            say!(
                "  {:<16} {} -> {}: stiffness [{}], damping [{}]",
                name,
                model.node_label(&sp.node),
                model.endpoint_label(&sp.to),
                list(&sp.stiffness),
                list(&sp.damping)
            );
        }
    }
    if let Some(h) = model.housing.as_ref().filter(|h| !h.supports.is_empty()) {
        say!("housing supports to the frame ([x, y, z, rx, ry, rz]):");
        let list = |v: &[f64; 6]| v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ");
        for (i, sp) in h.supports.iter().enumerate() {
            let at = match sp.location {
                SupportLocation::Node(id) => format!("node {id}"),
                SupportLocation::Position(p) => {
                    format!("the node nearest to [{}, {}, {}] m", num(p[0]), num(p[1]), num(p[2]))
                }
            };
            say!(
                "  {:<16} {at}: stiffness [{}], damping [{}]",
                format!("support[{i}]"),
                list(&sp.stiffness),
                list(&sp.damping)
            );
        }
    }
    if !model.meshes.is_empty() {
        say!("meshes (driving -> driven gear):");
        for m in &model.meshes {
            let stiffness = match m.stiffness {
                MeshStiffness::SinglePair(k) => format!("single-pair stiffness {} N/m", num(k)),
                MeshStiffness::Mean(k) => format!("mean stiffness {} N/m", num(k)),
            };
            say!(
                "  {:<16} {} -> {}: backlash {} m, {stiffness}, damping {} N s/m",
                m.name,
                gear(&m.driving),
                gear(&m.driven),
                num(m.backlash),
                num(m.damping)
            );
        }
    }
    if model.couplings.is_empty() {
        say!("torsional couplings: none");
    } else {
        say!("torsional couplings (to motor and brake):");
    }
    for c in &model.couplings {
        let side = match c.side {
            CouplingSide::Drive => "drive",
            CouplingSide::Brake => "brake",
        };
        say!(
            "  {:<16} {side:<5} {:<14} k_t = {} N m/rad, c_t = {} N m s/rad",
            c.name,
            model.node_label(&c.node),
            num(c.torsional_stiffness),
            num(c.torsional_damping)
        );
    }
}

/// A shaft's or the housing's structural damping, as written in the model.
fn damping_label(d: &Damping) -> String {
    match d {
        Damping::None => "none".into(),
        Damping::Rayleigh { alpha, beta } => format!("Rayleigh alpha = {} 1/s, beta = {} s", num(*alpha), num(*beta)),
        Damping::ModalRatio(z) => format!("modal ratio {}", num(*z)),
        Damping::ModalRatios(z) => {
            format!(
                "modal ratios [{}] (the last for further modes)",
                z.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
            )
        }
    }
}

/// What `simulate` (and every command that condenses the drive) would refuse in a valid model,
/// found without building the drive: a `[[mesh]]` whose gears cannot mesh (no path of
/// contact, tip interference, centre distance not above the base radii: the mesh geometry is
/// built as `simulate` builds it) and a generated housing that cannot be meshed (bores outside
/// the walls or overlapping: the generator's parameter check, which runs without meshing).
/// Each error names the key and, with the source text, its line.
fn setup_errors(model: &Model, label: &str, src: Option<&str>) -> Vec<ModelError> {
    let f = &model.source;
    let mut errors = Vec::new();
    for (i, m) in model.meshes.iter().enumerate() {
        if let Err(e) = gearvib::couplings::build_mesh(model, i) {
            // Validation keeps the meshes in file order; look the table up by name all the same.
            let j = f.mesh.iter().position(|d| d.name.get_ref() == &m.name).unwrap_or(i);
            let span = f.mesh.get(j).map(|d| d.name.span());
            errors.push(ModelError::new(
                label,
                format!("mesh[{j}]"),
                src,
                span,
                format!("{e}; `simulate` would refuse it"),
                Some(
                    "gears that can mesh: tip circles that overlap between the base circles' tangents (teeth, \
                     normal_module, addendum_coefficient, profile_shift, and the shafts' axes that set the centre \
                     distance)"
                        .into(),
                ),
            ));
        }
    }
    let (Some(params), Some(h), Some(hdef)) =
        (gearvib::housing::from_model::generated_params(model), model.housing.as_ref(), f.housing.as_ref())
    else {
        return errors;
    };
    // The generator's bores are the ring seats in seat order.
    let rings: Vec<usize> = h
        .seats
        .iter()
        .enumerate()
        .filter(|(_, s)| matches!(s.location, gearvib::model::SeatLocation::Ring { .. }))
        .map(|(k, _)| k)
        .collect();
    let seat_of_bore = |text: &str| -> String {
        let mut text = text.to_string();
        for (b, &k) in rings.iter().enumerate().rev() {
            text = text.replace(&format!("bores[{b}]"), &format!("the bore of seat `{}`", h.seats[k].name));
        }
        text
    };
    for p in params.validate() {
        let bore = p
            .name
            .strip_prefix("bores[")
            .and_then(|r| r.split_once(']'))
            .and_then(|(b, rest)| Some((b.parse::<usize>().ok()?, rest.trim_start_matches('.').to_string())));
        let located = bore.and_then(|(b, field)| {
            let k = *rings.get(b)?;
            let ring = hdef.get_ref().seat.get(k)?.ring.as_ref()?;
            Some((k, field, ring.span()))
        });
        let (path, span, message) = match located {
            Some((k, field, span)) => {
                let what =
                    if field.is_empty() { "its bore".to_string() } else { format!("its bore's {field} = {}", p.value) };
                (
                    format!("housing.seat[{k}].ring"),
                    span,
                    format!(
                        "seat `{}`: the generated housing cannot mesh {what}; `simulate` would refuse it",
                        h.seats[k].name
                    ),
                )
            }
            None => (
                "housing.generated".to_string(),
                hdef.get_ref().generated.as_ref().map_or(hdef.span(), |g| g.span()),
                format!(
                    "the generated housing cannot be meshed: its `{}` = {}; `simulate` would refuse it",
                    p.name, p.value
                ),
            ),
        };
        errors.push(ModelError::new(label, path, src, Some(span), message, Some(seat_of_bore(&p.expected))));
    }
    errors.sort_by_key(|e| (e.line.unwrap_or(usize::MAX), e.column.unwrap_or(0)));
    errors
}
