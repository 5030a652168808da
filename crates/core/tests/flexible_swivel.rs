//! The analysis is generic in the number of states: a five-state model it has never
//! seen, the gear whose swivel point rides on a lateral spring–mass–damper (the
//! trailing wheel with lateral flexibility of Pacejka, *Tyre and Vehicle Dynamics*,
//! § 8.3), goes through the same Hopf search as the three-state gear.
//!
//! The model is written here once, over the scalar, from the gear's own equations
//! ([`gear_rates`] and the tyre's load law) plus two states: the swivel's lateral
//! displacement y_s and velocity v_s,
//!
//! ```text
//! ẏ₁  = (gear's ẏ₁) − v_s            (the swivel's motion slips the contact, as v_P does)
//! ẏ_s = v_s
//! m v̇_s = F_y − k_y y_s − c_y v_s     (the tyre's side force carried by the strut)
//! ```
//!
//! Its Hopf point from the generic path is checked against the roots of a
//! characteristic polynomial assembled here by hand from the equations (linear-region
//! Somieski slopes), with the coefficients by the Faddeev–LeVerrier recursion and the
//! roots as companion-matrix eigenvalues: no code shared with the analysis. Its limit
//! cycle from shooting is the one a long simulation settles onto.

use nalgebra::{Complex, DMatrix};
use shimmy_core::hopf::{self, System};
use shimmy_core::model::{gear_rates, Drive};
use shimmy_core::params::Parameters;
use shimmy_core::periodic::{self, Shooting};
use shimmy_core::tyre::{loads_over, new_tyre, LawScalar, TyreModel};

const LOAD: f64 = 9000.0;

struct FlexibleSwivel {
    p: Parameters,
    tyre: Box<dyn TyreModel>,
    mass: f64,
    stiffness: f64,
    damping: f64,
}

const PSI: usize = 0;
const PSI_DOT: usize = 1;
const Y1: usize = 2;
const SWIVEL: usize = 3;
const SWIVEL_RATE: usize = 4;

impl FlexibleSwivel {
    fn new(mass: f64, stiffness: f64, damping: f64) -> Self {
        let p = Parameters::default();
        FlexibleSwivel {
            tyre: new_tyre(&p),
            p,
            mass,
            stiffness,
            damping,
        }
    }
}

impl System for FlexibleSwivel {
    fn dimension(&self) -> usize {
        5
    }

    fn rhs<S: LawScalar>(&self, speed: f64, x: &[S], _delayed: &[S], dx: &mut [S]) {
        let (p, tyre) = (&self.p, self.tyre.as_ref());
        let loads = loads_over(tyre, p, x, LOAD, S::constant(0.0));
        let drive = Drive::steady(p, speed, LOAD);
        let (gear, _) = gear_rates(
            p,
            &drive,
            &[x[PSI], x[PSI_DOT], x[Y1]],
            loads.swivel_moment(p.e),
        );
        dx[PSI] = gear[PSI];
        dx[PSI_DOT] = gear[PSI_DOT];
        dx[Y1] = gear[Y1] - x[SWIVEL_RATE];
        dx[SWIVEL] = x[SWIVEL_RATE];
        dx[SWIVEL_RATE] =
            (loads.fy - x[SWIVEL] * self.stiffness - x[SWIVEL_RATE] * self.damping) / self.mass;
    }
}

/// The linear-region Jacobian, entry by entry from the equations above and docs/model.md.
fn hand_matrix(m: &FlexibleSwivel, v: f64) -> DMatrix<f64> {
    let p = &m.p;
    let cd = p.kappa * p.a * p.a * p.c_f_alpha * LOAD / v.max(p.v_min);
    let dms = (p.c_m_alpha - p.e * p.c_f_alpha) * LOAD / p.sigma;
    let dfy = p.c_f_alpha * LOAD / p.sigma;
    #[rustfmt::skip]
    let rows = [
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-p.b1 / p.iz, -(p.c + cd) / p.iz, dms / p.iz, 0.0, 0.0],
        [v, p.e - p.a, -v / p.sigma, 0.0, -1.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, dfy / m.mass, -m.stiffness / m.mass, -m.damping / m.mass],
    ];
    DMatrix::from_fn(5, 5, |i, j| rows[i][j])
}

/// Coefficients c₀ … c_{n−1} of det(λI − A) = λⁿ + c_{n−1}λⁿ⁻¹ + … + c₀, by the
/// Faddeev–LeVerrier recursion.
fn characteristic_polynomial(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    let mut m = DMatrix::<f64>::zeros(n, n);
    for k in 1..=n {
        m = a * &m + DMatrix::identity(n, n) * c[n - k + 1];
        c[n - k] = -(a * &m).trace() / k as f64;
    }
    c.truncate(n);
    c
}

/// Largest real part of the polynomial's roots (companion-matrix eigenvalues).
fn rightmost_root(c: &[f64]) -> Complex<f64> {
    let n = c.len();
    let companion = DMatrix::from_fn(n, n, |i, j| {
        if j == n - 1 {
            -c[i]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    companion
        .complex_eigenvalues()
        .iter()
        .copied()
        .max_by(|a, b| a.re.total_cmp(&b.re))
        .unwrap()
}

/// The reference Hopf speed: where the rightmost root of the hand-assembled polynomial
/// crosses the imaginary axis, by bisection to the last bit.
fn reference_hopf(m: &FlexibleSwivel, lo: f64, hi: f64) -> (f64, f64) {
    let growth = |v: f64| rightmost_root(&characteristic_polynomial(&hand_matrix(m, v))).re;
    let (mut lo, mut hi) = (lo, hi);
    assert!(
        growth(lo) < 0.0 && growth(hi) > 0.0,
        "no loss of stability in the bracket"
    );
    while hi - lo > 4.0 * f64::EPSILON * hi {
        let mid = 0.5 * (lo + hi);
        if growth(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v = 0.5 * (lo + hi);
    (
        v,
        rightmost_root(&characteristic_polynomial(&hand_matrix(m, v)))
            .im
            .abs(),
    )
}

#[test]
fn the_dual_number_jacobian_is_the_hand_assembled_matrix() {
    let m = FlexibleSwivel::new(40.0, 4e5, 400.0);
    for v in [3.0, 17.0, 60.0] {
        let (a0, a1) = hopf::jacobians_by_ad(&m, v, &[0.0; 5]);
        let expected = hand_matrix(&m, v);
        assert!(
            (&a0 - &expected).amax() <= 1e-12 * expected.amax(),
            "V = {v}: {a0} vs {expected}"
        );
        assert_eq!(a1.amax(), 0.0);
    }
}

#[test]
fn the_five_state_onset_is_the_characteristic_polynomials() {
    // A stiff strut (the swivel barely moves: the onset is near the rigid gear's
    // 18.64 m/s) and two soft ones, whose lateral mode moves it.
    for (mass, stiffness, damping) in [(40.0, 1e8, 4e3), (40.0, 4e5, 400.0), (60.0, 2e5, 150.0)] {
        let m = FlexibleSwivel::new(mass, stiffness, damping);
        let found = hopf::hopf_points(&m, (1.0, 150.0)).unwrap();
        let first = found
            .iter()
            .find(|c| c.unstable_above > c.unstable_below)
            .expect("a loss of stability in range");
        let (lo, hi) = (first.speed * 0.98, first.speed * 1.02);
        let (v_ref, w_ref) = reference_hopf(&m, lo, hi);
        eprintln!(
            "m = {mass} kg, k_y = {stiffness:e} N/m: onset {:.12} m/s (reference {v_ref:.12}), \
             {:.9} rad/s ({w_ref:.9}), {}",
            first.speed,
            first.omega,
            first.criticality.as_str()
        );
        assert!(
            (first.speed - v_ref).abs() <= 1e-9,
            "{} vs {v_ref}",
            first.speed
        );
        assert!(
            (first.omega - w_ref).abs() <= 1e-7 * w_ref,
            "{} vs {w_ref}",
            first.omega
        );
        assert_eq!(first.amplitude_coefficients.len(), 5);
    }
}

/// Above the (supercritical) onset the shooting method's cycle, started from the normal
/// form's prediction, is where a long simulation from a different start settles: the
/// same period and amplitudes, a trivial Floquet multiplier 1 and the others inside the
/// unit circle.
#[test]
fn the_five_state_limit_cycle_from_shooting_is_where_a_long_simulation_settles() {
    let m = FlexibleSwivel::new(40.0, 4e5, 400.0);
    let crossing = hopf::hopf_points(&m, (1.0, 150.0))
        .unwrap()
        .into_iter()
        .find(|c| c.unstable_above > c.unstable_below)
        .unwrap();
    let equilibrium = [0.0; 5];
    let speed = crossing.speed + 0.3;
    let (guess, period) = periodic::normal_form_guess(&crossing, &equilibrium, speed, PSI);
    let orbit = periodic::shoot(&m, speed, &guess, period, &Shooting::default()).unwrap();

    // A long run from a tenth of the cycle's size, sampled finely over its last periods.
    let mut x = vec![0.0; 5];
    x[PSI] = 0.1 * orbit.half_amplitudes[PSI];
    let per_period = 2000;
    let h = orbit.period / per_period as f64;
    let settle = (40.0 / orbit.period).ceil() as usize;
    x = periodic::simulate(&m, speed, &x, settle as f64 * orbit.period, settle * 400);
    let mut range = [(f64::INFINITY, f64::NEG_INFINITY); 5];
    for _ in 0..3 * per_period {
        x = periodic::simulate(&m, speed, &x, h, 1);
        for (r, v) in range.iter_mut().zip(&x) {
            *r = (r.0.min(*v), r.1.max(*v));
        }
    }
    let settled: Vec<f64> = range.iter().map(|(lo, hi)| 0.5 * (hi - lo)).collect();
    let predicted = crossing.amplitude_coefficients[PSI] * 0.3f64.sqrt();
    eprintln!(
        "V = {speed:.4} m/s: shooting {} iterations, period {:.9} s, psi amplitude {:.6e} rad \
         (normal form {predicted:.6e}, settled simulation {:.6e}); multipliers {:?}",
        orbit.iterations,
        orbit.period,
        orbit.half_amplitudes[PSI],
        settled[PSI],
        orbit
            .multipliers
            .iter()
            .map(|c| c.norm())
            .collect::<Vec<_>>()
    );
    for i in [PSI, PSI_DOT, Y1, SWIVEL, SWIVEL_RATE] {
        let (a, b) = (orbit.half_amplitudes[i], settled[i]);
        assert!(
            (a - b).abs() <= 2e-5 * b,
            "state {i}: shooting {a} vs settled {b}"
        );
    }
    // The orbit is not the normal form's guess: shooting moved it.
    assert!((orbit.half_amplitudes[PSI] - predicted).abs() > 1e-3 * predicted);
    let trivial = orbit
        .multipliers
        .iter()
        .map(|c| (c - 1.0).norm())
        .fold(f64::INFINITY, f64::min);
    assert!(
        trivial < 1e-6,
        "no trivial multiplier: {:?}",
        orbit.multipliers
    );
    let others = orbit
        .multipliers
        .iter()
        .filter(|c| (*c - 1.0).norm() > 1e-6)
        .count();
    assert_eq!(others, 4);
    assert!(orbit
        .multipliers
        .iter()
        .filter(|c| (*c - 1.0).norm() > 1e-6)
        .all(|c| c.norm() < 1.0));
}
