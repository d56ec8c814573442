//! `gearvib check MODEL`: validate and summarise a model file.

use super::{load_model, CliError};
use gearvib::model::ExcitationFrequency;
use gearvib::subsystem::from_model::{build_subsystems, inter_subsystem_couplings};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
}

pub fn run(args: &CheckArgs) -> Result<(), CliError> {
    let model = load_model(&args.model)?;
    let subsystems = build_subsystems(&model);
    say!("model `{}` ({}) is valid", model.name, args.model.display());
    if let Some(d) = &model.description {
        say!("  {d}");
    }
    say!("subsystems:");
    let mut total = 0;
    for s in &subsystems {
        let elements = model.shafts.iter().find(|sh| sh.name == s.name).map_or(0, |sh| sh.elements.len());
        say!(
            "  {:<16} {:<7} {:>4} nodes {:>5} DOF {:>4} beam elements",
            s.name,
            format!("{:?}", s.kind).to_lowercase(),
            s.node_count(),
            s.dof_count(),
            elements
        );
        total += s.dof_count();
    }
    if let Some(h) = &model.housing {
        say!("  {:<16} housing (FE matrices: reduced to {} modes)", h.name, h.modes);
    }
    say!("  total {total} DOF in the rotating and lumped subsystems");
    let couplings = inter_subsystem_couplings(&model);
    say!("couplings: {}", if couplings.is_empty() { "none".to_string() } else { couplings.join(", ") });
    if !model.excitations.is_empty() {
        say!("excitations:");
        for (i, e) in model.excitations.iter().enumerate() {
            let name = e.name.clone().unwrap_or_else(|| format!("excitation[{i}]"));
            let frequency = match e.frequency {
                ExcitationFrequency::Fixed(hz) => format!("{hz} Hz"),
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
    say!("speeds at {} rpm of the driving shaft:", model.operating.speed_rpm);
    let speeds = model.shaft_speeds();
    for (shaft, omega) in model.shafts.iter().zip(speeds) {
        say!("  {:<16} {:>10.2} rpm {:>10.3} rad/s", shaft.name, omega * 60.0 / (2.0 * std::f64::consts::PI), omega);
    }
    Ok(())
}
