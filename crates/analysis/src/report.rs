//! `shimmy report`: every figure of the paper reproduced, with a Markdown and an HTML
//! page comparing each claim of the paper with this project's numbers.

use super::branch::{bifurcation_diagram, cycle_at_speed, Diagram, Options};
use super::onset_curve::{onset_curve, OnsetCurve};
use super::output::{diagram_csv, diagram_panels, onset_csv, onset_panel};
use super::plot::{save, LineStyle, Panel};
use super::sweep::{speed_grid, sweep, SweepPoint, SweepSettings};
use super::AnalysisError;
use rayon::prelude::*;
use shimmy_core::model::Inputs;
use shimmy_core::onset::{onset, HopfPoint, DEFAULT_SCAN};
use shimmy_core::params::{Kinematics, Parameters, TyreKind};
use shimmy_core::simulation::Simulation;
use shimmy_core::time_history::{simulate, SpeedProfile, DEFAULT_LOAD};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One row of the comparison with the paper.
#[derive(Debug, Clone)]
pub struct Claim {
    pub claim: String,
    pub paper: String,
    pub ours: String,
    pub explanation: String,
}

/// What the report wrote.
#[derive(Debug, Clone)]
pub struct Report {
    pub dir: PathBuf,
    pub figures: Vec<(String, String)>,
    pub claims: Vec<Claim>,
}

fn params(tyre: TyreKind) -> Parameters {
    Parameters {
        tyre,
        ..Parameters::default()
    }
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> AnalysisError + '_ {
    move |e| AnalysisError::Io(format!("cannot write {}: {e}", path.display()))
}

/// Finite-time reading of the onset: the lowest speed of `speeds` at which a simulation
/// started from ψ₀ still has, over the last 0.1 s before each time in `times`, a
/// half peak-to-peak amplitude of at least `fraction`·ψ₀. Returns one reading per time.
pub fn finite_time_onset(
    p: &Parameters,
    load: f64,
    speeds: &[f64],
    times: &[f64],
    fraction: f64,
) -> Result<Vec<Option<f64>>, AnalysisError> {
    let window = 0.1;
    let amps: Vec<Result<Vec<f64>, AnalysisError>> = speeds
        .par_iter()
        .map(|&v| {
            let mut sim = Simulation::new(p.clone(), Inputs::constant(v, load), 0.0)?;
            let mut out = Vec::with_capacity(times.len());
            for &t_end in times {
                sim.advance_to(t_end - window)?;
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                let n = 500;
                let t0 = sim.time();
                for k in 1..=n {
                    sim.advance_to(t0 + window * k as f64 / n as f64)?;
                    let psi = sim.state()[0];
                    lo = lo.min(psi);
                    hi = hi.max(psi);
                }
                out.push(0.5 * (hi - lo));
            }
            Ok(out)
        })
        .collect();
    let mut table = Vec::with_capacity(speeds.len());
    for a in amps {
        table.push(a?);
    }
    let threshold = fraction * p.psi0.abs();
    Ok((0..times.len())
        .map(|j| {
            speeds
                .iter()
                .zip(&table)
                .find(|(_, a)| a[j] >= threshold)
                .map(|(v, _)| *v)
        })
        .collect())
}

struct Writer {
    dir: PathBuf,
    figures: Vec<(String, String)>,
}

impl Writer {
    fn figure(
        &mut self,
        name: &str,
        caption: &str,
        title: Option<&str>,
        panels: &[Panel],
        height: u32,
    ) -> Result<(), AnalysisError> {
        save(
            &self.dir.join(format!("{name}.png")),
            title,
            panels,
            920,
            height,
        )?;
        save(
            &self.dir.join(format!("{name}.svg")),
            title,
            panels,
            920,
            height,
        )?;
        self.figures
            .push((format!("{name}.png"), caption.to_string()));
        Ok(())
    }
    fn csv(&self, name: &str, text: &str) -> Result<(), AnalysisError> {
        let path = self.dir.join(name);
        std::fs::write(&path, text).map_err(io(&path))
    }
}

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Two panels (15 and 30 m/s) of ψ against time, and the half peak-to-peak amplitude
/// over the last 0.2 s of each run.
fn time_history_panels(
    p: &Parameters,
    name: &str,
    duration: f64,
) -> Result<(Vec<Panel>, Vec<f64>), AnalysisError> {
    let mut panels = Vec::new();
    let mut end_amps = Vec::new();
    for (k, v) in [15.0, 30.0].into_iter().enumerate() {
        let samples = simulate(p, SpeedProfile::Constant(v), DEFAULT_LOAD, duration, 2.5e-4)
            .map_err(|e| AnalysisError::NoConvergence(e.to_string()))?;
        let tail: Vec<f64> = samples
            .iter()
            .filter(|s| s.time >= duration - 0.2)
            .map(|s| s.outputs.psi)
            .collect();
        let lo = tail.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = tail.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        end_amps.push(0.5 * (hi - lo));
        let what = if k == 0 {
            "damped"
        } else {
            "limit-cycle oscillation (shimmy)"
        };
        let mut panel = Panel::new(
            &format!(
                "Yaw angle, {name} tyre, V = {v} m/s, ψ₀ = {:.0}°: {what}",
                p.psi0.to_degrees()
            ),
            "time t (s)",
            "yaw angle ψ (deg)",
        );
        panel.add(
            "",
            samples
                .iter()
                .map(|s| (s.time, deg(s.outputs.psi)))
                .collect(),
            LineStyle::Thin,
            k,
        );
        panels.push(panel);
    }
    Ok((panels, end_amps))
}

fn onset_of(p: &Parameters) -> Result<HopfPoint, AnalysisError> {
    onset(p, DEFAULT_LOAD, DEFAULT_SCAN)?
        .ok_or_else(|| AnalysisError::NoOnset(format!("no onset for the {} tyre", p.tyre)))
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("none in range".into(), |v| format!("{v:.2} m/s"))
}

/// Number of times [`write_report`] calls its `stage` callback.
pub const STAGES: u64 = 8;

/// Writes every figure, the CSV data, `report.md` and `report.html` into `dir`.
/// `stage` is told what is being computed.
pub fn write_report(dir: &Path, stage: &(dyn Fn(&str) + Sync)) -> Result<Report, AnalysisError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| AnalysisError::Io(format!("cannot create {}: {e}", dir.display())))?;
    let mut w = Writer {
        dir: dir.to_path_buf(),
        figures: Vec::new(),
    };
    let mut claims = Vec::new();
    let options = Options::default();
    let som = params(TyreKind::SOMIESKI);
    let vs = params(TyreKind::VON_SCHLIPPE);
    let h_som = onset_of(&som)?;
    let h_vs = onset_of(&vs)?;

    // Figures 5 and 6: time histories.
    stage("time histories (figures 5, 6)");
    let (panels5, amps5) = time_history_panels(&som, "Somieski", 1.0)?;
    w.figure(
        "fig5_time_somieski",
        "Figure 5 reproduced: yaw angle ψ against time for the Somieski tyre at 15 m/s (decays) and 30 m/s (grows into the limit cycle).",
        None,
        &panels5,
        330,
    )?;
    let (panels6, amps6) = time_history_panels(&vs, "von Schlippe", 1.5)?;
    w.figure(
        "fig6_time_von_schlippe",
        "Figure 6 reproduced: yaw angle ψ against time for the von Schlippe tyre at 15 m/s and 30 m/s.",
        None,
        &panels6,
        330,
    )?;
    let lco30_som = cycle_at_speed(&som, DEFAULT_LOAD, 30.0, &options)?;
    let lco30_vs = cycle_at_speed(&vs, DEFAULT_LOAD, 30.0, &options)?;
    claims.push(Claim {
        claim: "Time histories: damped at 15 m/s, limit-cycle oscillation at 30 m/s, both models (Figs 5, 6)".into(),
        paper: "damped at 15 m/s, LCO at 30 m/s".into(),
        ours: format!(
            "Somieski: amplitude at the end of the run (1 s) {:.4}° at 15 m/s, {:.2}° at 30 m/s (cycle by continuation {:.2}°, stable); von Schlippe (1.5 s): {:.4}° and {:.2}° (cycle {:.2}°, stable)",
            deg(amps5[0]), deg(amps5[1]), deg(lco30_som.amplitude_psi),
            deg(amps6[0]), deg(amps6[1]), deg(lco30_vs.amplitude_psi)
        ),
        explanation: "Agrees. 15 m/s lies below both onset speeds, 30 m/s above; the 30 m/s runs settle on the stable cycles that continuation finds.".into(),
    });

    // Figure 7: bifurcation diagrams, continuation and sweeps.
    stage("bifurcation diagrams and sweeps (figure 7)");
    let range = (5.0, 80.0);
    let d_som = bifurcation_diagram(&som, DEFAULT_LOAD, range, &options)?;
    let d_vs = bifurcation_diagram(&vs, DEFAULT_LOAD, range, &options)?;
    d_som.require_branches()?;
    d_vs.require_branches()?;
    w.csv("bifurcation_somieski.csv", &diagram_csv(&d_som))?;
    w.csv("bifurcation_von_schlippe.csv", &diagram_csv(&d_vs))?;
    let speeds = speed_grid(range.0, range.1, 2.5)?;
    let settings = SweepSettings::default();
    let noop = |_: ()| {};
    let tick = || noop(());
    let (up_s, down_s) = sweep(&som, DEFAULT_LOAD, &speeds, &settings, &tick)?;
    let (up_v, down_v) = sweep(&vs, DEFAULT_LOAD, &speeds, &settings, &tick)?;
    w.csv(
        "sweep_somieski.csv",
        &super::output::sweep_csv(&up_s, &down_s),
    )?;
    w.csv(
        "sweep_von_schlippe.csv",
        &super::output::sweep_csv(&up_v, &down_v),
    )?;
    let p7s = diagram_panels(&[("", &d_som)], &[("", &up_s, &down_s)], " (Somieski tyre)");
    w.figure(
        "fig7_bifurcation_somieski",
        "Figure 7 reproduced, Somieski tyre: limit-cycle amplitudes of ψ and y₁ by continuation (solid: stable by Floquet multipliers), with the paper's method (long simulations swept up and down, 3 s per speed) as circles.",
        None,
        &p7s,
        430,
    )?;
    let p7v = diagram_panels(
        &[("", &d_vs)],
        &[("", &up_v, &down_v)],
        " (von Schlippe tyre)",
    );
    w.figure(
        "fig7_bifurcation_von_schlippe",
        "Figure 7 reproduced, von Schlippe tyre: as for Somieski. Beyond about 27 m/s the yaw amplitude exceeds 30°, where the small-angle model is no longer physical.",
        None,
        &p7v,
        430,
    )?;
    let p7 = diagram_panels(
        &[("Somieski", &d_som), ("von Schlippe", &d_vs)],
        &[],
        ": both tyre models",
    );
    w.figure(
        "fig7_bifurcation_both",
        "Both tyre models in one diagram (continuation).",
        None,
        &p7,
        430,
    )?;
    claims.push(Claim {
        claim: "Shimmy onset (Hopf point), Somieski".into(),
        paper: "17.8 m/s (read from amplitude-vs-speed diagrams of time simulations)".into(),
        ours: format!(
            "{:.3} m/s exact (ω = {:.1} rad/s), {}",
            h_som.speed,
            h_som.omega,
            h_som.criticality.as_str()
        ),
        explanation: String::new(),
    });
    claims.push(Claim {
        claim: "Shimmy onset (Hopf point), von Schlippe".into(),
        paper: "19.6 m/s".into(),
        ours: format!(
            "{:.3} m/s exact (ω = {:.1} rad/s), {}",
            h_vs.speed,
            h_vs.omega,
            h_vs.criticality.as_str()
        ),
        explanation: String::new(),
    });

    // Finite-time readings of the onset.
    stage("finite-time readings of the onset");
    let times = [0.5, 1.0, 2.0, 5.0];
    let mut readings = Vec::new();
    let mut growth = Vec::new();
    for (p, h) in [(&som, &h_som), (&vs, &h_vs)] {
        let grid: Vec<f64> = (0..=200)
            .map(|k| h.speed - 4.0 + 0.025 * k as f64)
            .collect();
        readings.push(finite_time_onset(p, DEFAULT_LOAD, &grid, &times, 0.5)?);
        // From a 0.1° disturbance, shimmy read once the cycle has grown to 1°.
        let small = Parameters {
            psi0: 0.1f64.to_radians(),
            ..p.clone()
        };
        let grid: Vec<f64> = (0..=250).map(|k| h.speed + 0.04 * k as f64).collect();
        growth.push(finite_time_onset(
            &small,
            DEFAULT_LOAD,
            &grid,
            &times,
            10.0,
        )?);
    }
    for (i, (h, r)) in [(&h_som, &readings[0]), (&h_vs, &readings[1])]
        .iter()
        .enumerate()
    {
        let grown: Vec<String> = times
            .iter()
            .zip(growth[i].iter())
            .map(|(t, v)| format!("T = {t} s: {}", fmt_opt(*v)))
            .collect();
        let grown_predicted: Vec<String> = times
            .iter()
            .map(|t| format!("{:.2}", h.speed + 10f64.ln() / (h.growth_rate_slope * t)))
            .collect();
        let predicted: Vec<String> = times
            .iter()
            .map(|t| format!("{:.2}", h.speed - 2f64.ln() / (h.growth_rate_slope * t)))
            .collect();
        let read: Vec<String> = times
            .iter()
            .zip(r.iter())
            .map(|(t, v)| format!("T = {t} s: {}", fmt_opt(*v)))
            .collect();
        claims[1 + i].explanation = format!(
            "The exact onset is where the linearisation has roots ±iω (dRe λ/dV = {:.3} 1/s per m/s there). Near it the growth or decay rate is tiny, so a reading from time simulations of finite length T depends on T, the disturbance and the threshold, and converges to the exact value only as T → ∞. (a) Decay reading, 'half peak-to-peak over the last 0.1 s before T ≥ half the initial 1°': {} (linear estimate V* − ln 2/(T·dRe λ/dV): {} m/s), below V*, because below onset a finite simulation still shows oscillation. (b) Growth reading, 'from a 0.1° disturbance the oscillation has reached 1° by T': {} (estimate V* + ln 10/(T·dRe λ/dV): {} m/s), above V*. {}",
            h.growth_rate_slope,
            read.join(", "),
            predicted.join(", "),
            grown.join(", "),
            grown_predicted.join(", "),
            if i == 0 {
                "The paper's 17.8 m/s lies 0.84 m/s below the exact value, inside the spread of decay readings (as for T ≈ 1 s). A second mechanism gives the same number (docs/model.md, crates/core/tests/paper_difference.rs): a second-order fixed-step integrator with 1 ms steps adds negative damping to the 47 Hz mode and reads 17.71 m/s with the rule 'amplitude at the end of 2 s ≥ at the start'. The paper states neither its integrator nor its reading rule, so which one applies cannot be decided; the exact value depends on neither."
            } else {
                "The paper's 19.6 m/s lies 0.15 m/s above the exact value, inside the spread of growth readings (and docs/model.md's reading of a 1 s record from 1° gives 19.59 m/s). The paper does not state its reading criterion, so the residual differences cannot be attributed more precisely; the exact values here do not depend on one."
            }
        );
    }
    let consistent = Parameters {
        kinematics: Kinematics::Consistent,
        ..vs.clone()
    };
    let h_consistent = onset(&consistent, DEFAULT_LOAD, DEFAULT_SCAN)?;
    claims.push(Claim {
        claim: "von Schlippe kinematic sign convention (docs/model.md)".into(),
        paper: "signs as published".into(),
        ours: match h_consistent {
            Some(h) => format!(
                "published signs: {:.3} m/s; kinematically consistent signs (vonSchlippeKinematics=2): {:.3} m/s ({})",
                h_vs.speed,
                h.speed,
                h.criticality.as_str()
            ),
            None => format!(
                "published signs: {:.3} m/s; consistent signs: no onset in 1..150 m/s",
                h_vs.speed
            ),
        },
        explanation: "The published signs reproduce the paper's numbers; the consistent ones move the onset a lot (see docs/model.md in the repository). Every von Schlippe result here uses the published signs.".into(),
    });

    // Linear structure.
    stage("linear structure");
    let linear = |p: &Parameters| Parameters {
        b1: 1e5,
        b2: 0.0,
        b3: 0.0,
        ..p.clone()
    };
    let som_lin = linear(&som);
    let vs_lin = linear(&vs);
    let d_som_lin = bifurcation_diagram(&som_lin, DEFAULT_LOAD, range, &options)?;
    let d_vs_lin = bifurcation_diagram(&vs_lin, DEFAULT_LOAD, range, &options)?;
    d_som_lin.require_branches()?;
    let panels = diagram_panels(
        &[
            ("Somieski, nonlinear structure", &d_som),
            ("Somieski, linear structure k = 1e5 ψ", &d_som_lin),
            ("von Schlippe, linear structure", &d_vs_lin),
        ],
        &[],
        ": linear vs nonlinear structure",
    );
    w.figure(
        "fig_linear_structure",
        "Linear structure k(ψ) = 1e5 ψ. Somieski still has a limit-cycle branch (its tyre loads saturate); von Schlippe with a linear structure is a linear system: its Hopf point is degenerate (first Lyapunov coefficient 0) and no cycle of finite amplitude exists, only the marked onset.",
        None,
        &panels,
        430,
    )?;
    let h_som_lin = onset_of(&som_lin)?;
    let h_vs_lin = onset_of(&vs_lin)?;
    let som_lin_30 = cycle_at_speed(&som_lin, DEFAULT_LOAD, 30.0, &options)?;
    claims.push(Claim {
        claim: "With a linear structure a bifurcation diagram exists only for Somieski".into(),
        paper: "only Somieski".into(),
        ours: format!(
            "Somieski: Hopf at {:.3} m/s ({}), cycle {:.2}° at 30 m/s; von Schlippe: onset at {:.3} m/s but {} (ℓ₁ = {:.1e}), no branch",
            h_som_lin.speed,
            h_som_lin.criticality.as_str(),
            deg(som_lin_30.amplitude_psi),
            h_vs_lin.speed,
            h_vs_lin.criticality.as_str(),
            h_vs_lin.first_lyapunov
        ),
        explanation: "Agrees: with linear loads and linear structure the von Schlippe gear is a linear delay equation; above the onset its oscillation grows without bound instead of saturating.".into(),
    });

    // Figure 8: σ.
    stage("influence of sigma (figure 8)");
    let c_som = onset_curve(&som, DEFAULT_LOAD, "sigma", (0.15, 0.45), DEFAULT_SCAN, 100)?;
    let c_vs = onset_curve(&vs, DEFAULT_LOAD, "sigma", (0.15, 0.45), DEFAULT_SCAN, 100)?;
    w.csv("onset_sigma_somieski.csv", &onset_csv(&c_som))?;
    w.csv("onset_sigma_von_schlippe.csv", &onset_csv(&c_vs))?;
    w.figure(
        "fig8_onset_sigma",
        "Figure 8, as a continuous curve: onset speed against the relaxation length σ by continuation of the Hopf condition, both models (circles: independent solves). Somieski's onset rises with σ, von Schlippe's falls, and leaves the range (unstable at every speed ≥ 1 m/s) beyond the marked end.",
        None,
        &[onset_panel(&[("Somieski", &c_som), ("von Schlippe", &c_vs)], "Shimmy onset speed against relaxation length σ")],
        560,
    )?;
    let sigmas = [0.2, 0.3, 0.4];
    let mut sigma_text = Vec::new();
    for (tyre, base) in [("somieski", &som), ("von_schlippe", &vs)] {
        let diagrams: Vec<(String, Diagram)> = sigmas
            .iter()
            .filter_map(|&s| {
                let p = Parameters {
                    sigma: s,
                    ..base.clone()
                };
                let d = bifurcation_diagram(&p, DEFAULT_LOAD, (1.0, 40.0), &options).ok()?;
                (!d.branches.is_empty()).then(|| (format!("σ = {s} m"), d))
            })
            .collect();
        let items: Vec<(&str, &Diagram)> = diagrams.iter().map(|(n, d)| (n.as_str(), d)).collect();
        if items.is_empty() {
            continue;
        }
        let name = if tyre == "somieski" {
            "Somieski"
        } else {
            "von Schlippe"
        };
        let panels = diagram_panels(&items, &[], &format!(" ({name}), σ varied"));
        w.figure(
            &format!("fig8_bifurcation_sigma_{tyre}"),
            &format!("Figure 8 reproduced for the {name} tyre: bifurcation diagrams for several σ (σ values without an onset between 1 and 40 m/s are left out)."),
            None,
            &panels,
            430,
        )?;
        for (n, d) in &diagrams {
            sigma_text.push(format!("{name} {n}: {:.2} m/s", d.hopf[0].speed));
        }
    }
    let ends = |c: &OnsetCurve| {
        let pts = &c.curves[0];
        (pts[0], pts[pts.len() - 1])
    };
    let (s0, s1) = ends(&c_som);
    let (v0, v1) = ends(&c_vs);
    claims.push(Claim {
        claim: "σ varied: onset moves to higher speed with larger σ for Somieski, the opposite for von Schlippe (Fig 8)".into(),
        paper: "Somieski rises, von Schlippe falls".into(),
        ours: format!(
            "Somieski: {:.2} m/s at σ = {:.2} m to {:.2} m/s at σ = {:.2} m; von Schlippe: {:.2} m/s at σ = {:.2} m to {:.2} m/s at σ = {:.3} m. {}",
            s0.speed, s0.param, s1.speed, s1.param, v0.speed, v0.param, v1.speed, v1.param,
            sigma_text.join("; ")
        ),
        explanation: format!(
            "Agrees in direction. Continuation also shows what the paper's three values cannot: {}",
            c_vs.notes.join("; ")
        ),
    });

    // Figure 9: c_vs.
    stage("influence of c_vs (figure 9)");
    let c_cvs = onset_curve(&vs, DEFAULT_LOAD, "cvs", (5e5, 2e6), DEFAULT_SCAN, 100)?;
    w.csv("onset_cvs_von_schlippe.csv", &onset_csv(&c_cvs))?;
    w.figure(
        "fig9_onset_cvs",
        "Figure 9, as a continuous curve: von Schlippe onset speed against the string stiffness c_vs, with the paper's tyre pressure P = c_vs/0.9 on the top axis.",
        None,
        &[onset_panel(&[("", &c_cvs)], "Shimmy onset speed against c_vs (von Schlippe tyre)")],
        560,
    )?;
    let cvs_values = [1.0e6, 1.2411e6, 1.45e6];
    let diagrams: Vec<(String, Diagram)> = cvs_values
        .iter()
        .filter_map(|&c| {
            let p = Parameters {
                cvs: c,
                ..vs.clone()
            };
            let d = bifurcation_diagram(&p, DEFAULT_LOAD, (1.0, 40.0), &options).ok()?;
            (!d.branches.is_empty()).then(|| {
                (
                    format!("c_vs = {:.4} MN/m² (P = {:.2} MPa)", c / 1e6, c / 0.9e6),
                    d,
                )
            })
        })
        .collect();
    let items: Vec<(&str, &Diagram)> = diagrams.iter().map(|(n, d)| (n.as_str(), d)).collect();
    if !items.is_empty() {
        let panels = diagram_panels(&items, &[], " (von Schlippe), c_vs varied");
        w.figure(
            "fig9_bifurcation_cvs",
            "Figure 9 reproduced: von Schlippe bifurcation diagrams for three tyre pressures (c_vs = 0.9 P).",
            None,
            &panels,
            430,
        )?;
    }
    let cvs_text: Vec<String> = diagrams
        .iter()
        .map(|(n, d)| format!("{n}: {:.2} m/s", d.hopf[0].speed))
        .collect();
    claims.push(Claim {
        claim: "c_vs varied for three tyre pressures (c_vs = 0.9 P) shifts the von Schlippe onset (Fig 9)".into(),
        paper: "onset shifts with c_vs".into(),
        ours: cvs_text.join("; "),
        explanation: format!(
            "Agrees: a stiffer (higher-pressure) tyre lowers the onset speed. {}",
            c_cvs.notes.join("; ")
        ),
    });

    // Sweep hysteresis.
    let near = |pts: &[SweepPoint], v: f64| {
        pts.iter()
            .min_by(|a, b| (a.speed - v).abs().total_cmp(&(b.speed - v).abs()))
            .map_or(f64::NAN, |p| deg(p.amplitude_psi))
    };
    claims.push(Claim {
        claim: "Amplitude-vs-speed diagrams from time simulations (the paper's method)".into(),
        paper: "diagrams built from time signals".into(),
        ours: format!(
            "sweeps (3 s per speed): Somieski at 20 m/s up {:.3}°, down {:.3}°; at 30 m/s up {:.3}°, down {:.3}°, continuation {:.3}°",
            near(&up_s, 20.0), near(&down_s, 20.0), near(&up_s, 30.0), near(&down_s, 30.0), deg(lco30_som.amplitude_psi)
        ),
        explanation: "Away from onset sweep and continuation agree to the sweep's resolution; both Hopf points are supercritical, so there is no true hysteresis. Near onset the up- and down-sweeps differ only because 3 s is not long enough to grow from, or decay to, the equilibrium there (the same finite-time effect as above).".into(),
    });

    stage("hysteresis with a softening spring");
    // Beyond the paper: a softening spring makes the Hopf point subcritical, and the
    // sweeps then show the hysteresis that continuation explains.
    let soft = Parameters {
        b3: -2e5,
        ..som.clone()
    };
    let d_soft = bifurcation_diagram(&soft, DEFAULT_LOAD, (10.0, 30.0), &options)?;
    d_soft.require_branches()?;
    let speeds = speed_grid(10.0, 30.0, 0.5)?;
    let (up_h, down_h) = sweep(&soft, DEFAULT_LOAD, &speeds, &settings, &tick)?;
    w.csv("bifurcation_somieski_softening.csv", &diagram_csv(&d_soft))?;
    let panels = diagram_panels(
        &[("", &d_soft)],
        &[("", &up_h, &down_h)],
        " (Somieski, softening spring b₃ = −2e5)",
    );
    w.figure(
        "fig_hysteresis_softening",
        "Not in the paper: with a softening spring (b₃ = −2e5 N·m/rad³) the Somieski Hopf point is subcritical. Unstable cycles (dashed) run back from the Hopf point to a fold, where they meet the stable large cycles. The up-sweep stays at zero until the Hopf speed, the down-sweep stays on the large cycles down to the fold: hysteresis, exactly between the two speeds continuation computes.",
        None,
        &panels,
        430,
    )?;
    let fold = d_soft.branches[0]
        .points
        .iter()
        .find(|p| p.event == Some(super::branch::Event::Fold))
        .map(|p| p.speed);
    let h_soft = onset_of(&soft)?;
    let jump_up = up_h
        .iter()
        .find(|p| p.amplitude_psi > 0.05)
        .map(|p| p.speed);
    let drop_down = down_h
        .iter()
        .rev()
        .find(|p| p.amplitude_psi < 0.05)
        .map(|p| p.speed);
    claims.push(Claim {
        claim: "Hysteresis (beyond the paper): softening spring b₃ = −2e5".into(),
        paper: "not studied".into(),
        ours: format!(
            "Hopf point {:.3} m/s ({}), fold of cycles at {}; sweeps: up-sweep jumps to the large cycle at {}, down-sweep falls to the equilibrium at {}",
            h_soft.speed,
            h_soft.criticality.as_str(),
            fmt_opt(fold),
            fmt_opt(jump_up),
            fmt_opt(drop_down)
        ),
        explanation: "The sweeps' jump speeds bracket the interval [fold, Hopf] that continuation computes; in between, the straight-running gear and a large shimmy cycle are both stable, and which one a simulation shows depends on its history.".into(),
    });

    stage("writing report.md and report.html");
    let md = markdown(&w.figures, &claims);
    let md_path = dir.join("report.md");
    std::fs::write(&md_path, &md).map_err(io(&md_path))?;
    let html = html_page(&w.figures, &claims);
    let html_path = dir.join("report.html");
    std::fs::write(&html_path, html).map_err(io(&html_path))?;
    Ok(Report {
        dir: dir.to_path_buf(),
        figures: w.figures,
        claims,
    })
}

fn markdown(figures: &[(String, String)], claims: &[Claim]) -> String {
    let mut s = String::from(
        "# NoseGearShimmy: the paper reproduced\n\nGenerated by `shimmy report`. Exact onset speeds come from the linearisation, limit cycles from numerical continuation with Floquet stability, and the paper's own method (long time simulations) is run alongside. See `docs/analysis.md` for the methods.\n\n## The paper's claims and our numbers\n\n| claim | paper | this project | explanation |\n|---|---|---|---|\n",
    );
    let cell = |t: &str| t.replace('|', "\\|").replace('\n', " ");
    for c in claims {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            cell(&c.claim),
            cell(&c.paper),
            cell(&c.ours),
            cell(&c.explanation)
        );
    }
    s.push_str("\n## Figures\n\n");
    for (file, caption) in figures {
        let _ = writeln!(s, "![{}]({file})\n\n*{caption}*\n", cell(caption));
    }
    s
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn html_page(figures: &[(String, String)], claims: &[Claim]) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>NoseGearShimmy: the paper reproduced</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}table{border-collapse:collapse}td,th{border:1px solid #aaa;padding:6px;vertical-align:top}th{background:#eee}img{max-width:100%;border:1px solid #ddd}figure{margin:2em 0}</style></head><body>\n<h1>NoseGearShimmy: the paper reproduced</h1>\n<p>Generated by <code>shimmy report</code>. Exact onset speeds come from the linearisation, limit cycles from numerical continuation with Floquet stability, and the paper's own method (long time simulations) is run alongside.</p>\n<h2>The paper's claims and our numbers</h2>\n<table><tr><th>claim</th><th>paper</th><th>this project</th><th>explanation</th></tr>\n",
    );
    for c in claims {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&c.claim),
            escape(&c.paper),
            escape(&c.ours),
            escape(&c.explanation)
        );
    }
    s.push_str("</table>\n<h2>Figures</h2>\n");
    for (file, caption) in figures {
        let _ = writeln!(
            s,
            "<figure><img src=\"{file}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
            escape(caption),
            escape(caption)
        );
    }
    s.push_str("</body></html>\n");
    s
}
