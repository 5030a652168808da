//! A damped oscillator `m·x'' + c·x' + k·x = F(t)` as an FMU of FMI 2.0 and 3.0: the
//! whole model (the crate README walks through it).
use fmi_layer::model::{Exponents, ModelInfo};
use fmi_layer::ode::{Ode, OdeModel};
use fmi_layer::variables::Variable;
use fmi_layer::Range;

const FORCE: Range = Range::closed(-1e6, 1e6);
const START: Range = Range::closed(-1e3, 1e3);

/// Value references in table order: the input, the outputs, then the parameters.
#[rustfmt::skip]
static VARIABLES: [Variable; 9] = [
    Variable::input("F", 0, 0, Some("N"), 0.0, FORCE, "External force"),
    Variable::output("x", 1, 0, Some("m"), "Displacement", &[], &["x0"]),
    Variable::output("v", 2, 1, Some("m/s"), "Velocity", &[], &["v0"]),
    Variable::output("a", 3, 2, Some("m/s2"), "Acceleration", &["F"],
                     &["F", "m", "c", "k", "x0", "v0"]),
    Variable::parameter("m", 4, 0, Some("kg"), 1.0, Range::closed(0.1, 1e3), "Mass"),
    Variable::parameter("c", 5, 1, Some("N.s/m"), 0.5, Range::closed(0.0, 100.0), "Damping"),
    Variable::parameter("k", 6, 2, Some("N/m"), 100.0, Range::closed(0.0, 1e4), "Stiffness"),
    Variable::parameter("x0", 7, 3, Some("m"), 0.1, START, "Initial displacement").fixed(),
    Variable::parameter("v0", 8, 4, Some("m/s"), 0.0, START, "Initial velocity").fixed(),
];

/// SI base-unit exponents (kg, m, s, A, K, mol, cd, rad); `s` for FMI 3.0's `time`.
#[rustfmt::skip]
const UNITS: [(&str, Exponents); 9] = [
    ("s", [0, 0, 1, 0, 0, 0, 0, 0]),
    ("m", [0, 1, 0, 0, 0, 0, 0, 0]), ("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    ("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]), ("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    ("N", [1, 1, -2, 0, 0, 0, 0, 0]), ("N/s", [1, 1, -3, 0, 0, 0, 0, 0]),
    ("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0]), ("N/m", [1, 0, -2, 0, 0, 0, 0, 0]),
];

pub struct Oscillator;

impl OdeModel for Oscillator {
    const STATES: usize = 2;
    /// With the parameters' ranges, h·(√(k/m) + c/m) ≤ 0.13: well inside RK4's stability.
    const MAX_STEP: f64 = 1e-4;

    fn info() -> ModelInfo {
        ModelInfo {
            default_experiment: [0.0, 3.0, 1e-6, 1e-2],
            units: &UNITS,
            derivative_units: &[("N", "N/s")],
            ..ModelInfo::new("Oscillator", env!("CARGO_PKG_VERSION"), *b"OSCX")
        }
    }

    fn description() -> String {
        "Damped linear oscillator".into()
    }

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn initial_state(p: &[f64], _u: &[f64], x: &mut [f64]) {
        x.copy_from_slice(&p[3..5]);
    }

    fn derivatives(p: &[f64], u: &[f64], x: &[f64], dx: &mut [f64]) {
        let ([m, c, k], force) = ([p[0], p[1], p[2]], u[0]);
        dx[0] = x[1];
        dx[1] = (force - c * x[1] - k * x[0]) / m;
    }

    fn outputs(p: &[f64], u: &[f64], x: &[f64], y: &mut [f64]) {
        let mut dx = [0.0; 2];
        Self::derivatives(p, u, x, &mut dx);
        y.copy_from_slice(&[x[0], x[1], dx[1]]);
    }
}

fmi_layer::export_fmi2!(Ode<Oscillator>);
fmi_layer::export_fmi3!(Ode<Oscillator>);
