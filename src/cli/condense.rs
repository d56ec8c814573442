//! `gearvib condense MODEL --out DIR`: export the condensed model of eq. (14) so that anyone can
//! rebuild it outside gearvib (e.g. `benches/` compares with SciPy on these files).

use super::{load_model, CliError};
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib_output::{write_npy_matrix, write_npy_vector};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct CondenseArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis, no operating speed): each refusal becomes a warning.
    /// For research models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    /// Folder for the matrices (NPY and Matrix Market) and index.json.
    #[arg(long, default_value = "gearvib-out/condense")]
    pub out: PathBuf,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

#[derive(Debug, Serialize)]
struct MeshIndex {
    name: String,
    /// File with the row c (d = c·x), length m.
    row: String,
    /// File with the back-flank row c_b (d_b = c_b·x, SPEC §5): the back contact closes at
    /// GD_b = d_b + Δ_TE = c and pushes along c_b; in pure torsion c_b = −c.
    back_row: String,
    mean_stiffness: f64,
    single_pair_stiffness: f64,
    contact_ratio: f64,
    stiffness_law: String,
    /// φ of Cai's law, rad of the mesh cycle: pair p enters at (p + φ/2π)·mesh_period.
    stiffness_phase: f64,
    mesh_period: f64,
    backlash: f64,
    damping: f64,
    damping_mode: String,
    /// (A_k, φ_k) of Δ(t) = Σ_k A_k sin(2πk t/mesh_period + φ_k), k = 1, 2, …
    transmission_error: Vec<(f64, f64)>,
}

#[derive(Debug, Serialize)]
struct BearingIndex {
    name: String,
    /// 3 × m: translations of the inner race (and of the outer race, if not the ground).
    inner_rows: String,
    outer_rows: Option<String>,
    /// 3 × 3 K_B in the linear operator.
    linear_stiffness: [[f64; 3]; 3],
    elements: usize,
    hertz_exponent: f64,
    contact_stiffness: f64,
    clearance: f64,
    contact_angle: f64,
    cage_speed: f64,
    initial_angle: f64,
}

/// An `[[excitation]]`: the generalised force `row · A cos(ω t + φ)`.
#[derive(Debug, Serialize)]
struct ExcitationIndex {
    name: String,
    /// File with the load direction Vᵀ e_c, length m.
    row: String,
    amplitude: f64,
    phase: f64,
    /// ω/2π at the exported driving speed, Hz.
    frequency_hz: f64,
}

#[derive(Debug, Serialize)]
struct Index {
    command: &'static str,
    gearvib_version: &'static str,
    model: String,
    equation: &'static str,
    size: usize,
    driving_speed_rad_s: f64,
    static_residual: f64,
    files: Vec<(&'static str, String)>,
    blocks: Vec<(String, usize, usize, f64)>,
    meshes: Vec<MeshIndex>,
    bearings: Vec<BearingIndex>,
    excitations: Vec<ExcitationIndex>,
}

fn write_matrix(
    dir: &Path,
    stem: &str,
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Result<String, CliError> {
    // NPY is row-major (C order).
    let mut data = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for j in 0..cols {
            data.push(at(i, j));
        }
    }
    write_npy_matrix(dir.join(format!("{stem}.npy")), rows, cols, &data)?;
    let (mut r, mut c, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..cols {
        for i in 0..rows {
            let x = at(i, j);
            if x != 0.0 {
                r.push(i as u32);
                c.push(j as u32);
                v.push(x);
            }
        }
    }
    let mtx = gearvib_mtx::SparseMatrix {
        nrows: rows,
        ncols: cols,
        symmetry: gearvib_mtx::Symmetry::General,
        rows: r,
        cols: c,
        values: v,
    };
    gearvib_mtx::write_matrix_market_file(dir.join(format!("{stem}.mtx")), &mtx, &["gearvib condensed model"])
        .map_err(CliError::Mtx)?;
    Ok(format!("{stem}.npy"))
}

pub fn run(args: &CondenseArgs) -> Result<(), CliError> {
    args.memory.apply();
    let (model, source) = load_model(&args.model, !args.no_plausibility)?;
    let out = super::output_dir(&args.out)?;
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: args.cache.cache() };
    let (g, state) = super::progress::timed(super::progress::CONDENSING, || {
        Gearbox::from_model_observed(&model, &options, &mut super::progress::housing_observer)
    })
    .map_err(|e| super::gearbox_error(&model, e))?;
    let dir = out.path();
    let m = g.size();
    let mut files = vec![
        ("stiffness K (Λ + Vᵀ(K_B + K_G)V)", write_matrix(dir, "stiffness", m, m, |i, j| g.stiffness[(i, j)])?),
        (
            "damping D (B + Vᵀ(B_B + B_G)V, without gyroscopics)",
            write_matrix(dir, "damping", m, m, |i, j| g.linear.damping[(i, j)])?,
        ),
        (
            "gyroscopic G per unit ω₀ (eq. 15)",
            write_matrix(dir, "gyroscopic", m, m, |i, j| g.linear.gyroscopic[(i, j)])?,
        ),
    ];
    write_npy_vector(dir.join("static_load.npy"), &g.static_load)?;
    write_npy_vector(dir.join("static_state.npy"), &state.x)?;
    files.push(("Vᵀ f_E, the couplings' static torques", "static_load.npy".into()));
    files.push(("x of the static state (16)", "static_state.npy".into()));
    let write_row = |row: &gearvib::condensed::CouplingRow, file: String| -> Result<String, CliError> {
        let mut dense = vec![0.0; m];
        for (o, c) in &row.pieces {
            for (d, v) in dense[*o..*o + c.len()].iter_mut().zip(c) {
                *d += v;
            }
        }
        write_npy_vector(dir.join(&file), &dense)?;
        Ok(file)
    };
    let mut meshes = Vec::new();
    for mc in &g.meshes {
        let file = write_row(&mc.row, format!("mesh_{}_row.npy", mc.name))?;
        let back_row = write_row(&mc.back_row, format!("mesh_{}_back_row.npy", mc.name))?;
        let s = mc.mesh.stiffness();
        meshes.push(MeshIndex {
            name: mc.name.clone(),
            row: file,
            back_row,
            mean_stiffness: s.mean_stiffness(),
            single_pair_stiffness: s.single_pair_stiffness(),
            contact_ratio: mc.mesh.geometry().total_contact_ratio(),
            stiffness_law: format!("{:?}", s.law()).to_lowercase(),
            stiffness_phase: s.phase(),
            mesh_period: mc.mesh.period(),
            backlash: mc.mesh.law().backlash(),
            damping: mc.mesh.law().damping(),
            damping_mode: format!("{:?}", mc.mesh.law().damping_mode()).to_lowercase(),
            transmission_error: mc
                .mesh
                .transmission_error()
                .harmonics()
                .iter()
                .map(|h| (h.amplitude, h.phase))
                .collect(),
        });
    }
    let mut bearings = Vec::new();
    for b in &g.bearings {
        let rows = |e: &gearvib::condensed::Endpoint, stem: String| -> Result<String, CliError> {
            let file = format!("{stem}.npy");
            let mut data = vec![0.0; 3 * m];
            for c in 0..3 {
                for j in 0..e.rows.ncols() {
                    data[c * m + e.offset + j] = e.rows[(c, j)];
                }
            }
            write_npy_matrix(dir.join(&file), 3, m, &data)?;
            Ok(file)
        };
        let d = b.bearing.data();
        bearings.push(BearingIndex {
            name: b.name.clone(),
            inner_rows: rows(&b.inner, format!("bearing_{}_inner", b.name))?,
            outer_rows: b.outer.as_ref().map(|o| rows(o, format!("bearing_{}_outer", b.name))).transpose()?,
            linear_stiffness: b.linear_stiffness,
            elements: d.elements,
            hertz_exponent: b.bearing.hertz_exponent(),
            contact_stiffness: d.contact_stiffness,
            clearance: d.clearance,
            contact_angle: d.contact_angle,
            cage_speed: b.bearing.cage_speed(),
            initial_angle: d.initial_angle,
        });
    }
    let excitations = g
        .excitations
        .iter()
        .enumerate()
        .map(|(i, e)| {
            Ok(ExcitationIndex {
                name: e.name.clone(),
                row: write_row(&e.row, format!("excitation_{i}_row.npy"))?,
                amplitude: e.amplitude,
                phase: e.phase,
                frequency_hz: e.frequency_hz(),
            })
        })
        .collect::<Result<Vec<_>, CliError>>()?;
    let index = Index {
        command: "condense",
        gearvib_version: env!("CARGO_PKG_VERSION"),
        model: model.name.clone(),
        equation: "ẍ = f_E + Σ_excitations e A cos(ω t + φ) − K x − (D + ω₀ G) ẋ − Σ_meshes [c (F_front − k̄ d − b ḋ) + c_b F_back] + Σ_bearings R_inᵀ r − R_outᵀ r, d = c·x, GD = d − Δ_TE, GD_b = c_b·x + Δ_TE, F_front = k GD + b ĠD if GD > 0 (b ĠD in the gap with damping_mode always), F_back = k (GD_b − c) + b ĠD_b if GD_b > c, r = F_Hertz(Δ) + K_B Δ, Δ = R_in x − R_out x",
        size: m,
        driving_speed_rad_s: g.omega0,
        static_residual: state.residual,
        files,
        blocks: g.linear.blocks.iter().map(|b| (b.name.clone(), b.offset, b.count(), b.highest_frequency_hz())).collect(),
        meshes,
        bearings,
        excitations,
    };
    let path = dir.join("index.json");
    gearvib_output::write_json(&path, &index)?;
    #[derive(Serialize)]
    struct Results {
        /// The full description of every file and coupling law.
        index: &'static str,
        size: usize,
        driving_speed_rad_s: f64,
        static_residual: f64,
    }
    let results =
        Results { index: "index.json", size: m, driving_speed_rad_s: g.omega0, static_residual: state.residual };
    super::summary::Summary::new("condense", Some(&source), args).results(&results).write(dir)?;
    say!(
        "condensed `{}`: m = {m} ({} blocks), {} meshes, {} bearings; static residual {:.2e} N",
        model.name,
        index.blocks.len(),
        index.meshes.len(),
        index.bearings.len(),
        state.residual
    );
    super::publish(out)?;
    Ok(())
}
