//! Limit-cycle branches: the square-root law at onset, orbits that close on themselves
//! under the simulator, Floquet stability against long simulations, and agreement of
//! the brute-force sweep with continuation.

use shimmy_analysis::branch::{bifurcation_diagram, cycle_at_speed, Options};
use shimmy_analysis::sweep::{settle_and_measure, Direction, SweepSettings};
use shimmy_core::model::Inputs;
use shimmy_core::onset::{onset, DEFAULT_SCAN};
use shimmy_core::params::{Parameters, TyreKind};
use shimmy_core::simulation::Simulation;

const LOAD: f64 = 9000.0;

fn params(tyre: TyreKind) -> Parameters {
    Parameters {
        tyre,
        ..Parameters::default()
    }
}

/// Near the Hopf point the amplitude is √(V − V*) times the coefficient the normal form
/// predicts from the first Lyapunov coefficient (computed by `onset`, from the
/// linearisation and the Taylor coefficients only, not from any periodic orbit). The
/// ratio must approach it as V → V*, with an error linear in V − V*.
#[test]
fn amplitude_follows_the_square_root_law_from_the_first_lyapunov_coefficient() {
    for tyre in TyreKind::all() {
        let p = params(tyre);
        let h = onset(&p, LOAD, DEFAULT_SCAN).unwrap().unwrap();
        let (c_psi, c_y) = h.amplitude_coefficient;
        let mut errors = Vec::new();
        for rel in [0.003, 0.012] {
            let v = h.speed * (1.0 + rel);
            let pt = cycle_at_speed(&p, LOAD, v, &Options::default()).unwrap();
            let root = (v - h.speed).sqrt();
            let e_psi = pt.amplitude_psi / root / c_psi - 1.0;
            let e_y = pt.amplitude_y / root / c_y - 1.0;
            eprintln!(
                "{tyre}: dV = {:.4} m/s  psi ratio error {e_psi:+.4}  y ratio error {e_y:+.4}",
                v - h.speed
            );
            errors.push((e_psi, e_y));
        }
        let (near, far) = (errors[0], errors[1]);
        assert!(
            near.0.abs() < 0.01,
            "{tyre}: psi coefficient off by {:.3}",
            near.0
        );
        assert!(
            near.1.abs() < 0.01,
            "{tyre}: y coefficient off by {:.3}",
            near.1
        );
        // The error shrinks towards the Hopf point (it is O(V − V*), 4× smaller here).
        assert!(near.0.abs() < far.0.abs(), "{tyre}: {near:?} vs {far:?}");
    }
}

/// Somieski orbits from shooting (tolerance 1e-11) integrated once more with the default
/// simulator (tolerance 1e-8) over their period return to their start.
#[test]
fn somieski_orbits_close_on_themselves_under_the_simulator() {
    let p = params(TyreKind::SOMIESKI);
    let d = bifurcation_diagram(&p, LOAD, (5.0, 80.0), &Options::default()).unwrap();
    let b = &d.branches[0];
    let mut checked = 0;
    for pt in b.points.iter().skip(1).step_by(7) {
        let x0 = pt.start.unwrap();
        let mut q = p.clone();
        q.psi0 = x0[0];
        q.psi_dot0 = x0[1];
        q.y0 = x0[2];
        let mut sim = Simulation::new(q, Inputs::constant(pt.speed, LOAD), 0.0).unwrap();
        sim.advance_to(pt.period).unwrap();
        let x = sim.state();
        let omega = 2.0 * std::f64::consts::PI / pt.period;
        let gap = ((x[0] - x0[0]).powi(2)
            + ((x[1] - x0[1]) / omega).powi(2)
            + ((x[2] - x0[2]) / p.sigma).powi(2))
        .sqrt();
        assert!(
            gap < 1e-5 * pt.amplitude_psi,
            "V = {}: gap {gap:e}",
            pt.speed
        );
        checked += 1;
    }
    assert!(checked >= 5);
}

/// Successive maxima of ψ of a simulation, located on a fine grid and refined by a
/// parabola.
fn maxima(sim: &mut Simulation, dt: f64, count: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut hist = [f64::NAN; 3];
    let mut t = sim.time();
    while out.len() < count {
        t += dt;
        if sim.advance_to(t).is_err() {
            break;
        }
        hist = [hist[1], hist[2], sim.state()[0]];
        if hist[1] > hist[0] && hist[1] >= hist[2] {
            let (a, b, c) = (hist[0], hist[1], hist[2]);
            out.push(b - 0.125 * (c - a).powi(2) / (a - 2.0 * b + c));
        }
        if !sim.state()[0].is_finite() || sim.state()[0].abs() > 2.0 {
            break;
        }
    }
    out
}

/// The dominant Floquet multiplier of a stable Somieski cycle is the ratio by which a
/// perturbation of the orbit's maximum shrinks per period in a plain simulation, from
/// inside and from outside.
#[test]
fn somieski_floquet_multiplier_matches_the_decay_of_a_perturbed_simulation() {
    let p = params(TyreKind::SOMIESKI);
    let pt = cycle_at_speed(&p, LOAD, 30.0, &Options::default()).unwrap();
    assert!(pt.stable);
    let mu = pt.multipliers[0];
    assert!(mu.im.abs() < 1e-9 && mu.re > 0.0 && mu.re < 1.0, "{mu}");
    let x0 = pt.start.unwrap();
    for sign in [-1.0, 1.0] {
        let mut q = p.clone();
        q.psi0 = x0[0] * (1.0 + sign * 0.01);
        q.psi_dot0 = 0.0;
        q.y0 = x0[2];
        q.tolerance = 1e-11;
        let mut sim = Simulation::new(q, Inputs::constant(30.0, LOAD), 0.0).unwrap();
        let m = maxima(&mut sim, pt.period / 400.0, 12);
        let dev: Vec<f64> = m.iter().map(|v| v - x0[0]).collect();
        // Skip the first returns (the fast multiplier decays); the ratio settles on μ.
        let ratio = dev[6] / dev[5];
        eprintln!(
            "perturbation {sign:+}: observed ratio {ratio:.4}, Floquet {:.4}",
            mu.re
        );
        assert!((ratio - mu.re).abs() < 0.02, "{ratio} vs {}", mu.re);
        assert!(dev[11].abs() < dev[1].abs());
    }
}

/// A softening spring (b₃ < 0) makes the Somieski Hopf point subcritical: the cycles
/// below the onset are unstable (a multiplier outside the unit circle). A simulation
/// started just inside such a cycle decays to the straight-running gear, one started
/// just outside grows away from it, at the Floquet rate.
#[test]
fn unstable_cycle_separates_decay_from_growth() {
    let mut p = params(TyreKind::SOMIESKI);
    p.b3 = -3e5;
    let h = onset(&p, LOAD, DEFAULT_SCAN).unwrap().unwrap();
    assert_eq!(
        h.branch_side, -1,
        "subcritical: cycles below the Hopf speed"
    );
    let v = 17.0;
    let pt = cycle_at_speed(&p, LOAD, v, &Options::default()).unwrap();
    assert!(!pt.stable);
    let mu = pt.multipliers[0].re;
    assert!(mu > 1.0);
    let x0 = pt.start.unwrap();
    let run = |factor: f64| {
        let mut q = p.clone();
        q.psi0 = x0[0] * factor;
        q.psi_dot0 = 0.0;
        q.y0 = x0[2] * factor;
        q.tolerance = 1e-11;
        let mut sim = Simulation::new(q, Inputs::constant(v, LOAD), 0.0).unwrap();
        maxima(&mut sim, pt.period / 400.0, 40)
    };
    let inside = run(0.995);
    let outside = run(1.005);
    let last_in = *inside.last().unwrap();
    let last_out = *outside.last().unwrap();
    eprintln!(
        "cycle max {:.5}; inside -> {last_in:.5}, outside -> {last_out:.5}; mu {mu:.4}",
        x0[0]
    );
    assert!(last_in < 0.9 * x0[0], "inside perturbation decays");
    assert!(inside.windows(2).all(|w| w[1] < w[0]), "monotonically");
    assert!(last_out > 1.05 * x0[0], "outside perturbation grows");
    let ratio = (outside[4] - x0[0]) / (outside[3] - x0[0]);
    assert!(
        (ratio - mu).abs() < 0.05 * mu,
        "growth per period {ratio} vs {mu}"
    );
}

/// von Schlippe: a long simulation at a speed where the harmonic-balance cycle is
/// stable settles onto it: its maximum of ψ, the tyre deflection there and its period
/// are the cycle's, and one period later it is back at the same state.
#[test]
fn von_schlippe_simulation_settles_onto_the_harmonic_balance_cycle() {
    let p = params(TyreKind::VON_SCHLIPPE);
    for v in [22.0, 30.0] {
        let pt = cycle_at_speed(&p, LOAD, v, &Options::default()).unwrap();
        assert!(pt.stable, "stable at {v}");
        let orbit = pt.fourier.clone().unwrap();
        let t_max = orbit.time_of_max_psi();
        let psi_max = orbit.psi_eq + orbit.psi_at(t_max);
        let mut q = p.clone();
        q.psi0 = psi_max * 0.9;
        q.tolerance = 1e-10;
        let mut sim = Simulation::new(q, Inputs::constant(v, LOAD), 0.0).unwrap();
        sim.advance_to(4.0).unwrap();
        // Find the next maximum of ψ to 1e-9 s by bisection on ψ̇.
        let dt = pt.period / 200.0;
        let prev;
        loop {
            let t = sim.time() + dt;
            let before = sim.clone();
            sim.advance_to(t).unwrap();
            if before.state()[1] > 0.0 && sim.state()[1] <= 0.0 && sim.state()[0] > 0.0 {
                prev = before;
                break;
            }
        }
        let (mut lo, mut hi) = (prev.time(), sim.time());
        let mut at = prev.clone();
        while hi - lo > 1e-9 {
            let mid = 0.5 * (lo + hi);
            let mut s = prev.clone();
            s.advance_to(mid).unwrap();
            if s.state()[1] > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
            at = s;
        }
        let x = at.state();
        let y_orbit = orbit.y_at(t_max) + p.sigma * orbit.psi_eq;
        let (da, dy) = ((x[0] - psi_max).abs(), (x[2] - y_orbit).abs());
        eprintln!(
            "V = {v}: psi max {:.7} vs {:.7}, y {:.7e} vs {:.7e}",
            x[0], psi_max, x[2], y_orbit
        );
        assert!(da < 1e-5 * psi_max, "V = {v}: psi max differs by {da:e}");
        assert!(dy < 1e-4 * pt.amplitude_y, "V = {v}: y differs by {dy:e}");
        // One period later: the same state.
        let mut s = at.clone();
        s.advance_to(at.time() + pt.period).unwrap();
        let xe = s.state();
        assert!((xe[0] - x[0]).abs() < 1e-5 * psi_max);
        assert!((xe[1] - x[1]).abs() < 1e-5 * psi_max * orbit.omega);
    }
}

/// The paper's brute force and the continuation agree where the branch is stable.
#[test]
fn sweep_and_continuation_agree_on_the_stable_branch() {
    for tyre in TyreKind::all() {
        let p = params(tyre);
        for v in [25.0, 40.0] {
            let pt = cycle_at_speed(&p, LOAD, v, &Options::default()).unwrap();
            let mut q = p.clone();
            q.psi0 = 0.2;
            let mut sim = Simulation::new(q, Inputs::constant(v, LOAD), 0.0).unwrap();
            let s = settle_and_measure(&mut sim, v, LOAD, &SweepSettings::default(), Direction::Up)
                .unwrap();
            let e_psi = (s.amplitude_psi / pt.amplitude_psi - 1.0).abs();
            let e_y = (s.amplitude_y / pt.amplitude_y - 1.0).abs();
            let e_t = (s.period / pt.period - 1.0).abs();
            eprintln!("{tyre} {v} m/s: sweep {:.6} continuation {:.6} rad; rel. errors {e_psi:.1e} {e_y:.1e} {e_t:.1e}", s.amplitude_psi, pt.amplitude_psi);
            assert!(e_psi < 1e-4 && e_y < 1e-4 && e_t < 1e-3, "{tyre} at {v}");
        }
    }
}

/// von Schlippe: the dominant multiplier of the discretised monodromy operator of the
/// delay equation is the rate at which a simulation's maxima approach the cycle's; with a
/// softening spring the cycle below onset is unstable and the simulation leaves it.
#[test]
fn von_schlippe_floquet_multiplier_matches_simulation_on_both_sides_of_onset() {
    let p = params(TyreKind::VON_SCHLIPPE);
    let v = 21.0;
    let pt = cycle_at_speed(&p, LOAD, v, &Options::default()).unwrap();
    let mu = pt.multipliers[0];
    assert!(pt.stable && mu.im.abs() < 1e-9, "{mu}");
    let orbit = pt.fourier.clone().unwrap();
    let psi_max = orbit.psi_eq + orbit.psi_at(orbit.time_of_max_psi());
    let mut q = p.clone();
    q.psi0 = psi_max * 0.95;
    q.tolerance = 1e-11;
    let mut sim = Simulation::new(q, Inputs::constant(v, LOAD), 0.0).unwrap();
    let m = maxima(&mut sim, pt.period / 400.0, 20);
    let dev: Vec<f64> = m.iter().map(|x| x - psi_max).collect();
    let ratios: Vec<f64> = (6..19).map(|k| dev[k + 1] / dev[k]).collect();
    eprintln!(
        "von Schlippe {v} m/s: observed ratios {ratios:.4?}, Floquet {:.4}",
        mu.re
    );
    let ratio = ratios[ratios.len() - 1];
    assert!((ratio - mu.re).abs() < 0.002, "{ratio} vs {mu}");

    // Subcritical (softening spring): an unstable cycle at 19 m/s.
    let mut p = params(TyreKind::VON_SCHLIPPE);
    p.b3 = -1e5;
    let pt = cycle_at_speed(&p, LOAD, 19.0, &Options::default()).unwrap();
    assert!(!pt.stable && pt.multipliers[0].norm() > 1.0);
    let orbit = pt.fourier.clone().unwrap();
    let t_max = orbit.time_of_max_psi();
    let psi_max = orbit.psi_eq + orbit.psi_at(t_max);
    let y_max = orbit.y_at(t_max) + p.sigma * orbit.psi_eq;
    // The simulator starts from a straight tyre trace, not the cycle's own history: that
    // is a perturbation of its own, so the starts are taken well inside and outside.
    for (factor, grows) in [(0.8, false), (1.3, true)] {
        let mut q = p.clone();
        q.psi0 = psi_max * factor;
        q.y0 = y_max * factor;
        let mut sim = Simulation::new(q, Inputs::constant(19.0, LOAD), 0.0).unwrap();
        let m = maxima(&mut sim, pt.period / 200.0, 30);
        let last = *m.last().unwrap();
        eprintln!("start {factor} x cycle: last maximum {last:.4} (cycle {psi_max:.4})");
        if grows {
            assert!(last > psi_max * 1.5 || m.len() < 30, "grows away");
        } else {
            assert!(last < psi_max * 0.5, "decays to the equilibrium");
        }
    }
}

/// The Somieski monodromy matrix (finite differences of the flow) has the trivial
/// multiplier 1, and its determinant is Liouville's exp(∮ tr A dt) with the
/// state-independent trace −(c + c_d)/I_z − V/σ.
#[test]
fn somieski_monodromy_has_the_trivial_multiplier_and_liouvilles_determinant() {
    use shimmy_analysis::shooting::Shooting;
    let p = params(TyreKind::SOMIESKI);
    for v in [22.0, 30.0, 60.0] {
        let pt = cycle_at_speed(&p, LOAD, v, &Options::default()).unwrap();
        let sh = Shooting::new(&p, LOAD, pt.period, v);
        let (m, ev) = sh.monodromy(pt.start.unwrap(), pt.period, v).unwrap();
        let trivial = ev
            .iter()
            .map(|mu| (mu - 1.0).norm())
            .fold(f64::INFINITY, f64::min);
        let damping = p.c + p.tyre_damping_coefficient(v, LOAD);
        let det = ((-damping / p.iz - v / p.sigma) * pt.period).exp();
        eprintln!(
            "V = {v}: |mu - 1| = {trivial:.1e}, det M = {:.6e} vs {det:.6e}",
            m.determinant()
        );
        assert!(trivial < 1e-7);
        assert!((m.determinant() / det - 1.0).abs() < 1e-5);
    }
}

/// The harmonic-balance cycle solves the von Schlippe equations exactly as docs/model.md
/// writes them (evaluated here from those formulas, not from the linearisation the
/// harmonic balance is built on): residuals of the ψ̈ and ẏ₁ equations, with the rear
/// point read one delay 2a/V back on the same cycle, are at round-off level.
#[test]
fn von_schlippe_cycle_solves_the_model_md_equations_in_the_time_domain() {
    let p = params(TyreKind::VON_SCHLIPPE);
    for v in [20.0, 30.0] {
        let pt = cycle_at_speed(&p, LOAD, v, &Options::default()).unwrap();
        let o = pt.fourier.clone().unwrap();
        let w = o.omega;
        // Value and first two time derivatives of a series c (deviation) at t.
        let series = |c: &[nalgebra::Complex<f64>], t: f64| {
            let (mut f, mut d1, mut d2) = (c[0].re, 0.0, 0.0);
            for (k, ck) in c.iter().enumerate().skip(1) {
                let kw = k as f64 * w;
                let e = ck * nalgebra::Complex::from_polar(1.0, kw * t);
                f += 2.0 * e.re;
                d1 += -2.0 * kw * e.im;
                d2 += -2.0 * kw * kw * e.re;
            }
            (f, d1, d2)
        };
        let psi = |t: f64| {
            let (f, d1, d2) = series(&o.psi, t);
            (f + o.psi_eq, d1, d2)
        };
        let y1 = |t: f64| {
            let (f, d1, _) = series(&o.y, t);
            (f + p.sigma * o.psi_eq, d1)
        };
        let tau = 2.0 * p.a / v;
        let cd = p.kappa / v.max(p.v_min) * p.a * p.a * p.c_f_alpha * LOAD;
        let gf = p.cvs * (p.a + p.sigma);
        let gm = p.cvs * (p.a * p.a / 3.0 + p.sigma * (p.a + p.sigma));
        let (mut worst_m, mut worst_y, mut scale_m, mut scale_y) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for j in 0..64 {
            let t = pt.period * j as f64 / 64.0;
            let (s, sd, sdd) = psi(t);
            let (y, yd) = y1(t);
            let (s_old, _, _) = psi(t - tau);
            let (y_old, _) = y1(t - tau);
            let front_old = y_old + s_old * (p.e - p.a); // Y₁(t − τ) = Y₂(t)
            let y2 = front_old - s * (p.e + p.a);
            let fy = gf * (y + y2);
            let mz = gm * (y - y2);
            let k = p.b3 * s * s * s + p.b2 * s * s + p.b1 * s + p.b0;
            let moment = p.iz * sdd + (p.c + cd) * sd + k - (mz - p.e * fy);
            let string = yd - (v * s + (p.e - p.a) * sd - v / p.sigma * y);
            worst_m = worst_m.max(moment.abs());
            worst_y = worst_y.max(string.abs());
            scale_m = scale_m.max((p.iz * sdd).abs());
            scale_y = scale_y.max(yd.abs());
        }
        eprintln!(
            "V = {v}: moment residual {:.1e}, string residual {:.1e} (relative)",
            worst_m / scale_m,
            worst_y / scale_y
        );
        assert!(worst_m < 1e-6 * scale_m && worst_y < 1e-9 * scale_y);
    }
}
