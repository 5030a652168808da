//! The gear on a moving airframe: the checks the coupling equations must pass, each with
//! its expected values worked out by hand from
//!
//! ```text
//! I_z (ψ̈ + ṙ) + c (ψ̇ − δ̇) + k(ψ − δ) = M_s + M_d + T_s,  M_d = −(κ/V) a² c_Fα F_z (ψ̇ + r)
//! ẏ₁ = V ψ − v_P + (e − a)(ψ̇ + r) − (V/σ) y₁
//! ```
//!
//! and, for von Schlippe's stretched string, its trace kept on the ground while the gear
//! frame moves over it: the rear point meets, 2a of travel after the front point laid
//! it, the trace shifted across the frame by the ground's drift under the front contact,
//! D = ∫ (v_P − (e − a) r) dt (docs/model.md, "von Schlippe on a moving airframe").

use shimmy_core::codec::{Reader, Writer};
use shimmy_core::model::{Coupling, Inputs, Ramp, PSI, PSI_DOT, Y1};
use shimmy_core::params::{Kinematics, Parameters, TyreKind};
use shimmy_core::simulation::Simulation;

const V: f64 = 30.0;
const FZ: f64 = 9000.0;

/// Every tyre of the registry but von Schlippe (Somieski and the Magic Formula today).
fn memoryless() -> Vec<TyreKind> {
    TyreKind::all()
        .filter(|&t| t != TyreKind::VON_SCHLIPPE)
        .collect()
}

fn coupled(p: Parameters, load: f64, coupling: Coupling) -> Simulation {
    let mut inputs = Inputs::constant(V, load);
    inputs.coupling = coupling;
    Simulation::new(p, inputs, 0.0).unwrap()
}

/// The gear held at ψ = δ by a structure far stiffer than the tyre: the tyre's moment
/// (of order 10³ N·m) then twists it by 10⁻⁹ rad.
fn held(tyre: TyreKind, psi: f64) -> Parameters {
    Parameters {
        tyre,
        psi0: psi,
        psi_dot0: 0.0,
        y0: 0.0,
        b1: 1e12,
        b2: 0.0,
        b3: 0.0,
        c: 1e7,
        tolerance: 1e-10,
        ..Parameters::default()
    }
}

#[test]
fn all_coupling_inputs_zero_is_the_gear_on_fixed_ground_to_the_bit() {
    for tyre in TyreKind::all() {
        let p = Parameters {
            tyre,
            ..Parameters::default()
        };
        let mut plain = Simulation::new(p.clone(), Inputs::constant(V, FZ), 0.0).unwrap();
        let mut zero = coupled(p, FZ, Coupling::default());
        // Set explicitly mid-run too, as an importer that writes zeros every step does.
        for k in 1..=200 {
            let t = k as f64 * 5e-3;
            zero.set_coupling(Coupling::default());
            plain.advance_to(t).unwrap();
            zero.advance_to(t).unwrap();
            let (a, b) = (plain.outputs().in_order(), zero.outputs().in_order());
            let bits = |o: [f64; 12]| o.map(f64::to_bits);
            assert_eq!(bits(a), bits(b), "{tyre:?} at t = {t}");
        }
    }
}

#[test]
fn side_slip_gives_the_loads_of_a_wheel_yawed_by_minus_v_over_speed() {
    let side_slip = 0.3; // m/s: a yaw of -0.01 rad at 30 m/s, inside Somieski's linear range
    for tyre in memoryless() {
        let slipping = Coupling {
            lateral_velocity: Ramp::held(side_slip),
            ..Coupling::default()
        };
        let mut a = coupled(held(tyre, 0.0), FZ, slipping);
        let yaw = -side_slip / V;
        let steered = Coupling {
            steering_angle: Ramp::held(yaw),
            ..Coupling::default()
        };
        let mut b = coupled(held(tyre, yaw), FZ, steered);
        // σ/V = 10 ms: after 0.5 s the deflection has settled to e^-50.
        a.advance_to(0.5).unwrap();
        b.advance_to(0.5).unwrap();
        let (oa, ob) = (a.outputs(), b.outputs());
        // Steady ẏ₁ = 0 at ψ̇ = 0: y₁ = σ (ψ − v_P/V), the slip angle α = ψ − v_P/V; ψ is
        // the stiff structure's twist M_s/k, about 2·10⁻¹⁰ rad.
        let sigma = Parameters::default().sigma;
        assert!(oa.psi.abs() < 1e-9, "{tyre:?}: psi {}", oa.psi);
        let steady = sigma * (oa.psi - side_slip / V);
        assert!(
            (oa.y - steady).abs() < 1e-9 * steady.abs(),
            "{tyre:?}: y {} against {steady}",
            oa.y
        );
        for (what, x, y) in [("Fy", oa.fy, ob.fy), ("Mz", oa.mz, ob.mz)] {
            assert!(
                (x - y).abs() <= 1e-7 * y.abs(),
                "{tyre:?} {what}: {x} against {y}"
            );
        }
        if tyre == TyreKind::SOMIESKI {
            // Linear range: F_y = c_Fα F_z α = 20 · 9000 · (−0.01) = −1800 N.
            let p = Parameters::default();
            let expected = p.c_f_alpha * FZ * yaw;
            assert!((expected + 1800.0).abs() < 1e-9);
            assert!((oa.fy - expected).abs() < 1e-6 * 1800.0, "Fy {}", oa.fy);
        }
    }
}

#[test]
fn the_kinematic_turn_leaves_the_tyre_undeflected() {
    let p0 = Parameters::default();
    let (side_slip, yaw_rate) = (0.4, 0.2);
    // ψ = (v_P − (e − a) r)/V makes ẏ₁ = 0 at y₁ = 0; the tyre damping moment of the turn,
    // M_d = −(κ/V) a² c_Fα F_z r, is balanced by T_s, so the gear stays at ψ = δ.
    let psi = (side_slip - (p0.e - p0.a) * yaw_rate) / V;
    let torque = p0.kappa / V * p0.a * p0.a * p0.c_f_alpha * FZ * yaw_rate;
    assert!((torque - 1.8).abs() < 1e-12, "T_s = {torque}");
    for tyre in memoryless() {
        let p = Parameters {
            tyre,
            psi0: psi,
            psi_dot0: 0.0,
            y0: 0.0,
            ..Parameters::default()
        };
        let turn = Coupling {
            lateral_velocity: Ramp::held(side_slip),
            yaw_rate: Ramp::held(yaw_rate),
            steering_angle: Ramp::held(psi),
            steering_torque: Ramp::held(torque),
        };
        let mut sim = coupled(p, FZ, turn);
        for k in 1..=100 {
            sim.advance_to(k as f64 * 0.02).unwrap();
            let x = sim.state();
            assert!(x[Y1].abs() < 1e-12, "{tyre:?}: y1 = {:e}", x[Y1]);
            assert!(
                (x[PSI] - psi).abs() < 1e-12,
                "{tyre:?}: psi - delta = {:e}",
                x[PSI] - psi
            );
            assert!(
                x[PSI_DOT].abs() < 1e-10,
                "{tyre:?}: psiDot = {:e}",
                x[PSI_DOT]
            );
            assert!(
                sim.outputs().fy.abs() < 1e-6,
                "{tyre:?}: Fy = {}",
                sim.outputs().fy
            );
        }
    }
}

/// With the tyre unloaded the gear's only links are the structure and the steering
/// torque, whose reactions the airframe receives as `MzAirframe`: for a rigid airframe
/// of yaw inertia I_A driven by it (I_A ṙ = MzAirframe) the total yaw momentum
/// H = I_A r + I_z (ψ̇ + r) has dH/dt = MzAirframe + I_z (ψ̈ + ṙ), which the equations
/// make 0 whatever δ, δ̇, T_s, r and ṙ are. Checked at random states and inputs.
#[test]
fn internal_torques_cancel_with_the_tyre_unloaded() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = |lo: f64, hi: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for tyre in memoryless() {
        for _ in 0..200 {
            let p = Parameters {
                tyre,
                psi0: uniform(-0.3, 0.3),
                psi_dot0: uniform(-5.0, 5.0),
                y0: uniform(-0.05, 0.05),
                ..Parameters::default()
            };
            let coupling = Coupling {
                lateral_velocity: Ramp {
                    value: uniform(-2.0, 2.0),
                    rate: uniform(-1.0, 1.0),
                },
                yaw_rate: Ramp {
                    value: uniform(-1.0, 1.0),
                    rate: uniform(-3.0, 3.0),
                },
                steering_angle: Ramp {
                    value: uniform(-0.5, 0.5),
                    rate: uniform(-2.0, 2.0),
                },
                steering_torque: Ramp {
                    value: uniform(-500.0, 500.0),
                    rate: uniform(-50.0, 50.0),
                },
            };
            let sim = coupled(p.clone(), 0.0, coupling);
            let psi_ddot = sim.snapshot().derivative[PSI_DOT];
            let moment = sim.outputs().mz_airframe;
            let momentum_rate = moment + p.iz * (psi_ddot + coupling.yaw_rate.rate);
            let scale = moment.abs() + p.iz * psi_ddot.abs();
            assert!(
                momentum_rate.abs() <= 1e-13 * scale,
                "{tyre:?}: dH/dt = {momentum_rate:e} against {scale:e}"
            );
        }
    }
}

/// The airframe loads are the side force turned through ψ: at a yaw of 90° it all acts
/// along the airframe's longitudinal axis, backwards for a positive side force.
#[test]
fn the_airframe_forces_are_the_side_force_turned_through_psi() {
    for psi in [0.0, 0.2, -0.7, std::f64::consts::FRAC_PI_2] {
        let p = Parameters {
            psi0: psi,
            y0: 0.01,
            ..Parameters::default()
        };
        let o = Simulation::new(p, Inputs::constant(V, FZ), 0.0)
            .unwrap()
            .outputs();
        assert!((o.fx_airframe + o.fy * psi.sin()).abs() <= 1e-12 * o.fy.abs());
        assert!((o.fy_airframe - o.fy * psi.cos()).abs() <= 1e-12 * o.fy.abs());
        let (fx, fy) = (o.fx_airframe, o.fy_airframe);
        assert!(((fx * fx + fy * fy).sqrt() - o.fy.abs()).abs() <= 1e-12 * o.fy.abs());
    }
}

/// A jump of the airframe's yaw rate Δr and of the steering angle Δδ between two steps
/// (a master holding its inputs, no derivatives) is an impulse in the yaw equation:
/// integrated across it, I_z (Δψ̇ + Δr) = c Δδ. ψ and y₁ do not jump.
#[test]
fn a_jump_of_the_yaw_rate_or_the_steering_keeps_the_wheels_momentum() {
    for tyre in TyreKind::all() {
        let p = Parameters {
            tyre,
            psi0: 0.01,
            ..Parameters::default()
        };
        let (c, iz) = (p.c, p.iz);
        let mut sim = coupled(p, FZ, Coupling::default());
        sim.advance_to(0.013).unwrap();
        let before = sim.state();
        let jumped = Coupling {
            yaw_rate: Ramp {
                value: 0.2,
                rate: 0.0,
            },
            steering_angle: Ramp {
                value: 0.05,
                rate: 0.0,
            },
            ..Coupling::default()
        };
        sim.set_coupling(jumped);
        let after = sim.state();
        let expected = before[PSI_DOT] - 0.2 + c * 0.05 / iz;
        assert!(
            (after[PSI_DOT] - expected).abs() <= 1e-15 * expected.abs().max(1.0),
            "{tyre:?}: {} vs {expected}",
            after[PSI_DOT]
        );
        assert_eq!(after[PSI], before[PSI]);
        assert_eq!(after[Y1], before[Y1]);
        // Setting the same values again is no jump.
        sim.set_coupling(jumped);
        assert_eq!(sim.state(), after);
    }
}

/// An airframe yawing at r(t) = r₁ sin(ω t), given to the gear as a master would (the
/// value at each communication point, held, no derivative), converges at first order
/// in the step to the gear given r continuous (ramps through the values at the ends of
/// each step, 16 per step of 0.1 ms, their slopes the derivative): without the jumps'
/// impulse it would converge to a gear that never feels ṙ.
#[test]
fn a_held_yaw_rate_converges_to_the_exact_one_at_first_order() {
    let p = Parameters {
        psi0: 0.0,
        ..Parameters::default()
    };
    let (r1, omega) = (0.05, 2.0 * std::f64::consts::PI * 5.0);
    let r = |t: f64| r1 * (omega * t).sin();
    let end = 0.4;
    let run = |h: f64, exact: bool| -> f64 {
        let mut sim = coupled(p.clone(), FZ, Coupling::default());
        let n = (end / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            // Exact: the input as a ramp through both ends of the step, refined 16-fold.
            let substeps = if exact { 16 } else { 1 };
            for j in 0..substeps {
                let t0 = t + h * j as f64 / substeps as f64;
                let t1 = t0 + h / substeps as f64;
                let rate = if exact {
                    (r(t1) - r(t0)) / (t1 - t0)
                } else {
                    0.0
                };
                sim.set_coupling(Coupling {
                    yaw_rate: Ramp { value: r(t0), rate },
                    ..Coupling::default()
                });
                sim.advance_to(t1).unwrap();
            }
        }
        sim.state()[PSI]
    };
    let reference = run(1e-4, true);
    let errors: Vec<f64> = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&h| (run(h, false) - reference).abs())
        .collect();
    assert!(
        reference.abs() > 1e-4,
        "the airframe turns the gear: {reference}"
    );
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((1.6..2.6).contains(&ratio), "{errors:?}");
    }
}

/// von Schlippe's load gains, F_y = g_f (y₁ + y₂) and M_z = g_m (y₁ − y₂), from the
/// string's parameters (docs/model.md).
fn string_gains(p: &Parameters) -> (f64, f64) {
    (
        p.cvs * (p.a + p.sigma),
        p.cvs * (p.a * p.a / 3.0 + p.sigma * (p.a + p.sigma)),
    )
}

fn von_schlippe(kinematics: Kinematics, base: Parameters) -> Parameters {
    Parameters {
        tyre: TyreKind::VON_SCHLIPPE,
        kinematics,
        ..base
    }
}

/// Side-slip at v_P with the gear held at ψ = 0: the front deflection settles at
/// y₁ = −σβ (β = v_P/V), and the trace it lays drifts across the frame by 2aβ before the
/// rear point meets it, so y₂ = −(σ + 2a)β whatever the sign convention (at ψ = 0 the
/// conventions agree). With the consistent signs that is a wheel yawed by −β on fixed
/// ground (y₂ = y₁ + 2aψ); the published signs' yawed wheel has y₂ = y₁ − 2aψ =
/// −(σ − 2a)β instead, so with them a side-slipping gear is not a yawed one.
#[test]
fn von_schlippe_side_slip_drifts_the_trace_by_two_a_beta() {
    let side_slip = 0.3;
    let beta = side_slip / V;
    for kinematics in [Kinematics::AsPublished, Kinematics::Consistent] {
        let p = von_schlippe(kinematics, held(TyreKind::VON_SCHLIPPE, 0.0));
        let (gain_f, gain_m) = string_gains(&p);
        let (y1, y2) = (-p.sigma * beta, -(p.sigma + 2.0 * p.a) * beta);
        let slipping = Coupling {
            lateral_velocity: Ramp::held(side_slip),
            ..Coupling::default()
        };
        let mut a = coupled(p.clone(), FZ, slipping);
        // σ/V = 10 ms: settled to e⁻²⁰ after 0.2 s.
        a.advance_to(0.2).unwrap();
        let o = a.outputs();
        // The structure's twist (M_s/k ≈ 10⁻⁹ rad) moves y₂ by 2a·10⁻⁹ at most.
        let tol = 1e-6;
        let (fy, mz) = (gain_f * (y1 + y2), gain_m * (y1 - y2));
        assert!(
            (o.fy - fy).abs() <= tol * fy.abs(),
            "{kinematics:?}: Fy {} against {fy}",
            o.fy
        );
        assert!(
            (o.mz - mz).abs() <= tol * mz.abs(),
            "{kinematics:?}: Mz {} against {mz}",
            o.mz
        );

        let yawed = -beta;
        let steered = Coupling {
            steering_angle: Ramp::held(yawed),
            ..Coupling::default()
        };
        let mut b = coupled(
            von_schlippe(kinematics, held(TyreKind::VON_SCHLIPPE, yawed)),
            FZ,
            steered,
        );
        b.advance_to(0.2).unwrap();
        let sign = match kinematics {
            Kinematics::Consistent => 1.0,
            Kinematics::AsPublished => -1.0,
        };
        let y2_yawed = y1 + sign * 2.0 * p.a * yawed;
        let fy_yawed = gain_f * (y1 + y2_yawed);
        assert!(
            (b.outputs().fy - fy_yawed).abs() <= tol * fy_yawed.abs(),
            "{kinematics:?}: yawed wheel Fy {} against {fy_yawed}",
            b.outputs().fy
        );
        if kinematics == Kinematics::Consistent {
            assert!((o.fy - b.outputs().fy).abs() <= tol * fy.abs());
            assert!((o.mz - b.outputs().mz).abs() <= tol * mz.abs());
        }
    }
}

/// A wheel rolling without slip on a steady turn: the airframe yaws at r, the swivel
/// side-slips at v_P, and the gear is held at the kinematic-turn yaw
/// ψ = (v_P − (e − a) r)/V, where the front contact moves along the wheel's heading
/// (y₁ = 0). The ground under it drifts across the frame at v_P − (e − a) r = Vψ, so over
/// the 2a of travel to the rear point the trace moves by 2aψ: exactly what the wheel line
/// turns the rear point by with the consistent signs (y₂ = Y₂ + ψ(e + a)), which leaves
/// y₂ = 0 and the tyre unloaded. With the published signs the wheel line moves the other
/// way and y₂ = −4aψ. The caster is 0.3 m here so that the yaw rate's lever e − a is not 0.
#[test]
fn von_schlippe_rolls_a_steady_turn_undeflected_with_the_consistent_signs() {
    let (side_slip, yaw_rate) = (0.4, 0.2);
    for kinematics in [Kinematics::Consistent, Kinematics::AsPublished] {
        let base = Parameters {
            e: 0.3,
            ..held(TyreKind::VON_SCHLIPPE, 0.0)
        };
        let lever = base.e - base.a;
        let psi = (side_slip - lever * yaw_rate) / V;
        assert!((psi - 0.012).abs() < 1e-15);
        let p = von_schlippe(kinematics, Parameters { psi0: psi, ..base });
        let torque = p.kappa / V * p.a * p.a * p.c_f_alpha * FZ * yaw_rate;
        let turn = Coupling {
            lateral_velocity: Ramp::held(side_slip),
            yaw_rate: Ramp::held(yaw_rate),
            steering_angle: Ramp::held(psi),
            steering_torque: Ramp::held(torque),
        };
        let mut sim = coupled(p.clone(), FZ, turn);
        let (gain_f, gain_m) = string_gains(&p);
        // What the published signs leave at the rear, and the scale of the loads.
        let y2_published = -4.0 * p.a * psi;
        let scale = gain_f * y2_published.abs();
        // After the first 2a of travel (6.7 ms) the rear point reads the trace laid
        // in the turn.
        for k in 1..=10 {
            sim.advance_to(k as f64 * 0.01).unwrap();
            let o = sim.outputs();
            assert!(o.y.abs() < 1e-9, "{kinematics:?}: y1 = {:e}", o.y);
            let (fy, mz) = match kinematics {
                Kinematics::Consistent => (0.0, 0.0),
                Kinematics::AsPublished => (gain_f * y2_published, -gain_m * y2_published),
            };
            assert!(
                (o.fy - fy).abs() < 1e-6 * scale,
                "{kinematics:?}: Fy {} against {fy}",
                o.fy
            );
            assert!(
                (o.mz - mz).abs() < 1e-6 * scale,
                "{kinematics:?}: Mz {} against {mz}",
                o.mz
            );
        }
    }
}

/// The ground's drift is the inputs' integral, carried by the simulation: the same
/// coupling ramps given once, or given again at every millisecond from where they have
/// got to (as an importer that evaluates them itself), drive the same von Schlippe run
/// to rounding, and a state saved and read back mid-run continues it to the bit.
#[test]
fn von_schlippe_keeps_the_drift_across_input_changes_and_saved_states() {
    let p = Parameters {
        tyre: TyreKind::VON_SCHLIPPE,
        kinematics: Kinematics::Consistent,
        e: 0.3,
        psi0: 0.01,
        ..Parameters::default()
    };
    let ramps = Coupling {
        lateral_velocity: Ramp {
            value: 0.2,
            rate: 0.5,
        },
        yaw_rate: Ramp {
            value: -0.1,
            rate: 0.4,
        },
        ..Coupling::default()
    };
    let mut once = coupled(p.clone(), FZ, ramps);
    let mut again = coupled(p, FZ, ramps);
    let mut saved: Option<Simulation> = None;
    for k in 1..=600 {
        let t = k as f64 * 1e-3;
        once.advance_to(t).unwrap();
        again.advance_to(t).unwrap();
        again.set_coupling(ramps.rebased(t));
        if let Some(restored) = saved.as_mut() {
            restored.advance_to(t).unwrap();
            restored.set_coupling(ramps.rebased(t));
            assert_eq!(
                restored.outputs().in_order().map(f64::to_bits),
                again.outputs().in_order().map(f64::to_bits),
                "at {t}"
            );
        }
        // `again` holds a drift of its own by now (its inputs were set again at every
        // step), which the saved state must carry.
        if k == 300 {
            let mut w = Writer::new();
            again.write_state(&mut w);
            saved = Some(Simulation::read_state(&mut Reader::new(&w.bytes)).unwrap());
        }
    }
    let (a, b) = (once.outputs(), again.outputs());
    // A drift of 0.3 m by now: losing it would move y₂ by metres.
    for (what, x, y) in [
        ("psi", a.psi, b.psi),
        ("Fy", a.fy, b.fy),
        ("Mz", a.mz, b.mz),
    ] {
        assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(1e-3),
            "{what}: {x} against {y}"
        );
    }
}

/// The drift is made with the caster of the moment: a steady turn rolled without slip,
/// then the caster changed (and the gear steered to the new kinematic-turn yaw) goes on
/// rolling without slip once the rear point meets the trace laid after the change. A
/// drift kept at the old lever would leave y₂ = 2a Δe r/V (0.13 mm here, F_y ≈ 66 N).
#[test]
fn von_schlippe_takes_a_changed_caster_into_the_drift() {
    let (side_slip, yaw_rate) = (0.4, 0.2);
    let base = Parameters {
        e: 0.3,
        ..held(TyreKind::VON_SCHLIPPE, 0.0)
    };
    let kinematic_yaw = |e: f64| (side_slip - (e - base.a) * yaw_rate) / V;
    let p = von_schlippe(
        Kinematics::Consistent,
        Parameters {
            psi0: kinematic_yaw(0.3),
            ..base
        },
    );
    let torque = p.kappa / V * p.a * p.a * p.c_f_alpha * FZ * yaw_rate;
    let turn = |e: f64| Coupling {
        lateral_velocity: Ramp::held(side_slip),
        yaw_rate: Ramp::held(yaw_rate),
        steering_angle: Ramp::held(kinematic_yaw(e)),
        steering_torque: Ramp::held(torque),
    };
    let mut sim = coupled(p.clone(), FZ, turn(0.3));
    sim.advance_to(0.05).unwrap();
    assert!(sim.outputs().fy.abs() < 1e-3, "{}", sim.outputs().fy);
    sim.set_params(Parameters { e: 0.2, ..p }).unwrap();
    sim.set_coupling(turn(0.2));
    sim.advance_to(0.3).unwrap();
    let (gain_f, _) = string_gains(&p);
    let old_lever_error = gain_f * 2.0 * p.a * 0.1 * yaw_rate / V;
    assert!(old_lever_error > 60.0);
    let fy = sim.outputs().fy;
    assert!(
        fy.abs() < 1e-6 * old_lever_error,
        "Fy {fy} (old lever: {old_lever_error})"
    );
}
