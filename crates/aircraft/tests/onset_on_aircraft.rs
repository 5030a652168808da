//! The gear's onset on the aircraft: the generic path (automatic differentiation of the
//! coupled equations, root counting, Newton) against an independently assembled matrix
//! of the linearised coupled system (entry by entry from docs/model.md and
//! docs/aircraft.md) whose eigenvalues are found numerically.

use nalgebra::DMatrix;
use shimmy_aircraft::on_aircraft::hopf_points_on_aircraft;
use shimmy_aircraft::AircraftParams;
use shimmy_core::onset;
use shimmy_core::params::Parameters;

/// The coupled linear system in the tyres' linear range, states ψ, ψ̇, y₁, v, r, y_L, y_R.
fn hand_matrix(p: &Parameters, a: &AircraftParams, v: f64) -> DMatrix<f64> {
    let fz = a.nose_load();
    let cd = p.kappa * p.a * p.a * p.c_f_alpha * fz / v.max(p.v_min);
    let dms = (p.c_m_alpha - p.e * p.c_f_alpha) * fz / p.sigma;
    let dfy = p.c_f_alpha * fz / p.sigma;
    let per = a.main_cornering * a.main_load() / a.main_relaxation;
    let (xn, xm, izz, m) = (
        a.nose_gear_position,
        a.main_gear_position,
        a.yaw_inertia,
        a.mass,
    );
    let relax = v.max(a.min_speed) / a.main_relaxation;
    // ṙ = (c ψ̇ + b1 ψ + x_n dfy y₁ + x_m per (y_L + y_R)) / I_zz
    let r_dot = [
        p.b1 / izz,
        p.c / izz,
        xn * dfy / izz,
        0.0,
        0.0,
        xm * per / izz,
        xm * per / izz,
    ];
    // I_z (ψ̈ + ṙ) = −b1 ψ − c ψ̇ − cd (ψ̇ + r) + dms y₁
    let gear = [
        -p.b1 / p.iz,
        -(p.c + cd) / p.iz,
        dms / p.iz,
        0.0,
        -cd / p.iz,
        0.0,
        0.0,
    ];
    let psi_ddot: Vec<f64> = (0..7).map(|j| gear[j] - r_dot[j]).collect();
    #[rustfmt::skip]
    let rows = [
        vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        psi_ddot,
        // ẏ₁ = V ψ − (v + x_n r) + (e − a)(ψ̇ + r) − (V/σ) y₁
        vec![v, p.e - p.a, -v / p.sigma, -1.0, -xn + (p.e - p.a), 0.0, 0.0],
        // v̇ = (dfy y₁ + per (y_L + y_R))/m − V r
        vec![0.0, 0.0, dfy / m, 0.0, -v, per / m, per / m],
        r_dot.to_vec(),
        // ẏ_i = −(v + x_m r) − (V/σ_m) y_i
        vec![0.0, 0.0, 0.0, -1.0, -xm, -relax, 0.0],
        vec![0.0, 0.0, 0.0, -1.0, -xm, 0.0, -relax],
    ];
    DMatrix::from_fn(7, 7, |i, j| rows[i][j])
}

/// The real part of the hand matrix's eigenvalue whose frequency is nearest `omega`.
fn growth(p: &Parameters, a: &AircraftParams, v: f64, omega: f64) -> f64 {
    let eigenvalues = hand_matrix(p, a, v).complex_eigenvalues();
    let nearest = eigenvalues.iter().min_by(|x, y| {
        (x.im.abs() - omega)
            .abs()
            .total_cmp(&(y.im.abs() - omega).abs())
    });
    nearest.map_or(f64::NAN, |l| l.re)
}

#[test]
fn the_onset_on_the_aircraft_is_the_hand_assembled_systems() {
    let (p, a) = (Parameters::default(), AircraftParams::default());
    let points = hopf_points_on_aircraft(&p, &a, (0.5, 100.0)).unwrap();
    assert!(!points.is_empty(), "no crossing between 0.5 and 100 m/s");
    for h in &points {
        eprintln!(
            "crossing V {} omega {} ell1 {}",
            h.speed, h.omega, h.first_lyapunov
        );
        for v in [h.speed * 0.99, h.speed, h.speed * 1.01] {
            let mut e: Vec<_> = hand_matrix(&p, &a, v)
                .complex_eigenvalues()
                .iter()
                .map(|l| (l.re, l.im))
                .collect();
            e.sort_by(|x, y| y.0.total_cmp(&x.0));
            eprintln!("  V {v}: {:?}", &e[..4]);
        }
        // Bisection on the sign of the largest real part of the hand matrix's eigenvalues.
        let (mut lo, mut hi) = (h.speed * 0.99, h.speed * 1.01);
        let g = |v: f64| growth(&p, &a, v, h.omega);
        assert!(
            g(lo) * g(hi) < 0.0,
            "the pair of frequency {} does not cross",
            h.omega
        );
        let rising = g(hi) > g(lo);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (g(mid) > 0.0) == rising {
                hi = mid
            } else {
                lo = mid
            }
        }
        let independent = 0.5 * (lo + hi);
        assert!(
            (h.speed - independent).abs() < 1e-9,
            "generic {} against hand {independent} m/s",
            h.speed
        );
        let omega = hand_matrix(&p, &a, independent)
            .complex_eigenvalues()
            .iter()
            .map(|l| l.im.abs())
            .filter(|w| (w - h.omega).abs() < 1e-3 * h.omega)
            .count();
        assert!(
            omega >= 1,
            "no eigenvalue of frequency {} at the crossing",
            h.omega
        );
    }
    let rigid = onset::hopf_points(&p, a.nose_load(), (0.5, 100.0)).unwrap();
    println!(
        "on the aircraft: {:?}\non a rigid mount at the same load: {:?}",
        points
            .iter()
            .map(|h| (h.speed, h.omega))
            .collect::<Vec<_>>(),
        rigid.iter().map(|h| (h.speed, h.omega)).collect::<Vec<_>>()
    );
}

#[test]
fn von_schlippe_on_the_aircraft_is_refused_by_name() {
    let p = Parameters {
        tyre: shimmy_core::params::TyreKind::VON_SCHLIPPE,
        ..Parameters::default()
    };
    let e = hopf_points_on_aircraft(&p, &AircraftParams::default(), (1.0, 50.0)).unwrap_err();
    assert!(e.to_string().contains("memoryless"), "{e}");
}

#[test]
fn the_linearisation_is_the_hand_assembled_matrix() {
    use shimmy_aircraft::on_aircraft::OnAircraft;
    use shimmy_core::hopf::{jacobians_by_ad, System};
    let (p, a) = (Parameters::default(), AircraftParams::default());
    let sys = OnAircraft::new(&p, &a).unwrap();
    for v in [5.0, 20.0, 44.0] {
        let x = sys.equilibrium(v).unwrap();
        let (ad, _) = jacobians_by_ad(&sys, v, &x);
        let hand = hand_matrix(&p, &a, v);
        for i in 0..7 {
            for j in 0..7 {
                let (x, y) = (ad[(i, j)], hand[(i, j)]);
                assert!(
                    (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                    "V {v}: ({i}, {j}) AD {x} hand {y}"
                );
            }
        }
    }
}

/// An aircraft a billion times heavier, with its main gear moved towards the CG so that
/// the nose-wheel load stays the default, is a rigid mount: the onset on it is the
/// rigid mount's from the gear's own three-state analysis (a different path through the
/// code), and a lighter yaw inertia moves the onset down (the trend the figure of
/// docs/aircraft.md draws).
#[test]
fn on_an_immovable_aircraft_the_onset_is_the_rigid_mounts() {
    let p = Parameters::default();
    let normal = AircraftParams::default();
    let load = normal.nose_load();
    let mut heavy = normal;
    heavy.mass *= 1e9;
    heavy.yaw_inertia *= 1e9;
    heavy.main_gear_position = -heavy.nose_gear_position * load / (heavy.weight() - load);
    assert!((heavy.nose_load() / load - 1.0).abs() < 1e-9);
    let range = (1.0, 150.0);
    let first = |points: Vec<shimmy_core::hopf::Crossing>| {
        points
            .into_iter()
            .find(|h| h.growth_rate_slope > 0.0)
            .unwrap()
    };
    let on_heavy = first(hopf_points_on_aircraft(&p, &heavy, range).unwrap());
    let rigid = onset::hopf_points(&p, heavy.nose_load(), range).unwrap();
    let rigid = rigid.iter().find(|h| h.destabilising()).unwrap();
    assert!(
        (on_heavy.speed - rigid.speed).abs() < 1e-6,
        "{} vs {}",
        on_heavy.speed,
        rigid.speed
    );
    assert!((on_heavy.omega - rigid.omega).abs() < 1e-6);
    let on_normal = first(hopf_points_on_aircraft(&p, &normal, range).unwrap());
    let mut light = normal;
    light.yaw_inertia /= 4.0;
    let on_light = first(hopf_points_on_aircraft(&p, &light, range).unwrap());
    assert!(on_light.speed < on_normal.speed && on_normal.speed < rigid.speed);
}
