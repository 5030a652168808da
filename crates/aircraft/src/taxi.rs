//! A taxi run of the gear on the aircraft integrated as one system: the monolithic
//! reference a co-simulation of the two FMUs is measured against. The equations are the
//! ones the onset on the aircraft linearises ([`Joined`]); the integrator is the core's
//! Dormand–Prince 8(5,3) step, at the gear's tolerance, with its step size controlled
//! over all eleven states and each step ending on the output grid.
//!
//! What a co-simulation cannot do and this does: the aircraft's yaw acceleration and
//! the gear's loads reach each other within the same instant instead of being held over
//! a communication step. The difference between the two is the co-simulation's coupling
//! error, of first order in the communication step.

use crate::on_aircraft::{Controls, Joined};
use crate::{AircraftParams, FORWARD_SPEED, LATERAL_VELOCITY, STATES, YAW_RATE};
use shimmy_core::integrator::{self, Method};
use shimmy_core::params::{Parameters, TyreKind};
use shimmy_core::tyre::new_tyre;

/// The gear's ψ, ψ̇, y₁, then the aircraft's eight states in their slot order.
pub const TAXI_STATES: usize = 3 + STATES;
const AIRCRAFT: usize = 3;
type TaxiState = [f64; TAXI_STATES];

/// Each state's allowed error is the tolerance times its size, and never less than the
/// tolerance times this floor: the gear's typical sizes in an oscillation (as in its own
/// simulation), a millimetre-per-second, milliradian scale for the airframe's lateral
/// motion, a metre for the distance along the runway and a metre per second for the
/// forward speed.
const ERROR_FLOOR: TaxiState = [
    1e-3, 3e-1, 3e-4, // ψ, ψ̇, y₁
    1e-3, 1e-3, 1e-3, 1.0, 1e-3, 3e-4, 3e-4, 1.0, // v, r, ψ_A, X, Y, y_L, y_R, u
];
const INITIAL_STEP: f64 = 1e-4;
const MAX_ATTEMPTS: u64 = 50_000_000;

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
        let mut names = ["psi", "psiDot", "y1", "", "", "", "", "", "", "", ""];
        names[AIRCRAFT..].copy_from_slice(&[
            "lateralVelocity",
            "yawRate",
            "heading",
            "x",
            "y",
            "mainLeftDeflection",
            "mainRightDeflection",
            "V",
        ]);
        names
    }

    /// Why the run cannot be made, if it cannot.
    pub fn check(&self) -> Result<(), String> {
        self.gear.validate().map_err(|e| e.to_string())?;
        self.aircraft.check()?;
        if self.gear.tyre == TyreKind::VON_SCHLIPPE {
            return Err("the taxi run as one system is for the memoryless tyres (Somieski, Magic Formula): von Schlippe's trace is not yet kept against the swivel point's path".into());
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
        let outputs = (duration / interval).round().max(1.0) as usize;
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
            let t_out = if k == outputs {
                duration
            } else {
                k as f64 * interval
            };
            while t < t_out {
                attempts += 1;
                if attempts > MAX_ATTEMPTS {
                    return Err(format!("no progress at t = {t} s: the run is too stiff"));
                }
                let lands = t + h >= t_out;
                let step = if lands { t_out - t } else { h };
                let result = integrator::step(method, &mut f, t, &x, &k1, step);
                let weights: TaxiState = std::array::from_fn(|i| {
                    let size = x[i].abs().max(result.x_new[i].abs()).max(ERROR_FLOOR[i]);
                    1.0 / (tolerance * size)
                });
                let err = result.error_norm(&weights);
                if !err.is_finite() {
                    return Err(format!("the state is not finite at t = {t} s"));
                }
                let factor = (0.9 * method.step_factor(err.max(1e-10))).clamp(smallest, largest);
                if err <= 1.0 {
                    history.accepted_steps += 1;
                    t = if lands { t_out } else { t + step };
                    x = result.x_new;
                    k1 = result.k_new;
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
        assert!(worst < 1e-7, "{worst}");
        // It oscillates: the comparison is not between two zeros.
        let psi = h.column(0);
        assert!(psi.iter().any(|p| *p < -1e-3), "{psi:?}");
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
