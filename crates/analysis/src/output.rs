//! CSV and plots of bifurcation diagrams and sweeps (shared by the CLI and the report).

use super::branch::{Diagram, Event};
use super::plot::{LegendAt, LineStyle, Panel};
use super::sweep::SweepPoint;

/// CSV header (INTERFACE.md columns, then `event` and the largest nontrivial Floquet
/// multiplier modulus).
pub const CSV_HEADER: &str =
    "speed,amplitude_psi,amplitude_y,period,stable,branch,event,max_multiplier";

/// The diagram as CSV: the equilibrium (amplitude 0, period NaN) at its segment ends,
/// then every cycle branch point (branch `cycle-1`, `cycle-2`, ...).
pub fn diagram_csv(d: &Diagram) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for s in &d.equilibrium {
        for v in [s.from, s.to] {
            out.push_str(&format!("{v},0,0,nan,{},equilibrium,,\n", s.stable));
        }
    }
    for (i, b) in d.branches.iter().enumerate() {
        for p in &b.points {
            out.push_str(&format!(
                "{},{:e},{:e},{},{},cycle-{},{},{}\n",
                p.speed,
                p.amplitude_psi,
                p.amplitude_y,
                p.period,
                p.stable,
                i + 1,
                p.event.map_or("", Event::as_str),
                p.max_multiplier()
            ));
        }
    }
    out
}

/// Sweep points as CSV rows in the same columns (stable = true: a simulation settles
/// only onto stable states).
pub fn sweep_csv(up: &[SweepPoint], down: &[SweepPoint]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for p in up.iter().chain(down) {
        out.push_str(&format!(
            "{},{:e},{:e},{},true,{},,\n",
            p.speed,
            p.amplitude_psi,
            p.amplitude_y,
            p.period,
            p.direction.as_str()
        ));
    }
    out
}

/// Runs of consecutive points with equal stability, sharing their end points.
fn runs(points: &[(f64, f64, bool)]) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for &(x, y, s) in points {
        match out.last_mut() {
            Some((st, v)) if *st == s => v.push((x, y)),
            Some((_, v)) => {
                let last = *v.last().unwrap_or(&(x, y));
                out.push((s, vec![last, (x, y)]));
            }
            None => out.push((s, vec![(x, y)])),
        }
    }
    out
}

/// Two panels (ψ amplitude in degrees, y₁ amplitude in mm against speed) for one or more
/// diagrams, with optional sweep results overlaid. `label` names each diagram (empty for
/// a single one).
pub fn diagram_panels(
    items: &[(&str, &Diagram)],
    sweeps: &[(&str, &[SweepPoint], &[SweepPoint])],
    title_suffix: &str,
) -> Vec<Panel> {
    let mut psi = Panel::new(
        &format!("Limit-cycle amplitude of the yaw angle ψ{title_suffix}"),
        "forward speed V (m/s)",
        "ψ amplitude, half peak-to-peak (deg)",
    );
    let mut y = Panel::new(
        &format!("Limit-cycle amplitude of the tyre deflection y₁{title_suffix}"),
        "forward speed V (m/s)",
        "y₁ amplitude, half peak-to-peak (mm)",
    );
    psi.legend = LegendAt::UpperLeft;
    y.legend = LegendAt::UpperLeft;
    psi.legend_above_data = true;
    y.legend_above_data = true;
    for (k, (name, d)) in items.iter().enumerate() {
        let color = if items.len() == 1 { 0 } else { k };
        let prefix = if name.is_empty() {
            String::new()
        } else {
            format!("{name}: ")
        };
        for (panel, scale, pick) in [
            (&mut psi, 180.0 / std::f64::consts::PI, 0usize),
            (&mut y, 1000.0, 1usize),
        ] {
            if k == 0 {
                let eq_prefix = if items.len() > 1 {
                    prefix.clone()
                } else {
                    String::new()
                };
                for s in &d.equilibrium {
                    let style = if s.stable {
                        LineStyle::Solid
                    } else {
                        LineStyle::Dashed
                    };
                    let label = if s.stable {
                        format!("{eq_prefix}stable equilibrium")
                    } else {
                        format!("{eq_prefix}unstable equilibrium")
                    };
                    panel.add(&label, vec![(s.from, 0.0), (s.to, 0.0)], style, 6);
                }
            }
            for b in &d.branches {
                let pts: Vec<(f64, f64, bool)> = b
                    .points
                    .iter()
                    .map(|p| {
                        let a = if pick == 0 {
                            p.amplitude_psi
                        } else {
                            p.amplitude_y
                        };
                        (p.speed, a * scale, p.stable)
                    })
                    .collect();
                for (stable, run) in runs(&pts) {
                    let (label, style) = if stable {
                        (format!("{prefix}stable limit cycle"), LineStyle::Solid)
                    } else {
                        (format!("{prefix}unstable limit cycle"), LineStyle::Dashed)
                    };
                    panel.add(&label, run, style, color);
                }
                let events: Vec<(f64, f64)> = b
                    .points
                    .iter()
                    .filter(|p| matches!(p.event, Some(e) if e != Event::Hopf))
                    .map(|p| {
                        let a = if pick == 0 {
                            p.amplitude_psi
                        } else {
                            p.amplitude_y
                        };
                        (p.speed, a * scale)
                    })
                    .collect();
                if !events.is_empty() {
                    panel.add(
                        &format!("{prefix}fold / bifurcation of cycles"),
                        events,
                        LineStyle::Markers,
                        3,
                    );
                }
            }
            let hopf: Vec<(f64, f64)> = d.hopf.iter().map(|h| (h.speed, 0.0)).collect();
            if !hopf.is_empty() {
                let speeds: Vec<String> =
                    d.hopf.iter().map(|h| format!("{:.2}", h.speed)).collect();
                let degenerate = d
                    .hopf
                    .iter()
                    .all(|h| h.criticality == shimmy_core::onset::Criticality::Degenerate);
                let what = if degenerate {
                    " (degenerate: no limit cycle)"
                } else {
                    ""
                };
                panel.add(
                    &format!("{prefix}Hopf point, V = {} m/s{what}", speeds.join(", ")),
                    hopf,
                    LineStyle::Markers,
                    if items.len() == 1 { 1 } else { color },
                );
            }
        }
    }
    for (k, (name, up, down)) in sweeps.iter().enumerate() {
        let prefix = if name.is_empty() {
            String::new()
        } else {
            format!("{name}: ")
        };
        for (panel, scale, pick) in [
            (&mut psi, 180.0 / std::f64::consts::PI, 0usize),
            (&mut y, 1000.0, 1usize),
        ] {
            let get = |p: &SweepPoint| {
                let a = if pick == 0 {
                    p.amplitude_psi
                } else {
                    p.amplitude_y
                };
                (p.speed, a * scale)
            };
            panel.add(
                &format!("{prefix}simulation sweep up"),
                up.iter().map(get).collect(),
                LineStyle::OpenMarkers,
                2 + 2 * k,
            );
            panel.add(
                &format!("{prefix}simulation sweep down"),
                down.iter().map(get).collect(),
                LineStyle::Dots,
                4 + 2 * k,
            );
        }
    }
    vec![psi, y]
}

/// Onset curve CSV: `param,speed,omega,curve` then the independent scan solves as
/// `scan` rows.
pub fn onset_csv(c: &super::onset_curve::OnsetCurve) -> String {
    let mut out = format!("{},speed,omega,curve\n", c.param);
    for (i, curve) in c.curves.iter().enumerate() {
        for p in curve {
            out.push_str(&format!("{},{},{},{}\n", p.param, p.speed, p.omega, i + 1));
        }
    }
    for s in &c.scan {
        if let Some((v, w)) = s.onset {
            out.push_str(&format!("{},{},{},scan\n", s.param, v, w));
        }
    }
    out
}

/// The top axis for c_vs: the paper's tyre pressure P = c_vs / 0.9 (shown in MPa).
pub fn pressure_axis(param: &str) -> Option<super::plot::TopAxis> {
    (param == "cvs").then(|| super::plot::TopAxis {
        label: "tyre pressure P = c_vs / 0.9 (MPa)".into(),
        scale: 1.0 / 0.9e6,
        offset: 0.0,
    })
}

/// Axis label of a parameter: name and unit.
pub fn param_label(name: &str) -> String {
    match shimmy_core::params::find_param(name) {
        Some(s) if !s.unit.is_empty() => format!("{name} ({})", s.unit),
        _ => name.to_string(),
    }
}

/// One panel with the onset curves of several (label, curve) items.
pub fn onset_panel(items: &[(&str, &super::onset_curve::OnsetCurve)], title: &str) -> Panel {
    let param = items.first().map_or("", |c| c.1.param.as_str());
    let mut panel = Panel::new(title, &param_label(param), "shimmy onset speed V (m/s)");
    panel.top_axis = pressure_axis(param);
    panel.legend = LegendAt::UpperRight;
    panel.legend_above_data = true;
    for (k, (name, c)) in items.iter().enumerate() {
        let prefix = if name.is_empty() {
            String::new()
        } else {
            format!("{name}: ")
        };
        for curve in &c.curves {
            panel.add(
                &format!("{prefix}Hopf curve det Δ(iω) = 0, by continuation"),
                curve.iter().map(|p| (p.param, p.speed)).collect(),
                LineStyle::Solid,
                k,
            );
        }
        panel.add(
            &format!("{prefix}onset (lowest loss of stability), independent solves"),
            c.scan
                .iter()
                .filter_map(|s| s.onset.map(|(v, _)| (s.param, v)))
                .collect(),
            LineStyle::OpenMarkers,
            k + 4,
        );
    }
    panel
}
