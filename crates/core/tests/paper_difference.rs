//! Why the paper's onset speeds (17.8 and 19.6 m/s) differ from the exact Hopf speeds
//! (18.643 and 19.447 m/s): the paper read onset off time simulations. This test
//! replays that procedure with the accurate integrator and with a separately written
//! low-order fixed-step integrator, and checks that it reproduces the paper's numbers.
//!
//! Reading rule (the simplest reading of an amplitude-vs-speed diagram built from
//! time signals): the onset is the lowest speed at which the largest |ψ| in the last
//! 20 % of a run of length T is at least the largest |ψ| in its first 20 %.
//! Run with `--nocapture` to see the figures.

use shimmy_core::model::Inputs;
use shimmy_core::onset;
use shimmy_core::params::{Parameters, TyreKind};
use shimmy_core::Simulation;
use std::collections::VecDeque;
use std::f64::consts::PI;

const LOAD: f64 = 9000.0;

/// Largest |ψ| in the first and last fifth of a record.
fn window_ratio(psi: impl Iterator<Item = (f64, f64)>, t_end: f64) -> f64 {
    let (mut early, mut late) = (0.0_f64, 0.0_f64);
    for (t, v) in psi {
        if t <= 0.2 * t_end {
            early = early.max(v.abs());
        }
        if t >= 0.8 * t_end {
            late = late.max(v.abs());
        }
    }
    late / early
}

/// The accurate integrator, 1 ms samples.
fn accurate_ratio(p: &Parameters, v: f64, t_end: f64) -> f64 {
    let mut sim = Simulation::new(p.clone(), Inputs::constant(v, LOAD), 0.0).unwrap();
    let n = (t_end / 1e-3).round() as usize;
    let samples: Vec<(f64, f64)> = (1..=n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            sim.advance_to(t).unwrap();
            (t, sim.outputs().psi)
        })
        .collect();
    window_ratio(samples.into_iter(), t_end)
}

/// Heun's method (2nd order) with a fixed step, the equations written out again here,
/// the von Schlippe delay as a time delay read by linear interpolation.
fn heun_ratio(p: &Parameters, v: f64, t_end: f64, dt: f64) -> f64 {
    let tau = 2.0 * p.a / v;
    let q = p.kinematics.sign();
    let front = |x: &[f64; 3]| x[2] + q * (p.e - p.a) * x[0];
    let mut history: VecDeque<(f64, f64)> = VecDeque::new();
    let mut x = [p.psi0, p.psi_dot0, p.y0];
    let initial_front = front(&x);
    let delayed = |history: &VecDeque<(f64, f64)>, t: f64| -> f64 {
        let target = t - tau;
        if target <= 0.0 || history.is_empty() {
            return initial_front;
        }
        for w in history.iter().collect::<Vec<_>>().windows(2) {
            let ((t0, y0), (t1, y1)) = (*w[0], *w[1]);
            if target >= t0 && target <= t1 {
                return y0 + (y1 - y0) * (target - t0) / (t1 - t0);
            }
        }
        history.back().map_or(initial_front, |b| b.1)
    };
    let rhs = |x: &[f64; 3], rear_front: f64| -> [f64; 3] {
        let alpha = x[2] / p.sigma;
        let (fy, mz) = match p.tyre.cli_name() {
            "somieski" => {
                let fy = p.c_f_alpha * LOAD * alpha.clamp(-p.alpha_f, p.alpha_f);
                let mz = if alpha.abs() <= p.alpha_m {
                    p.c_m_alpha * LOAD * (p.alpha_m / PI) * (PI * alpha / p.alpha_m).sin()
                } else {
                    0.0
                };
                (fy, mz)
            }
            "von-schlippe" => {
                let y2 = rear_front - q * (p.e + p.a) * x[0];
                (
                    p.cvs * (p.a + p.sigma) * (x[2] + y2),
                    p.cvs * (p.a * p.a / 3.0 + p.sigma * (p.a + p.sigma)) * (x[2] - y2),
                )
            }
            other => panic!("no independent reference for the {other} tyre"),
        };
        let md = -(p.kappa / v) * p.a * p.a * p.c_f_alpha * LOAD * x[1];
        let k = ((p.b3 * x[0] + p.b2) * x[0] + p.b1) * x[0] + p.b0;
        [
            x[1],
            (-k - p.c * x[1] + mz - p.e * fy + md) / p.iz,
            v * x[0] + (p.e - p.a) * x[1] - v / p.sigma * x[2],
        ]
    };
    let n = (t_end / dt).round() as usize;
    let mut samples = Vec::with_capacity(n);
    history.push_back((0.0, initial_front));
    for k in 0..n {
        let t = k as f64 * dt;
        let k1 = rhs(&x, delayed(&history, t));
        let predictor = [x[0] + dt * k1[0], x[1] + dt * k1[1], x[2] + dt * k1[2]];
        let k2 = rhs(&predictor, delayed(&history, t + dt));
        for i in 0..3 {
            x[i] += 0.5 * dt * (k1[i] + k2[i]);
        }
        history.push_back((t + dt, front(&x)));
        while history.len() > 2 && history[1].0 < t + dt - tau - dt {
            history.pop_front();
        }
        samples.push((t + dt, x[0]));
    }
    window_ratio(samples.into_iter(), t_end)
}

/// Lowest speed in [lo, hi] where the ratio reaches 1 (bisection; the ratio grows with V).
fn reading(lo: f64, hi: f64, ratio: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b) = (lo, hi);
    assert!(
        ratio(a) < 1.0 && ratio(b) >= 1.0,
        "reading not bracketed in [{lo}, {hi}]"
    );
    while b - a > 1e-3 {
        let m = 0.5 * (a + b);
        if ratio(m) >= 1.0 {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b)
}

#[test]
fn finite_time_readings_reproduce_the_papers_onset_speeds() {
    let som = Parameters::default();
    let vs = Parameters {
        tyre: TyreKind::VON_SCHLIPPE,
        ..Parameters::default()
    };
    let hopf_som = onset::onset(&som, LOAD, (1.0, 150.0))
        .unwrap()
        .unwrap()
        .speed;
    let hopf_vs = onset::onset(&vs, LOAD, (1.0, 150.0))
        .unwrap()
        .unwrap()
        .speed;

    let som_accurate = reading(15.0, 22.0, |v| accurate_ratio(&som, v, 2.0));
    let som_heun = reading(15.0, 22.0, |v| heun_ratio(&som, v, 2.0, 1e-3));
    let vs_accurate_1s = reading(17.0, 22.0, |v| accurate_ratio(&vs, v, 1.0));
    let vs_accurate_5s = reading(17.0, 22.0, |v| accurate_ratio(&vs, v, 5.0));
    let vs_heun_1s = reading(17.0, 22.0, |v| heun_ratio(&vs, v, 1.0, 1e-3));
    println!("Somieski: exact Hopf {hopf_som:.3} m/s; 2-s reading, accurate integrator {som_accurate:.2}; 2-s reading, Heun 1 ms {som_heun:.2} (paper 17.8)");
    println!("von Schlippe: exact Hopf {hopf_vs:.3} m/s; 1-s reading, accurate {vs_accurate_1s:.2}; 5-s reading, accurate {vs_accurate_5s:.2}; 1-s reading, Heun 1 ms {vs_heun_1s:.2} (paper 19.6)");

    // An accurate integrator read this way stays close to the exact Hopf speed ...
    assert!((som_accurate - hopf_som).abs() < 0.15, "{som_accurate}");
    // ... while a 2nd-order fixed step of 1 ms adds numerical negative damping to the
    // 47 Hz mode and reads the Somieski onset about 0.9 m/s low, where the paper has it.
    assert!((som_heun - 17.8).abs() < 0.2, "{som_heun}");
    // The 21.6 Hz von Schlippe mode is barely touched by the same integrator; there a
    // short record read from a 1° start lands on the paper's 19.6 m/s, and a longer
    // record converges to the Hopf speed.
    assert!((vs_accurate_1s - 19.6).abs() < 0.1, "{vs_accurate_1s}");
    assert!((vs_heun_1s - 19.6).abs() < 0.15, "{vs_heun_1s}");
    assert!((vs_accurate_5s - hopf_vs).abs() < (vs_accurate_1s - hopf_vs).abs());
}
