//! Pacejka's Magic Formula tyre (`tyreModel = 3`, `--tyre magic-formula`) checked against
//! derivations that share no code with `crates/core/src/tyre/magic_formula.rs`:
//!
//! - its onset speed and frequency against Somieski's and against the Routh–Hurwitz
//!   condition of the linearised gear written out here (the two tyres have the same
//!   slopes at α = 0, so the same linearisation);
//! - its side force and aligning moment against the formula of docs/model.md,
//!   coded here again with the standard library's `atan` and `sin`, and against the
//!   properties the formula's coefficients are chosen for (slopes at the origin, peaks
//!   equal to Somieski's, odd symmetry);
//! - its limit cycle from the shooting continuation against the settled tail of a long
//!   simulation, measured here (extrema located by bisection on ψ̇);
//! - the `shimmy hopf --json` command line for this tyre against the Somieski one.

use nose_gear_shimmy::analysis::branch::{bifurcation_diagram, Options};
use nose_gear_shimmy::model::Inputs;
use nose_gear_shimmy::onset::{self, Criticality, DEFAULT_SCAN};
use nose_gear_shimmy::params::{Parameters, TyreKind};
use nose_gear_shimmy::simulation::Simulation;
use nose_gear_shimmy::tyre::{new_tyre, ContactState, TyreModel};
use std::f64::consts::PI;
use std::process::Command;

const LOAD: f64 = 9000.0;

#[path = "../crates/core/tests/support/routh_hurwitz.rs"]
mod routh_hurwitz;
use routh_hurwitz::routh_hurwitz_hopf;

fn magic_formula() -> TyreKind {
    TyreKind::from_cli_name("magic-formula").expect("the Magic Formula is registered")
}

/// Default parameters with the Magic Formula tyre and the given assignments.
fn mf_params(sets: &[(&str, f64)]) -> Parameters {
    let mut p = Parameters {
        tyre: magic_formula(),
        ..Parameters::default()
    };
    for &(name, value) in sets {
        p.set(name, value).unwrap();
    }
    p
}

/// Parameter sets that move the linearisation (σ, e, c_Mα, c_Fα), the Magic Formula's
/// coefficients B (through α_F, α_M) and its shape and curvature factors away from the
/// defaults.
fn parameter_sets() -> Vec<(&'static str, Vec<(&'static str, f64)>)> {
    vec![
        ("defaults", vec![]),
        (
            "sigma 0.25, e 0.15, cMalpha -3, C_y 1.6, E_y -0.5, C_z 2.0, E_z 0.3",
            vec![
                ("sigma", 0.25),
                ("e", 0.15),
                ("cMalpha", -3.0),
                ("mfCy", 1.6),
                ("mfEy", -0.5),
                ("mfCz", 2.0),
                ("mfEz", 0.3),
            ],
        ),
        (
            "sigma 0.4, e 0.08, cFalpha 25, cMalpha -1.2, alphaF 4 deg, alphaM 12 deg, \
             C_y 1.1, E_y 0.6, C_z 2.8, E_z -1.5",
            vec![
                ("sigma", 0.4),
                ("e", 0.08),
                ("cFalpha", 25.0),
                ("cMalpha", -1.2),
                ("alphaF", 4f64.to_radians()),
                ("alphaM", 12f64.to_radians()),
                ("mfCy", 1.1),
                ("mfEy", 0.6),
                ("mfCz", 2.8),
                ("mfEz", -1.5),
            ],
        ),
    ]
}

// ---------------------------------------------------------------------------------------
// 1. Onset
// ---------------------------------------------------------------------------------------

#[test]
fn onset_speed_and_frequency_equal_somieskis_and_the_routh_hurwitz_closed_form() {
    for (name, sets) in parameter_sets() {
        let mf = mf_params(&sets);
        let somieski = Parameters {
            tyre: TyreKind::SOMIESKI,
            ..mf.clone()
        };
        let h_mf = onset::onset(&mf, LOAD, DEFAULT_SCAN)
            .unwrap()
            .expect("a Magic Formula onset");
        let h_s = onset::onset(&somieski, LOAD, DEFAULT_SCAN)
            .unwrap()
            .expect("a Somieski onset");
        let (v_rh, w_rh) = routh_hurwitz_hopf(&mf, LOAD);
        let dv = h_mf.speed - h_s.speed;
        let dw = h_mf.omega - h_s.omega;
        eprintln!(
            "{name}: V* = {:.12} m/s (Somieski {:.12}, Routh-Hurwitz {v_rh:.12}), \
             MF - Somieski {dv:+.1e} m/s; omega {:.9} rad/s, MF - Somieski {dw:+.1e}; \
             l1 MF {:.4e}, Somieski {:.4e}",
            h_mf.speed, h_s.speed, h_mf.omega, h_mf.first_lyapunov, h_s.first_lyapunov
        );
        assert!(dv.abs() < 1e-9, "{name}: onset differs by {dv:e} m/s");
        assert!(
            dw.abs() < 1e-9 * h_s.omega,
            "{name}: frequency differs by {dw:e} rad/s"
        );
        // Both against a derivation that does not go through `onset` at all.
        assert!(
            (h_mf.speed - v_rh).abs() < 1e-6,
            "{name}: onset {} vs Routh-Hurwitz {v_rh}",
            h_mf.speed
        );
        assert!(
            (h_mf.omega - w_rh).abs() < 1e-6 * w_rh,
            "{name}: omega {} vs Routh-Hurwitz {w_rh}",
            h_mf.omega
        );
        assert!(h_mf.destabilising());
        assert_ne!(h_mf.criticality, Criticality::Degenerate, "{name}");
    }
}

// ---------------------------------------------------------------------------------------
// 2. Loads
// ---------------------------------------------------------------------------------------

/// The sine Magic Formula D sin(C atan(Bx − E(Bx − atan Bx))), coded again here.
fn pacejka(d: f64, c: f64, b: f64, e: f64, x: f64) -> f64 {
    let bx = b * x;
    d * (c * (bx - e * (bx - bx.atan())).atan()).sin()
}

/// F_y and M_z of the Magic Formula tyre of docs/model.md at slip angle α.
fn expected_loads(p: &Parameters, fz: f64, alpha: f64) -> (f64, f64) {
    let by = 1.0 / (p.mf_cy * p.alpha_f);
    let bz = PI / (p.mf_cz * p.alpha_m);
    let fy = pacejka(fz * p.c_f_alpha * p.alpha_f, p.mf_cy, by, p.mf_ey, alpha);
    let mz = pacejka(
        fz * p.c_m_alpha * p.alpha_m / PI,
        p.mf_cz,
        bz,
        p.mf_ez,
        alpha,
    );
    (fy, mz)
}

fn contact(p: &Parameters, fz: f64, alpha: f64) -> ContactState {
    ContactState {
        psi: 0.0,
        psi_dot: 0.0,
        y1: p.sigma * alpha,
        s: 0.0,
        fz,
        ground_drift: 0.0,
    }
}

/// (F_y, M_z) of a tyre model at slip angle α, in the regime the state lies in.
fn loads_at(tyre: &dyn TyreModel, p: &Parameters, fz: f64, alpha: f64) -> (f64, f64) {
    let x = contact(p, fz, alpha);
    let l = tyre.loads(p, &x, tyre.regime_of(p, &x));
    (l.fy, l.mz)
}

#[test]
fn loads_follow_the_magic_formula_at_small_peak_and_large_slip() {
    let mut worst = 0.0f64;
    for (name, sets) in parameter_sets() {
        let p = mf_params(&sets);
        // Constructed both through the registry row and through the parameters.
        let by_kind = magic_formula().construct(&p);
        let by_params = new_tyre(&p);
        assert_eq!(by_kind.kind(), magic_formula());
        assert_eq!(by_params.kind(), magic_formula());
        // The peak of F_y for E_y = 0 is where C_y atan(B_y α) = π/2.
        let peak = (PI / (2.0 * p.mf_cy)).tan() * p.mf_cy * p.alpha_f;
        let alphas = [
            1e-4,
            -1e-3,
            0.5 * p.alpha_f,
            p.alpha_f,
            -p.alpha_m,
            peak,
            -peak,
            0.6,
            -0.9,
            1.4,
            -3.0,
        ];
        for fz in [LOAD, 2500.0] {
            for alpha in alphas {
                let (fy_e, mz_e) = expected_loads(&p, fz, alpha);
                for tyre in [&by_kind, &by_params] {
                    let (fy, mz) = loads_at(tyre.as_ref(), &p, fz, alpha);
                    // Rounding only: the scale is the peak, the error a few ulps of it
                    // (α = y₁/σ is recomputed from y₁ = σα, atan and sin are libm's).
                    let fy_scale = fz * p.c_f_alpha * p.alpha_f;
                    let mz_scale = fz * p.c_m_alpha.abs() * p.alpha_m / PI;
                    let (efy, emz) = ((fy - fy_e) / fy_scale, (mz - mz_e) / mz_scale);
                    worst = worst.max(efy.abs()).max(emz.abs());
                    assert!(
                        efy.abs() < 1e-13,
                        "{name}, Fz {fz}, alpha {alpha}: Fy {fy} vs {fy_e}"
                    );
                    assert!(
                        emz.abs() < 1e-13,
                        "{name}, Fz {fz}, alpha {alpha}: Mz {mz} vs {mz_e}"
                    );
                }
            }
        }
        // The loads read y₁ and F_z only (the registry says FrontDeflectionOnly).
        let x = contact(&p, LOAD, 0.07);
        let moved = ContactState {
            psi: 0.3,
            psi_dot: -40.0,
            s: 123.0,
            ..x
        };
        assert_eq!(by_kind.loads(&p, &x, 0), by_kind.loads(&p, &moved, 0));
        // The straight-running equilibrium balances k(ψ) against M_z − e F_y at α = ψ
        // (settled string y₁ = σψ): with b₀ chosen to hold the gear at ψ, that is where
        // the onset analysis finds it.
        for psi in [0.01, -0.03, 0.06] {
            let (fy_e, mz_e) = expected_loads(&p, LOAD, psi);
            let ms_e = mz_e - p.e * fy_e;
            let held = Parameters {
                b0: ms_e - ((p.b3 * psi + p.b2) * psi + p.b1) * psi,
                ..p.clone()
            };
            let found = onset::equilibrium(&held, LOAD).unwrap();
            assert!(
                (found - psi).abs() < 1e-12,
                "{name}: equilibrium {found} for {psi}"
            );
        }
    }
    eprintln!("largest load difference from the formula: {worst:.1e} of the peak");
}

#[test]
fn slopes_at_zero_slip_are_somieskis() {
    for (name, sets) in parameter_sets() {
        let p = mf_params(&sets);
        let tyre = new_tyre(&p);
        // Central difference, truncation error (Bh)²/6 of the slope ≈ 1e-10 here.
        let h = 1e-6;
        let (fp, mp) = loads_at(tyre.as_ref(), &p, LOAD, h);
        let (fm, mm) = loads_at(tyre.as_ref(), &p, LOAD, -h);
        let (kf, km) = ((fp - fm) / (2.0 * h), (mp - mm) / (2.0 * h));
        let (kf_e, km_e) = (p.c_f_alpha * LOAD, p.c_m_alpha * LOAD);
        eprintln!(
            "{name}: dFy/dalpha {kf:.6} (cFalpha Fz {kf_e}), dMz/dalpha {km:.6} (cMalpha Fz {km_e})"
        );
        assert!((kf / kf_e - 1.0).abs() < 1e-7, "{name}: {kf} vs {kf_e}");
        assert!((km / km_e - 1.0).abs() < 1e-7, "{name}: {km} vs {km_e}");
        // And the same slopes as the Somieski tyre of the same parameters.
        let s = Parameters {
            tyre: TyreKind::SOMIESKI,
            ..p.clone()
        };
        let st = new_tyre(&s);
        let (sfp, smp) = loads_at(st.as_ref(), &s, LOAD, h);
        let (sfm, smm) = loads_at(st.as_ref(), &s, LOAD, -h);
        assert!(((sfp - sfm) / (2.0 * h) / kf - 1.0).abs() < 1e-7);
        assert!(((smp - smm) / (2.0 * h) / km - 1.0).abs() < 1e-7);
    }
}

#[test]
fn peaks_are_somieskis_saturated_force_and_largest_moment() {
    // The peaks are reached (the sine's phase C·atan(…) passes π/2) when C > 1 and
    // E < 1; in every set here within α ≤ 1.5 rad (about 1.16 rad in the third).
    for (name, sets) in parameter_sets() {
        let p = mf_params(&sets);
        let tyre = new_tyre(&p);
        let somieski = Parameters {
            tyre: TyreKind::SOMIESKI,
            ..p.clone()
        };
        let st = new_tyre(&somieski);
        // Somieski's saturated side force (well beyond α_F) and its largest aligning
        // moment (at α_M/2), from its own tyre model.
        let (fy_sat, _) = loads_at(st.as_ref(), &somieski, LOAD, 3.0 * p.alpha_f);
        let (_, mz_peak) = loads_at(st.as_ref(), &somieski, LOAD, 0.5 * p.alpha_m);
        assert!((fy_sat - p.c_f_alpha * LOAD * p.alpha_f).abs() < 1e-9 * fy_sat);
        assert!((mz_peak - p.c_m_alpha * LOAD * p.alpha_m / PI).abs() < 1e-9 * mz_peak.abs());
        // Extremes over α in (0, 1.5] rad on a 1e-5 rad grid: the grid misses the top by
        // at most D(C B h)²/8 ≈ 1e-8 D.
        let step = 1e-5;
        let (mut fy_max, mut at_fy) = (f64::NEG_INFINITY, 0.0);
        let (mut mz_ext, mut at_mz) = (0.0f64, 0.0);
        for k in 1..=150_000 {
            let alpha = k as f64 * step;
            let (fy, mz) = loads_at(tyre.as_ref(), &p, LOAD, alpha);
            if fy > fy_max {
                fy_max = fy;
                at_fy = alpha;
            }
            if mz.abs() > mz_ext.abs() {
                mz_ext = mz;
                at_mz = alpha;
            }
        }
        eprintln!(
            "{name}: max Fy {fy_max:.6} N at {:.3} deg (Somieski {fy_sat:.6}, rel. diff. \
             {:+.1e}), extreme Mz {mz_ext:.6} N.m at {:.3} deg (Somieski {mz_peak:.6}, rel. \
             diff. {:+.1e})",
            at_fy.to_degrees(),
            fy_max / fy_sat - 1.0,
            at_mz.to_degrees(),
            mz_ext / mz_peak - 1.0,
        );
        assert!(
            (fy_max / fy_sat - 1.0).abs() < 1e-7,
            "{name}: {fy_max} vs {fy_sat}"
        );
        assert!(
            (mz_ext / mz_peak - 1.0).abs() < 1e-7,
            "{name}: {mz_ext} vs {mz_peak}"
        );
        // Where: for E = 0 the phase C atan(Bα) is π/2 at α = tan(π/2C)/B.
        if p.mf_ey == 0.0 {
            let expected = (PI / (2.0 * p.mf_cy)).tan() * p.mf_cy * p.alpha_f;
            assert!((at_fy - expected).abs() <= step, "{at_fy} vs {expected}");
        }
        if p.mf_ez == 0.0 {
            let expected = (PI / (2.0 * p.mf_cz)).tan() * p.mf_cz * p.alpha_m / PI;
            assert!((at_mz - expected).abs() <= step, "{at_mz} vs {expected}");
        }
        // Beyond its peak the side force falls off (C > 1), towards D sin(Cπ/2) as
        // α → ∞: it is not Somieski's plateau.
        let mut previous = fy_max;
        let mut alpha = at_fy + 0.02;
        while alpha <= 1.5 {
            let (fy, _) = loads_at(tyre.as_ref(), &p, LOAD, alpha);
            assert!(fy < previous, "{name}: not falling at {alpha} rad");
            previous = fy;
            alpha += 0.02;
        }
        let asymptote = fy_sat * (p.mf_cy * PI / 2.0).sin();
        assert!(previous > asymptote, "{name}: {previous} vs {asymptote}");
    }
}

#[test]
fn loads_are_odd_in_the_slip_angle() {
    for (name, sets) in parameter_sets() {
        let p = mf_params(&sets);
        let tyre = new_tyre(&p);
        for k in 0..=400 {
            let alpha = 1e-4 * 1.03f64.powi(k);
            let (fp, mp) = loads_at(tyre.as_ref(), &p, LOAD, alpha);
            let (fm, mm) = loads_at(tyre.as_ref(), &p, LOAD, -alpha);
            // To rounding of the odd functions atan and sin (exactly, in practice).
            assert!(
                (fp + fm).abs() <= 4.0 * f64::EPSILON * fp.abs(),
                "{name}, alpha {alpha}: Fy {fp} and {fm}"
            );
            assert!(
                (mp + mm).abs() <= 4.0 * f64::EPSILON * mp.abs(),
                "{name}, alpha {alpha}: Mz {mp} and {mm}"
            );
        }
        let (f0, m0) = loads_at(tyre.as_ref(), &p, LOAD, 0.0);
        assert_eq!((f0, m0), (0.0, 0.0));
    }
}

// ---------------------------------------------------------------------------------------
// 3. Limit cycle
// ---------------------------------------------------------------------------------------

/// Advances `sim` to the next extremum of ψ (a sign change of ψ̇ of the given sense)
/// after its current time, searching on steps of `dt` and then bisecting the time to
/// 1e-12 s; returns the time and ψ there and leaves `sim` at the end of the bracketing
/// step.
fn next_extremum(sim: &mut Simulation, dt: f64, maximum: bool) -> (f64, f64) {
    let past = |s: &Simulation| {
        let rate = s.state()[1];
        if maximum {
            rate <= 0.0
        } else {
            rate >= 0.0
        }
    };
    loop {
        let before = sim.clone();
        sim.advance_to(sim.time() + dt).unwrap();
        if !past(&before) && past(sim) {
            let (mut lo, mut hi) = (before.time(), sim.time());
            let mut at = (lo, before.state()[0]);
            while hi - lo > 1e-12 {
                let mid = 0.5 * (lo + hi);
                let mut s = before.clone();
                s.advance_to(mid).unwrap();
                if past(&s) {
                    hi = mid;
                } else {
                    lo = mid;
                }
                at = (mid, s.state()[0]);
            }
            return at;
        }
    }
}

/// Size, relative to the start, to which the slowest transient is left to decay.
const SETTLED_TO: f64 = 1e-10;
/// Relative agreement demanded between continuation and simulation (amplitude and
/// period): see the comment at the assert.
const CYCLE_TOLERANCE: f64 = 1e-8;

/// The cycle of the shooting continuation (the branch of a bifurcation diagram up to
/// V, landed on V exactly) is the one a plain simulation from an unrelated start
/// settles on: the same half peak-to-peak of ψ and the same period.
#[test]
fn limit_cycle_of_the_continuation_is_the_one_a_long_simulation_settles_on() {
    let p = mf_params(&[]);
    let h = onset::onset(&p, LOAD, DEFAULT_SCAN).unwrap().unwrap();
    assert_eq!(h.branch_side, 1, "supercritical: cycles above the onset");
    let mut amplitudes = Vec::new();
    for v in [25.0, 30.0, 35.0] {
        let d = bifurcation_diagram(&p, LOAD, (10.0, v), &Options::default()).unwrap();
        assert_eq!(d.tyre, magic_formula());
        let b = &d.branches[0];
        assert_eq!(b.method, "shooting", "no memory: the ODE is shot");
        let pt = b.points.last().unwrap();
        assert_eq!(pt.speed, v, "the branch ends on the range boundary");
        assert!(pt.stable, "stable at {v} m/s: {:?}", pt.multipliers);
        let mu = pt.max_multiplier();

        // From a start unrelated to the cycle (ψ₀ = 0.15 rad, straight tyre), for long
        // enough that the slowest transient (multiplier μ per period) falls from order 1
        // to below SETTLED_TO of the amplitude.
        let mut q = p.clone();
        q.psi0 = 0.15;
        q.psi_dot0 = 0.0;
        q.y0 = 0.0;
        q.tolerance = 1e-11;
        let mut sim = Simulation::new(q, Inputs::constant(v, LOAD), 0.0).unwrap();
        let periods = (SETTLED_TO.ln() / mu.ln()).ceil().max(50.0);
        let settle = periods * pt.period;
        sim.advance_to(settle).unwrap();
        // Half peak-to-peak of ψ over each of the next four periods.
        let dt = pt.period / 100.0;
        let mut halves = Vec::new();
        let mut tops = Vec::new();
        for _ in 0..4 {
            let top = next_extremum(&mut sim, dt, true);
            let bottom = next_extremum(&mut sim, dt, false);
            halves.push(0.5 * (top.1 - bottom.1));
            tops.push(top.0);
        }
        let amplitude = halves[halves.len() - 1];
        let period = (tops[3] - tops[0]) / 3.0;
        let drift = halves
            .iter()
            .map(|a| (a / amplitude - 1.0).abs())
            .fold(0.0, f64::max);
        let (da, dt) = (amplitude / pt.amplitude_psi - 1.0, period / pt.period - 1.0);
        eprintln!(
            "V = {v} m/s: psi amplitude continuation {:.10} rad, simulation {amplitude:.10} \
             rad (rel. diff. {da:+.1e}); period {:.9} ms vs {:.9} ms (rel. diff. {dt:+.1e}); \
             settled {settle:.2} s = {periods} periods, |mu| = {mu:.4}, drift over the last \
             4 periods {drift:.1e}",
            pt.amplitude_psi,
            pt.period * 1e3,
            period * 1e3,
        );
        // Tolerance: the transient left is below 1e-10 (|μ|^n) and the extrema's times
        // are bisected to 1e-12 s (an error of second order in ψ, 5e-11 of the period);
        // what remains are the integrators' errors, both runs at a tolerance of 1e-11
        // per step on the same smooth (kink-free) vector field, and the stable cycle
        // does not let them accumulate over the periods. 1e-8 leaves two orders of
        // magnitude for them.
        assert!(drift < 1e-9, "V = {v}: not settled ({halves:?})");
        assert!(
            da.abs() < CYCLE_TOLERANCE,
            "V = {v}: continuation {} vs simulation {amplitude}",
            pt.amplitude_psi
        );
        assert!(
            dt.abs() < CYCLE_TOLERANCE,
            "V = {v}: period {} vs simulation {period}",
            pt.period
        );
        amplitudes.push(pt.amplitude_psi);

        // Not Somieski's cycle: the shape of the loads at large slip matters here.
        let somieski = Parameters {
            tyre: TyreKind::SOMIESKI,
            ..p.clone()
        };
        let ds = bifurcation_diagram(&somieski, LOAD, (10.0, v), &Options::default()).unwrap();
        let s_amp = ds.branches[0].points.last().unwrap().amplitude_psi;
        eprintln!("           Somieski's cycle at {v} m/s: {s_amp:.6} rad");
        assert!((s_amp / pt.amplitude_psi - 1.0).abs() > 0.01);
    }
    // Supercritical: the amplitude grows with the speed beyond onset.
    assert!(amplitudes.windows(2).all(|w| w[1] > w[0]), "{amplitudes:?}");
}

// ---------------------------------------------------------------------------------------
// 4. Command line
// ---------------------------------------------------------------------------------------

fn hopf_json(tyre: &str) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(["hopf", "--tyre", tyre, "--json"])
        .output()
        .expect("run shimmy");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).expect("one JSON object")
}

#[test]
fn cli_hopf_for_the_magic_formula_gives_somieskis_onset() {
    let mf = hopf_json("magic-formula");
    let s = hopf_json("somieski");
    assert_eq!(mf["tyre"], "magic-formula");
    let (v_mf, v_s) = (
        mf["hopf_speed"].as_f64().unwrap(),
        s["hopf_speed"].as_f64().unwrap(),
    );
    let (w_mf, w_s) = (mf["omega"].as_f64().unwrap(), s["omega"].as_f64().unwrap());
    eprintln!(
        "shimmy hopf: magic-formula {v_mf} m/s, {w_mf} rad/s; somieski {v_s} m/s, {w_s} rad/s"
    );
    assert!((v_mf - v_s).abs() < 1e-9);
    assert!((w_mf - w_s).abs() < 1e-9 * w_s);
    // The closed form, independent of the code.
    let (v_rh, _) = routh_hurwitz_hopf(&mf_params(&[]), LOAD);
    assert!((v_mf - v_rh).abs() < 1e-6, "{v_mf} vs {v_rh}");
    assert!(mf["criticality"].is_string());
}
