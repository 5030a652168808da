//! The exact onset speed checked against derivations that share no code with
//! `onset.rs`: the Routh–Hurwitz condition of Somieski's cubic characteristic
//! polynomial in closed form, an independent spectral (collocation) discretisation of
//! the von Schlippe delay equation, and the growth and decay of long simulations.

use nalgebra::DMatrix;
use shimmy_core::model::Inputs;
use shimmy_core::onset::{self, Criticality};
use shimmy_core::params::{Kinematics, Parameters, TyreKind};
use shimmy_core::Simulation;

const LOAD: f64 = 9000.0;

#[path = "support/routh_hurwitz.rs"]
mod routh_hurwitz;
use routh_hurwitz::routh_hurwitz_hopf;

#[test]
fn somieski_onset_matches_the_routh_hurwitz_closed_form() {
    let cases: Vec<(&str, Vec<(&str, f64)>)> = vec![
        ("defaults", vec![]),
        (
            "linear structure",
            vec![("b1", 1e5), ("b2", 0.0), ("b3", 0.0)],
        ),
        ("sigma 0.25", vec![("sigma", 0.25)]),
        ("caster 0.15 (e != a)", vec![("e", 0.15)]),
        ("heavier damping", vec![("c", 40.0), ("kappa", 0.3)]),
    ];
    for (name, sets) in cases {
        let mut p = Parameters::default();
        for (k, v) in sets {
            p.set(k, v).unwrap();
        }
        let (v_expected, w_expected) = routh_hurwitz_hopf(&p, LOAD);
        let found = onset::onset(&p, LOAD, (1.0, 150.0))
            .unwrap()
            .expect("an onset");
        assert!(
            (found.speed - v_expected).abs() < 1e-6,
            "{name}: onset {} vs Routh-Hurwitz {v_expected}",
            found.speed
        );
        assert!(
            (found.omega - w_expected).abs() < 1e-6 * w_expected,
            "{name}: omega"
        );
    }
}

/// Spectral collocation of ẋ = A₀x + A₁x(t − τ) on Chebyshev points of [−τ, 0]: the
/// eigenvalues of the discretised generator approximate the rightmost roots.
fn collocation_unstable_count(lin: &onset::Linearisation, nodes: usize) -> usize {
    let n = nodes;
    // Chebyshev differentiation matrix on x_j = cos(jπ/n), scaled to [−τ, 0].
    let x: Vec<f64> = (0..=n)
        .map(|j| (std::f64::consts::PI * j as f64 / n as f64).cos())
        .collect();
    let c = |j: usize| {
        (if j == 0 || j == n { 2.0 } else { 1.0 }) * if j.is_multiple_of(2) { 1.0 } else { -1.0 }
    };
    let mut d = DMatrix::<f64>::zeros(n + 1, n + 1);
    for i in 0..=n {
        for j in 0..=n {
            if i != j {
                d[(i, j)] = c(i) / c(j) / (x[i] - x[j]);
            }
        }
    }
    for i in 0..=n {
        let s: f64 = (0..=n).filter(|&j| j != i).map(|j| d[(i, j)]).sum();
        d[(i, i)] = -s;
    }
    let scale = 2.0 / lin.delay;
    let m = 3 * (n + 1);
    let mut a = DMatrix::<f64>::zeros(m, m);
    for r in 0..3 {
        for cidx in 0..3 {
            a[(r, cidx)] = lin.a0[r][cidx];
            a[(r, 3 * n + cidx)] += lin.a1[r][cidx];
        }
    }
    for i in 1..=n {
        for j in 0..=n {
            for k in 0..3 {
                a[(3 * i + k, 3 * j + k)] = scale * d[(i, j)];
            }
        }
    }
    a.complex_eigenvalues()
        .iter()
        .filter(|l| l.re > 1e-9)
        .count()
}

#[test]
fn von_schlippe_root_count_agrees_with_an_independent_collocation() {
    for (e, kin) in [(0.1, 1), (0.05, 1), (0.2, 1), (0.1, 2)] {
        let mut p = Parameters {
            tyre: TyreKind::VON_SCHLIPPE,
            ..Parameters::default()
        };
        p.set("e", e).unwrap();
        p.set("vonSchlippeKinematics", kin as f64).unwrap();
        for v in [3.0, 6.0, 10.0, 15.0, 19.0, 20.0, 30.0, 45.0, 50.0, 80.0] {
            let lin = onset::linearise(&p, v, LOAD).unwrap();
            let nodes = (12.0 + 0.6 * 400.0 * lin.delay).min(90.0) as usize;
            let expected = collocation_unstable_count(&lin, nodes);
            let counted = onset::count_unstable(&lin).unstable;
            assert_eq!(counted, expected, "e = {e}, kinematics {kin}, V = {v}");
        }
    }
}

/// Growth rate of ψ from a simulation: log-slope of successive peak magnitudes.
fn simulated_growth_rate(p: &Parameters, speed: f64, t_from: f64, t_to: f64) -> f64 {
    let mut p = p.clone();
    p.psi0 = 1e-4;
    let mut sim = Simulation::new(p, Inputs::constant(speed, LOAD), 0.0).unwrap();
    let dt = 1e-4;
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    let mut prev = (0.0, 0.0);
    let mut prev2 = (0.0, 0.0);
    let n = (t_to / dt).round() as usize;
    for k in 1..=n {
        let t = k as f64 * dt;
        sim.advance_to(t).unwrap();
        let psi = sim.outputs().psi.abs();
        if t > t_from && prev.1 > prev2.1 && prev.1 >= psi {
            peaks.push(prev);
        }
        prev2 = prev;
        prev = (t, psi);
    }
    assert!(peaks.len() > 4, "too few peaks");
    let (t0, a0) = peaks[0];
    let (t1, a1) = *peaks.last().unwrap();
    (a1 / a0).ln() / (t1 - t0)
}

#[test]
fn von_schlippe_onset_separates_decay_from_growth_in_long_simulations() {
    for kin in [Kinematics::AsPublished, Kinematics::Consistent] {
        let p = Parameters {
            tyre: TyreKind::VON_SCHLIPPE,
            kinematics: kin,
            ..Parameters::default()
        };
        let hopf = onset::onset(&p, LOAD, (1.0, 150.0))
            .unwrap()
            .expect("an onset");
        for factor in [0.98, 1.02] {
            let v = hopf.speed * factor;
            let rate = simulated_growth_rate(&p, v, 1.0, 4.0);
            // The linear prediction, from the critical root followed off the axis.
            let root = onset::follow_root(
                &p,
                LOAD,
                hopf.speed,
                nalgebra::Complex::new(0.0, hopf.omega),
                v,
            )
            .unwrap();
            assert_eq!(
                rate > 0.0,
                factor > 1.0,
                "{kin:?} at V = {v}: simulated rate {rate}"
            );
            assert!(
                (rate - root.re).abs() < 0.03 * root.re.abs() + 0.02,
                "{kin:?} at V = {v}: simulated {rate} vs root {}",
                root.re
            );
        }
    }
}

#[test]
fn somieski_decay_rate_matches_the_jacobian_eigenvalues() {
    let p = Parameters::default();
    for v in [15.0, 18.0, 19.5] {
        let lin = onset::linearise(&p, v, LOAD).unwrap();
        let expected = lin
            .jacobian_eigenvalues()
            .iter()
            .filter(|l| l.im.abs() > 1.0)
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max);
        let rate = simulated_growth_rate(&p, v, 0.5, 2.5);
        assert!(
            (rate - expected).abs() < 0.02 * expected.abs() + 0.02,
            "V = {v}: {rate} vs {expected}"
        );
    }
}

#[test]
fn criticality_is_reported_and_linear_von_schlippe_is_degenerate() {
    let p = Parameters {
        tyre: TyreKind::VON_SCHLIPPE,
        ..Parameters::default()
    };
    let h = onset::onset(&p, LOAD, (1.0, 150.0)).unwrap().unwrap();
    assert_eq!(h.criticality, Criticality::Supercritical);
    let mut lin = p.clone();
    lin.set("b2", 0.0).unwrap();
    lin.set("b3", 0.0).unwrap();
    lin.set("b1", 1e5).unwrap();
    let h = onset::onset(&lin, LOAD, (1.0, 150.0)).unwrap().unwrap();
    assert_eq!(h.criticality, Criticality::Degenerate);
}

#[test]
fn every_crossing_is_found_where_stability_is_lost_and_regained() {
    // Caster 0.05 m: the von Schlippe gear is unstable between two speeds, stable
    // again, then unstable at high speed. Compare with a brute-force scan of the
    // independent collocation count.
    let mut p = Parameters {
        tyre: TyreKind::VON_SCHLIPPE,
        ..Parameters::default()
    };
    p.set("e", 0.05).unwrap();
    let points = onset::hopf_points(&p, LOAD, (5.0, 60.0)).unwrap();
    let mut changes = Vec::new();
    let mut prev = None;
    let mut v = 5.0;
    while v <= 60.0 {
        let lin = onset::linearise(&p, v, LOAD).unwrap();
        let count = collocation_unstable_count(&lin, 40);
        if let Some(c) = prev {
            if c != count {
                changes.push(v);
            }
        }
        prev = Some(count);
        v += 0.25;
    }
    assert_eq!(points.len(), changes.len(), "{points:?} vs {changes:?}");
    for (h, v) in points.iter().zip(&changes) {
        assert!(
            h.speed <= *v && h.speed > v - 0.25 - 1e-9,
            "{} vs bracket ending {v}",
            h.speed
        );
    }
}
