//! The damped driven pendulum θ'' + 0.5 θ' + sin θ = A cos(2t/3) (Baker & Gollub, *Chaotic
//! dynamics: an introduction*, 2nd ed., Cambridge 1996) through gearvib's generic analysis
//! layer: the period-doubling cascade from A = 1.06 upwards on its libration branch, each
//! doubling point refined as the amplitude where a Floquet multiplier of the period-2^k
//! orbit crosses −1, and the ratios of successive gaps next to Feigenbaum's δ. Five doubling
//! points (period 1 → 2 → … → 32) in about 2 s at rtol 1e-12: δ₂, δ₃, δ₄.
//!
//! `cargo run --release --example driven_pendulum -- --out DIR` writes `DIR/cascade.csv`
//! (every orbit computed) and `DIR/summary.json` (`doubling_points`, `delta`, and the same
//! at integration tolerances 1e-9, 1e-11 and 1e-12 to show their convergence).

use gearvib::analysis::cascade::{delta_ratios, FEIGENBAUM_DELTA};
use gearvib::analysis::{cascade, AnalysisError, Cascade, CascadeOptions, ForcedSystem, ShootingOptions};
use gearvib_ode::{Options, System};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

const DAMPING: f64 = 0.5;
const OMEGA: f64 = 2.0 / 3.0;

/// θ'' + 0.5 θ' + sin θ = A cos(ωt), ω = 2/3, as y = (θ, θ').
#[derive(Debug, Clone)]
struct Pendulum {
    amplitude: f64,
}

impl System for Pendulum {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -DAMPING * y[1] - y[0].sin() + self.amplitude * (OMEGA * t).cos();
    }
}

impl ForcedSystem for Pendulum {
    fn period(&self) -> Option<f64> {
        Some(2.0 * std::f64::consts::PI / OMEGA)
    }
    fn start(&self) -> (f64, Vec<f64>) {
        (0.0, vec![0.0, 0.0])
    }
    fn sync_branch(&mut self, _t: f64, _y: &[f64]) {}
    fn jvp(&mut self, _t: f64, y: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        out[0] = v[1];
        out[1] = -y[0].cos() * v[0] - DAMPING * v[1];
        true
    }
}

/// θ in (−π, π]: the cascade's orbits librate about θ = 2πj, and the transient decides j.
fn wrap(theta: f64) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    let w = theta.rem_euclid(tau);
    if w > std::f64::consts::PI {
        w - tau
    } else {
        w
    }
}

fn run(rtol: f64) -> Result<Cascade, AnalysisError> {
    let mut p = Pendulum { amplitude: 1.06 };
    let period = p.period().expect("forced");
    let mut integration = Options::default().with_tol(rtol, rtol);
    integration.h_max = period / 8.0;
    let mut shooting = ShootingOptions::new(integration);
    // Newton cannot resolve corrections below the integration error.
    shooting.tol = (100.0 * rtol).max(1e-11);
    let mut opts = CascadeOptions::new(shooting);
    opts.tol_param = 1e-10;
    opts.first_step = 1e-3;
    opts.doublings = 5;
    let (t0, y0) = p.start();
    cascade(
        &mut p,
        |s: &mut Pendulum, a| {
            s.amplitude = a;
            Ok(())
        },
        1.06,
        1.09,
        t0,
        &y0,
        &opts,
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut out = PathBuf::from("pendulum-cascade");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(args.next().ok_or("--out needs a folder")?),
            "-h" | "--help" => {
                println!(
                    "driven_pendulum [--out DIR]: the period-doubling cascade of θ'' + 0.5θ' + sin θ = A cos(2t/3)"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    std::fs::create_dir_all(&out)?;
    let mut table = Vec::new();
    let mut best = None;
    for rtol in [1e-9, 1e-11, 1e-12] {
        let clock = Instant::now();
        let c = run(rtol)?;
        let secs = clock.elapsed().as_secs_f64();
        println!("rtol {rtol:e}: {} doubling points in {secs:.1} s", c.doubling_points.len());
        for (k, (p, per)) in c.doubling_points.iter().zip(&c.periods).enumerate() {
            println!("  p_{} = {p:.12}  (period {per} → {})", k + 1, 2 * per);
        }
        for (k, d) in c.delta.iter().enumerate() {
            println!(
                "  δ_{} = {d:.5}  ({:+.3} % from Feigenbaum's {FEIGENBAUM_DELTA:.9})",
                k + 2,
                100.0 * (d / FEIGENBAUM_DELTA - 1.0)
            );
        }
        table.push(serde_json::json!({
            "rtol": rtol,
            "doubling_points": c.doubling_points,
            "delta": c.delta,
            "seconds": secs,
            "orbits_computed": c.rows.len(),
        }));
        best = Some((rtol, c));
    }
    let (rtol, c) = best.expect("three runs");
    let points_of = |i: usize| -> Vec<f64> {
        table[i]["doubling_points"]
            .as_array()
            .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
            .unwrap_or_default()
    };
    let max_change = |i: usize, j: usize| -> f64 {
        points_of(i).iter().zip(points_of(j)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    };
    let change_9_12 = max_change(0, 2);
    let change_11_12 = max_change(1, 2);
    println!(
        "largest change of a doubling point: rtol 1e-9 → 1e-12 {change_9_12:.2e}, 1e-11 → 1e-12 {change_11_12:.2e}"
    );

    let mut csv = std::io::BufWriter::new(std::fs::File::create(out.join("cascade.csv"))?);
    writeln!(csv, "A,kind,periods,theta,omega,mu1_re,mu1_im,mu2_re,mu2_im,det_i_plus_m,newton_iterations,residual")?;
    for r in &c.rows {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{:e}",
            r.param,
            r.kind.as_str(),
            r.periods,
            wrap(r.state[0]),
            r.state[1],
            r.multipliers[0].0,
            r.multipliers[0].1,
            r.multipliers[1].0,
            r.multipliers[1].1,
            r.det_i_plus_m,
            r.newton_iterations,
            r.residual
        )?;
    }
    csv.flush()?;
    let summary = serde_json::json!({
        "system": "damped driven pendulum θ'' + 0.5 θ' + sin θ = A cos(2t/3) (Baker & Gollub)",
        "parameter": "A",
        "from": 1.06,
        "direction": "increasing",
        "method": "shooting on the stroboscopic map (T = 3π) with Newton on the monodromy matrix; doubling where det(I + M) of the period-2^k orbit changes sign (a multiplier crosses −1), refined by Illinois bracketing",
        "doubling_points": c.doubling_points,
        "brackets": c.brackets,
        "periods": c.periods,
        "delta": c.delta,
        "delta_index": "delta[i] = δ_{i+2} = (p_{i+2} − p_{i+1}) / (p_{i+3} − p_{i+2})",
        "feigenbaum_delta": FEIGENBAUM_DELTA,
        "delta_relative_error": c.delta.iter().map(|d| d / FEIGENBAUM_DELTA - 1.0).collect::<Vec<_>>(),
        "tol_param": 1e-10,
        "tolerance": "each point's final bracket is at most tol_param wide; max_change_* shows what the integration tolerance moves them by",
        "rtol": rtol,
        "convergence": table,
        "max_change_rtol_1e-9_to_1e-12": change_9_12,
        "max_change_rtol_1e-11_to_1e-12": change_11_12,
        "check_delta_from_points": delta_ratios(&c.doubling_points),
    });
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
    println!("wrote {}/cascade.csv and summary.json", out.display());
    Ok(())
}
