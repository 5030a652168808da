//! A taxi run of the gear on the aircraft integrated as one system: the monolithic
//! reference a co-simulation of the two FMUs is measured against. The equations are the
//! ones the onset on the aircraft linearises ([`Joined`]); the integrator is the core's
//! Dormand–Prince 8(5,3) step, at the gear's tolerance, with its step size controlled
//! over all eleven states (the oscillating ones against one shared magnitude, as the
//! gear's own simulation) and each step ending on the output grid.
//!
//! What a co-simulation cannot do and this does: the aircraft's yaw acceleration and
//! the gear's loads reach each other within the same instant instead of being held over
//! a communication step. The difference between the two is the co-simulation's coupling
//! error, of first order in the communication step.

use crate::on_aircraft::{Controls, Joined};
use crate::{AircraftParams, FORWARD_SPEED, LATERAL_VELOCITY, STATES, YAW_RATE};
use shimmy_core::integrator::{self, Method};
use shimmy_core::params::{Parameters, TyreKind};
use shimmy_core::time_history::sample_count;
use shimmy_core::tyre::new_tyre;

/// The gear's ψ, ψ̇, y₁, then the aircraft's eight states in their slot order.
pub const TAXI_STATES: usize = 3 + STATES;
const AIRCRAFT: usize = 3;
type TaxiState = [f64; TAXI_STATES];

/// The oscillating states (the gear's ψ, ψ̇, y₁ and the aircraft's v, r, y_L, y_R) and
/// their typical sizes in a shimmy oscillation of ψ = 1 mrad (the gear's as in its own
/// simulation; the aircraft's from the taxi run, where v and r oscillate at about 2 % of
/// ψ, in m/s and rad/s; the main tyres' deflections oscillate at 3·10⁻⁵ of ψ but keep a
/// slow part that outlasts a decaying oscillation, so their scale is 3 µm, where they do
/// not set the magnitude the gear's error is measured against).
const OSCILLATING: [(usize, f64); 7] = [
    (0, 1e-3),
    (1, 3e-1),
    (2, 3e-4),
    (AIRCRAFT + LATERAL_VELOCITY, 2e-5),
    (AIRCRAFT + YAW_RATE, 2e-5),
    (AIRCRAFT + crate::LEFT_TYRE, 3e-6),
    (AIRCRAFT + crate::RIGHT_TYRE, 3e-6),
];
/// The states that only integrate the others (heading, position, speed), each against
/// its own size with a floor: their errors do not act back on the oscillation.
const INTEGRATED: [(usize, f64); 4] = [
    (AIRCRAFT + crate::HEADING, 1e-6),
    (AIRCRAFT + crate::EAST, 1.0),
    (AIRCRAFT + crate::NORTH, 1e-6),
    (AIRCRAFT + FORWARD_SPEED, 1.0),
];
/// As in the gear's simulation: the smallest magnitude the oscillating states' error is
/// measured against, far below any disturbance that matters.
const SMALLEST_MAGNITUDE: f64 = 1e-150;
const INITIAL_STEP: f64 = 1e-4;
const MAX_STEP: f64 = 0.05;
const MAX_ATTEMPTS: u64 = 50_000_000;

/// The step's scaled error (accept when ≤ 1). The oscillating states share one magnitude,
/// each in its own scale, with no absolute floor, as the gear's own simulation does: a
/// disturbance decays far below any floor before it grows again above the onset, and a
/// floor would switch the error control off there and leave the result to the output
/// grid. Each group's norm is an RMS over its own states (not diluted by the others').
fn error_norm(result: &integrator::StepResult<TAXI_STATES>, x: &TaxiState, tolerance: f64) -> f64 {
    let size = |i: usize| x[i].abs().max(result.x_new[i].abs());
    let magnitude = OSCILLATING
        .iter()
        .map(|&(i, scale)| size(i) / scale)
        .fold(0.0, f64::max)
        .max(SMALLEST_MAGNITUDE);
    let group = |weights: TaxiState, count: usize| {
        result.error_norm(&weights) * (TAXI_STATES as f64 / count as f64).sqrt()
    };
    let mut oscillating = [0.0; TAXI_STATES];
    for &(i, scale) in &OSCILLATING {
        oscillating[i] = 1.0 / (tolerance * scale * magnitude);
    }
    let mut integrated = [0.0; TAXI_STATES];
    for &(i, floor) in &INTEGRATED {
        integrated[i] = 1.0 / (tolerance * size(i).max(floor));
    }
    group(oscillating, OSCILLATING.len()).max(group(integrated, INTEGRATED.len()))
}

/// A straight taxi run: where it starts and what the pilot does.
#[derive(Debug, Clone, PartialEq)]
pub struct TaxiRun {
    /// The gear (its tyre, structure, ψ₀, ψ̇₀, y₀ and tolerance).
    pub gear: Parameters,
    pub aircraft: AircraftParams,
    /// The forward speed at the start (m/s).
    pub taxi_speed0: f64,
    /// The aircraft's side-slip velocity and yaw rate at the start.
    pub lateral_velocity0: f64,
    pub yaw_rate0: f64,
    pub controls: Controls,
}

/// The run on its output grid: `times[k]` and the states and airframe loads there.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TaxiHistory {
    pub times: Vec<f64>,
    pub states: Vec<TaxiState>,
    /// FyAirframe and MzAirframe.
    pub loads: Vec<[f64; 2]>,
    pub accepted_steps: u64,
    pub rejected_steps: u64,
}

impl TaxiHistory {
    /// One state's values over the run (an index of [`TaxiRun::state_names`]).
    pub fn column(&self, index: usize) -> Vec<f64> {
        self.states.iter().map(|x| x[index]).collect()
    }
}

impl TaxiRun {
    /// The names of the states, as the FMUs call them where they output them.
    pub fn state_names() -> [&'static str; TAXI_STATES] {
        [
            "psi",
            "psiDot",
            "y1",
            "lateralVelocity",
            "yawRate",
            "heading",
            "x",
            "y",
            "mainLeftDeflection",
            "mainRightDeflection",
            "V",
        ]
    }

    /// Why the run cannot be made, if it cannot.
    pub fn check(&self) -> Result<(), String> {
        self.gear.validate().map_err(|e| e.to_string())?;
        self.aircraft.check()?;
        if self.gear.tyre == TyreKind::VON_SCHLIPPE {
            return Err("the taxi run as one system is for the memoryless tyres (Somieski, Magic Formula): von Schlippe's delay on a moving airframe is kept by the gear's own simulation, not by the joined equations (co-simulate the two FMUs for it, examples/taxi)".into());
        }
        let finite = [
            ("taxi speed", self.taxi_speed0),
            ("initial lateral velocity", self.lateral_velocity0),
            ("initial yaw rate", self.yaw_rate0),
            ("acceleration", self.controls.acceleration),
            ("steering angle", self.controls.steering),
        ];
        for (name, value) in finite {
            if !value.is_finite() {
                return Err(format!("the {name} must be finite, got {value}"));
            }
        }
        if self.taxi_speed0 < 0.0 {
            return Err(format!(
                "the taxi speed must be ≥ 0 m/s, got {}",
                self.taxi_speed0
            ));
        }
        Ok(())
    }

    fn initial_state(&self) -> TaxiState {
        let mut x = [0.0; TAXI_STATES];
        (x[0], x[1], x[2]) = (self.gear.psi0, self.gear.psi_dot0, self.gear.y0);
        x[AIRCRAFT + LATERAL_VELOCITY] = self.lateral_velocity0;
        x[AIRCRAFT + YAW_RATE] = self.yaw_rate0;
        x[AIRCRAFT + FORWARD_SPEED] = self.taxi_speed0;
        x
    }

    /// Integrates the run for `duration` seconds, keeping the state every `interval`.
    pub fn simulate(&self, duration: f64, interval: f64) -> Result<TaxiHistory, String> {
        self.check()?;
        if !(duration.is_finite() && duration > 0.0 && interval.is_finite() && interval > 0.0) {
            return Err(format!(
                "duration and output interval must be finite and > 0, got {duration} and {interval}"
            ));
        }
        let tyre = new_tyre(&self.gear);
        let joined = Joined {
            gear: &self.gear,
            tyre: tyre.as_ref(),
            aircraft: &self.aircraft,
        };
        let controls = self.controls;
        let split = |x: &TaxiState| {
            let gear = [x[0], x[1], x[2]];
            let aircraft: [f64; STATES] = std::array::from_fn(|i| x[AIRCRAFT + i]);
            (gear, aircraft)
        };
        let evaluate = |x: &TaxiState| {
            let (gear, aircraft) = split(x);
            joined.rates(&controls, &gear, &aircraft)
        };
        let mut f = |_t: f64, x: &TaxiState| -> TaxiState {
            let (dg, da, _) = evaluate(x);
            let mut dx = [0.0; TAXI_STATES];
            dx[..AIRCRAFT].copy_from_slice(&dg);
            dx[AIRCRAFT..].copy_from_slice(&da);
            dx
        };
        let method = Method::DormandPrince853;
        let (smallest, largest) = method.step_factor_limits();
        let tolerance = self.gear.tolerance;
        // The grid of `shimmy simulate`: t = k·interval up to the duration.
        let outputs = sample_count(duration, interval) - 1;
        let mut history = TaxiHistory::default();
        let record = |history: &mut TaxiHistory, t: f64, x: &TaxiState| {
            let (_, _, loads) = evaluate(x);
            history.times.push(t);
            history.states.push(*x);
            history.loads.push([loads.force, loads.moment]);
        };
        let (mut t, mut x) = (0.0, self.initial_state());
        record(&mut history, t, &x);
        let mut k1 = f(t, &x);
        let mut h = INITIAL_STEP;
        let mut attempts = 0u64;
        for k in 1..=outputs {
            let t_out = k as f64 * interval;
            while t < t_out {
                attempts += 1;
                if attempts > MAX_ATTEMPTS {
                    return Err(format!("no progress at t = {t} s: the run is too stiff"));
                }
                h = h.min(MAX_STEP);
                let lands = t + h >= t_out;
                let step = if lands { t_out - t } else { h };
                let result = integrator::step(method, &mut f, t, &x, &k1, step);
                let err = error_norm(&result, &x, tolerance);
                if !err.is_finite() {
                    return Err(format!("the state is not finite at t = {t} s"));
                }
                let factor = (0.9 * method.step_factor(err.max(1e-10))).clamp(smallest, largest);
                if err <= 1.0 {
                    history.accepted_steps += 1;
                    t = if lands { t_out } else { t + step };
                    x = result.x_new;
                    k1 = result.k_new;
                    // Braking to a stop: the step that crosses u = 0 ends at rest (the
                    // equations hold u there), not a little backwards.
                    if x[AIRCRAFT + FORWARD_SPEED] < 0.0 {
                        x[AIRCRAFT + FORWARD_SPEED] = 0.0;
                        k1 = f(t, &x);
                    }
                    // A step cut short to land on the grid does not shrink the next.
                    h = if lands {
                        h.max(step * factor)
                    } else {
                        step * factor
                    };
                } else {
                    history.rejected_steps += 1;
                    h = step * factor.min(1.0);
                }
            }
            record(&mut history, t, &x);
        }
        Ok(history)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shimmy_core::model::Inputs;
    use shimmy_core::simulation::Simulation;

    fn run(psi0: f64) -> TaxiRun {
        let gear = Parameters {
            psi0,
            ..Parameters::default()
        };
        TaxiRun {
            gear,
            aircraft: AircraftParams::default(),
            taxi_speed0: 20.0,
            lateral_velocity0: 0.0,
            yaw_rate0: 0.0,
            controls: Controls::default(),
        }
    }

    /// Straight, undisturbed and unsteered, the aircraft rolls along the runway axis at
    /// its speed and nothing else moves.
    #[test]
    fn an_undisturbed_run_stays_on_the_runway_axis() {
        let h = run(0.0).simulate(2.0, 0.5).unwrap();
        let last = h.states.last().unwrap();
        for (i, name) in TaxiRun::state_names().iter().enumerate() {
            let expected = match *name {
                "x" => 40.0,
                "V" => 20.0,
                _ => 0.0,
            };
            assert!((last[i] - expected).abs() < 1e-9, "{name}: {}", last[i]);
        }
        assert_eq!(h.times.len(), 5);
    }

    /// An aircraft of enormous mass and yaw inertia does not move under the gear's loads:
    /// the gear on it is the gear on the rigid mount, and the run must give the core's
    /// own simulation of the gear alone (its kink-landing integrator) to the tolerance.
    /// (The main gear moved next to the CG keeps the nose load a nose load.)
    #[test]
    fn on_an_immovable_aircraft_the_gear_runs_as_on_a_rigid_mount() {
        let mut taxi = run(0.01);
        taxi.aircraft.mass *= 1e12;
        taxi.aircraft.yaw_inertia *= 1e12;
        taxi.aircraft.main_gear_position *= 1e-12;
        assert!((taxi.aircraft.nose_load() / 1e4 - 1.0).abs() < 0.2);
        let h = taxi.simulate(1.0, 0.01).unwrap();
        let load = taxi.aircraft.nose_load();
        let mut gear =
            Simulation::new(taxi.gear.clone(), Inputs::constant(20.0, load), 0.0).unwrap();
        let mut worst: f64 = 0.0;
        for (t, x) in h.times.iter().zip(&h.states).skip(1) {
            gear.advance_to(*t).unwrap();
            worst = worst.max((gear.state()[0] - x[0]).abs());
        }
        assert!(worst < 1e-8, "{worst}");
        // It oscillates: the comparison is not between two zeros.
        let psi = h.column(0);
        assert!(psi.iter().any(|p| *p < -1e-3), "{psi:?}");
    }

    /// The result does not depend on the output grid: through the onset the disturbance
    /// decays to 1e-46 rad before it grows into the shimmy, and the error control must
    /// hold all the way down (with an absolute floor the run on a 20 ms grid came out
    /// 160 times smaller at 40 s, and its shimmy a second late).
    #[test]
    fn the_run_through_the_onset_does_not_depend_on_the_output_grid() {
        let mut taxi = run((0.5f64).to_radians());
        (taxi.taxi_speed0, taxi.controls.acceleration) = (10.0, 1.0 / 3.0);
        let fine = taxi.simulate(60.0, 0.002).unwrap();
        let coarse = taxi.simulate(60.0, 0.02).unwrap();
        for t in [40.0, 57.5] {
            let (i, j) = ((t / 0.002) as usize, (t / 0.02) as usize);
            assert_eq!(fine.times[i], coarse.times[j]);
            let (a, b) = (fine.states[i][0], coarse.states[j][0]);
            assert!((a - b).abs() <= 1e-6 * a.abs(), "t = {t}: {a} vs {b}");
        }
        let psi = coarse.column(0);
        assert!(psi[(40.0 / 0.02) as usize].abs() < 1e-40);
        assert!(psi[(57.5 / 0.02) as usize].abs() > 0.1);
    }

    /// Braking to a stop ends at rest, not a little backwards (the gear takes V ≥ 0).
    #[test]
    fn braking_to_a_stop_ends_at_rest() {
        let mut taxi = run(0.0);
        (taxi.taxi_speed0, taxi.controls.acceleration) = (5.0, -5.0);
        let h = taxi.simulate(2.0, 0.1).unwrap();
        let v = h.column(AIRCRAFT + FORWARD_SPEED);
        assert!(v.iter().all(|&u| u >= 0.0), "{v:?}");
        assert_eq!(*v.last().unwrap(), 0.0);
        // Stopped after 1 s: 2.5 m travelled.
        let x = h.column(AIRCRAFT + crate::EAST);
        assert!((x.last().unwrap() - 2.5).abs() < 1e-9, "{x:?}");
    }

    #[test]
    fn von_schlippe_and_bad_values_are_refused_by_name() {
        let mut taxi = run(0.0);
        taxi.gear.tyre = TyreKind::VON_SCHLIPPE;
        assert!(taxi
            .simulate(1.0, 0.1)
            .unwrap_err()
            .contains("von Schlippe"));
        let mut taxi = run(0.0);
        taxi.controls.acceleration = f64::NAN;
        assert!(taxi
            .simulate(1.0, 0.1)
            .unwrap_err()
            .contains("acceleration"));
        assert!(run(0.0).simulate(-1.0, 0.1).is_err());
    }
}
