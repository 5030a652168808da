//! The example aircraft (`shimmy-aircraft`) as an FMU of FMI 2.0 and 3.0, the third
//! model of the FMI layer after the nose gear and the test oscillator: its variable
//! table and the binding of the equations to [`fmi_layer::ode::OdeModel`]. No physics
//! here: the equations are `shimmy_aircraft::rates`.
//!
//! Its `airframe` terminal has the gear's member names with the causalities reversed,
//! so that a tool connects the two in one step; in an SSP the connections are the same
//! names.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use fmi_layer::model::{Exponents, ModelInfo, Terminal};
use fmi_layer::ode::{Ode, OdeModel};
use fmi_layer::variables::Variable;
use fmi_layer::Range;
use shimmy_aircraft::{
    gear_drive, rates, AircraftInputs, AircraftParams, FORWARD_SPEED, LATERAL_VELOCITY, STATES,
    YAW_RATE,
};

/// `modelIdentifier` and `modelName`.
pub const MODEL_IDENTIFIER: &str = "TaxiingAircraft";

const D: AircraftParams = AircraftParams::DEFAULT;

const START: Range = Range::closed(-10.0, 10.0);

/// Value references: inputs from 1, outputs from 10, parameters from 100 (0 was the
/// forward speed as an input, before it became a state driven by `acceleration`).
#[rustfmt::skip]
pub static VARIABLES: [Variable; 23] = [
    Variable::input("steeringCommand", 1, 1, Some("rad"), 0.0, Range::closed(-1.0, 1.0), "Nose-wheel steering command, relative to the airframe"),
    Variable::input("FyAirframe", 2, 2, Some("N"), 0.0, Range::closed(-1e7, 1e7), "The nose gear's lateral force on the airframe at its swivel point"),
    Variable::input("MzAirframe", 3, 3, Some("N.m"), 0.0, Range::closed(-1e8, 1e8), "The nose gear's yaw moment on the airframe"),
    Variable::input("acceleration", 4, 0, Some("m/s2"), 0.0, Range::closed(-10.0, 10.0), "Longitudinal acceleration du/dt of the aircraft (prescribed; the aircraft stops at u = 0, it does not reverse)"),
    Variable::output("V", 10, 0, Some("m/s"), "Forward speed u of the aircraft and of the nose gear's swivel point", &[], &["taxiSpeed0"]),
    Variable::output("vLat", 11, 1, Some("m/s"), "Lateral velocity of the swivel point, v + xNose r", &[], &["lateralVelocity0", "yawRate0", "noseGearPosition"]),
    Variable::output("yawRate", 12, 2, Some("rad/s"), "Yaw rate r", &[], &["yawRate0"]),
    Variable::output("Fz", 13, 3, Some("N"), "Static load on the nose wheel", &[], &["mass", "noseGearPosition", "mainGearPosition"]),
    Variable::output("steeringAngle", 14, 4, Some("rad"), "Steering angle at the nose gear's collar (the command)", &["steeringCommand"], &["steeringCommand"]),
    Variable::output("heading", 15, 5, Some("rad"), "Heading from the runway axis", &[], &[]),
    Variable::output("x", 16, 6, Some("m"), "Position along the runway", &[], &[]),
    Variable::output("y", 17, 7, Some("m"), "Lateral deviation from the runway axis, to the left", &[], &[]),
    Variable::output("lateralVelocity", 18, 8, Some("m/s"), "Side-slip velocity v of the CG, body axes", &[], &["lateralVelocity0"]),
    Variable::parameter("mass", 100, 0, Some("kg"), D.mass, Range::closed(100.0, 1e6), "Mass").fixed(),
    Variable::parameter("yawInertia", 101, 1, Some("kg.m2"), D.yaw_inertia, Range::closed(10.0, 1e8), "Yaw moment of inertia about the CG").fixed(),
    Variable::parameter("noseGearPosition", 102, 2, Some("m"), D.nose_gear_position, Range::closed(0.1, 50.0), "Swivel point ahead of the CG").fixed(),
    Variable::parameter("mainGearPosition", 103, 3, Some("m"), D.main_gear_position, Range::closed(-20.0, -0.05), "Main gear axle, behind the CG (negative)").fixed(),
    Variable::parameter("mainCornering", 104, 4, Some("1/rad"), D.main_cornering, Range::closed(0.1, 50.0), "Main tyre side force per unit load and radian of slip").fixed(),
    Variable::parameter("mainRelaxation", 105, 5, Some("m"), D.main_relaxation, Range::closed(0.1, 5.0), "Main tyre relaxation length").fixed(),
    Variable::parameter("minSpeed", 106, 6, Some("m/s"), D.min_speed, Range::closed(0.01, 10.0), "Lowest speed of the tyres' relaxation rate").fixed(),
    Variable::parameter("lateralVelocity0", 107, 7, Some("m/s"), 0.0, START, "Initial side-slip velocity").fixed(),
    Variable::parameter("yawRate0", 108, 8, Some("rad/s"), 0.0, START, "Initial yaw rate").fixed(),
    Variable::parameter("taxiSpeed0", 109, 9, Some("m/s"), 10.0, Range::closed(0.0, 100.0), "Forward speed at the start").fixed(),
];

/// SI base-unit exponents (kg, m, s, A, K, mol, cd, rad).
#[rustfmt::skip]
const UNITS: [(&str, Exponents); 14] = [
    ("s", [0, 0, 1, 0, 0, 0, 0, 0]), ("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0, 0, 0, 0]), ("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    ("m/s3", [0, 1, -3, 0, 0, 0, 0, 0]),
    ("rad", [0, 0, 0, 0, 0, 0, 0, 1]), ("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]),
    ("N", [1, 1, -2, 0, 0, 0, 0, 0]), ("N/s", [1, 1, -3, 0, 0, 0, 0, 0]),
    ("N.m", [1, 2, -2, 0, 0, 0, 0, 0]), ("N.m/s", [1, 2, -3, 0, 0, 0, 0, 0]),
    ("kg", [1, 0, 0, 0, 0, 0, 0, 0]), ("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0]),
    ("1/rad", [0, 0, 0, 0, 0, 0, 0, -1]),
];

const TERMINALS: [Terminal; 1] = [Terminal {
    name: "airframe",
    matching_rule: "bus",
    kind: None,
    description: "The nose gear's attachment: the swivel point's motion and the steering out, the gear's loads in",
    members: &["V", "Fz", "vLat", "yawRate", "steeringAngle", "FyAirframe", "MzAirframe"],
}];

/// The aircraft's parameters from the table's (index order as `VARIABLES`).
fn params(p: &[f64]) -> AircraftParams {
    let at = |i: usize| p.get(i).copied().unwrap_or(f64::NAN);
    AircraftParams {
        mass: at(0),
        yaw_inertia: at(1),
        nose_gear_position: at(2),
        main_gear_position: at(3),
        main_cornering: at(4),
        main_relaxation: at(5),
        min_speed: at(6),
    }
}

fn inputs(u: &[f64]) -> AircraftInputs<f64> {
    let at = |i: usize| u.get(i).copied().unwrap_or(f64::NAN);
    AircraftInputs {
        acceleration: at(0),
        gear_force: at(2),
        gear_moment: at(3),
    }
}

/// The aircraft for the FMI layer.
pub struct Aircraft;

impl OdeModel for Aircraft {
    const STATES: usize = STATES;
    /// RK4 substeps of 1 ms: the fastest mode, a main tyre's relaxation u/σ_m, is at most
    /// 100/0.1 = 1000 /s, which RK4 integrates stably at this step (h·1000 = 1 < 2.78).
    const MAX_STEP: f64 = 1e-3;

    fn info() -> ModelInfo {
        ModelInfo {
            generation_tool: concat!("nose-gear-shimmy ", env!("CARGO_PKG_VERSION")),
            default_experiment: [0.0, 10.0, 1e-6, 1e-3],
            units: &UNITS,
            derivative_units: &[
                ("m/s2", "m/s3"),
                ("rad", "rad/s"),
                ("N", "N/s"),
                ("N.m", "N.m/s"),
            ],
            terminals: &TERMINALS,
            // 2: the forward speed a state (and taxiSpeed0 a parameter).
            state_version: 2,
            ..ModelInfo::new(MODEL_IDENTIFIER, env!("CARGO_PKG_VERSION"), *b"TAX1")
        }
    }

    fn description() -> String {
        "Lateral-directional ground dynamics of a light twin turboprop taxiing: side-slip, yaw, heading, ground path, two main tyres with relaxation".into()
    }

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn initial_state(p: &[f64], _u: &[f64], x: &mut [f64]) {
        x.fill(0.0);
        for (slot, parameter) in [(LATERAL_VELOCITY, 7), (YAW_RATE, 8), (FORWARD_SPEED, 9)] {
            if let (Some(x), Some(&value)) = (x.get_mut(slot), p.get(parameter)) {
                *x = value;
            }
        }
    }

    fn derivatives(p: &[f64], u: &[f64], x: &[f64], dx: &mut [f64]) {
        let (Ok(state), true) = (<[f64; STATES]>::try_from(x), dx.len() == STATES) else {
            dx.fill(f64::NAN);
            return;
        };
        dx.copy_from_slice(&rates(&params(p), &inputs(u), &state));
    }

    fn outputs(p: &[f64], u: &[f64], x: &[f64], y: &mut [f64]) {
        let (Ok(state), true) = (<[f64; STATES]>::try_from(x), y.len() == 9) else {
            y.fill(f64::NAN);
            return;
        };
        let gear = gear_drive(&params(p), &state);
        let steering = u.get(1).copied().unwrap_or(f64::NAN);
        y.copy_from_slice(&[
            gear.speed,
            gear.lateral_velocity,
            gear.yaw_rate,
            gear.load,
            steering,
            state[shimmy_aircraft::HEADING],
            state[shimmy_aircraft::EAST],
            state[shimmy_aircraft::NORTH],
            state[LATERAL_VELOCITY],
        ]);
    }

    fn check(p: &[f64]) -> Result<(), String> {
        params(p).check()
    }
}

fmi_layer::export_fmi2!(Ode<Aircraft>);
fmi_layer::export_fmi3!(Ode<Aircraft>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_starts_from_the_aircrafts_defaults() {
        assert_eq!(D, AircraftParams::default());
        let starts: Vec<f64> = VARIABLES[13..20].iter().map(|v| v.start.unwrap()).collect();
        assert_eq!(params(&starts), AircraftParams::default());
        let names: Vec<&str> = VARIABLES[13..20].iter().map(|v| v.name).collect();
        assert_eq!(names, AircraftParams::NAMES);
    }
}
