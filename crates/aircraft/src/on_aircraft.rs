//! The nose gear on the aircraft as one system, for the onset analysis of the core
//! ([`shimmy_core::hopf`]): the gear's equations (`model::rates`, coupled) and the
//! aircraft's ([`crate::rates`]), joined at the swivel point as the two FMUs are joined
//! in a co-simulation, with nothing written a second time.
//!
//! States: ψ, ψ̇, y₁ of the gear, then v, r, y_L, y_R of the aircraft (seven). The
//! heading and the ground position do not act back on the rest (they only integrate
//! it), so they are left out of the linearisation, and the forward speed is the
//! bifurcation parameter, held; the steering is held at 0. Memoryless
//! tyres only: von Schlippe's trace on the moving airframe drifts by an integral of the
//! airframe's motion (docs/model.md), a state with a root at zero that the onset search
//! does not yet set apart; the gear's own simulation keeps it.

use crate::{rates as aircraft_rates, AircraftInputs, AircraftParams, STATES};
use shimmy_core::hopf::{self, Crossing, System};
use shimmy_core::model::{airframe_moment_of, rates as gear_rates, Drive, Motion};
use shimmy_core::onset::OnsetError;
use shimmy_core::params::{Parameters, TyreKind};
use shimmy_core::tyre::{loads_over, new_tyre, LawScalar, TyreModel};

const PSI: usize = 0;
const PSI_DOT: usize = 1;
const Y1: usize = 2;
/// Where the aircraft's states begin: v, r, y_L, y_R (its slots 0, 1, 5, 6).
const AIRCRAFT: usize = 3;
const AIRCRAFT_SLOTS: [usize; 4] = [
    crate::LATERAL_VELOCITY,
    crate::YAW_RATE,
    crate::LEFT_TYRE,
    crate::RIGHT_TYRE,
];

/// The gear with parameters `gear` under the aircraft `aircraft`, taxiing straight.
pub struct OnAircraft {
    gear: Parameters,
    tyre: Box<dyn TyreModel>,
    aircraft: AircraftParams,
}

impl OnAircraft {
    pub fn new(gear: &Parameters, aircraft: &AircraftParams) -> Result<Self, OnsetError> {
        gear.validate().map_err(OnsetError::Params)?;
        aircraft.check().map_err(OnsetError::InvalidRange)?;
        if gear.tyre == TyreKind::VON_SCHLIPPE {
            return Err(OnsetError::InvalidRange(
                "the onset on the aircraft is for the memoryless tyres (Somieski, Magic Formula): von Schlippe's delay on a moving airframe is kept by the gear's own simulation, not by the joined equations (co-simulate the two FMUs for it, examples/taxi)".into(),
            ));
        }
        Ok(OnAircraft {
            gear: gear.clone(),
            tyre: new_tyre(gear),
            aircraft: *aircraft,
        })
    }

    /// The nose-wheel load the aircraft puts on the gear (N).
    pub fn load(&self) -> f64 {
        self.aircraft.nose_load()
    }
}

impl System for OnAircraft {
    fn dimension(&self) -> usize {
        AIRCRAFT + AIRCRAFT_SLOTS.len()
    }

    fn rhs<S: LawScalar>(&self, speed: f64, x: &[S], _delayed: &[S], dx: &mut [S]) {
        let zero = S::constant(0.0);
        let mut a = [zero; STATES];
        a[crate::FORWARD_SPEED] = S::constant(speed);
        for (k, &slot) in AIRCRAFT_SLOTS.iter().enumerate() {
            a[slot] = x[AIRCRAFT + k];
        }
        let joined = Joined {
            gear: &self.gear,
            tyre: self.tyre.as_ref(),
            aircraft: &self.aircraft,
        };
        let straight = Controls::default();
        let (gear, da, _) = joined.rates(&straight, &[x[PSI], x[PSI_DOT], x[Y1]], &a);
        dx[..AIRCRAFT].copy_from_slice(&gear);
        for (k, &slot) in AIRCRAFT_SLOTS.iter().enumerate() {
            dx[AIRCRAFT + k] = da[slot];
        }
    }
}

/// What the pilot sets: the longitudinal acceleration and the steering command (held).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Controls {
    /// a = u̇ (m/s²).
    pub acceleration: f64,
    /// δ, the steering angle at the gear's collar (rad).
    pub steering: f64,
}

/// The loads the gear passes to the airframe at the swivel point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirframeLoads<S> {
    /// FyAirframe (N).
    pub force: S,
    /// MzAirframe (N·m).
    pub moment: S,
}

/// The gear hung under the aircraft: the two sets of equations joined at the swivel
/// point as the two FMUs are joined in a co-simulation, the aircraft's yaw acceleration
/// reaching the gear within the same instant (which a co-simulation can only hold over a
/// step). Memoryless nose tyres.
pub struct Joined<'a> {
    pub gear: &'a Parameters,
    pub tyre: &'a dyn TyreModel,
    pub aircraft: &'a AircraftParams,
}

impl Joined<'_> {
    /// The state derivatives of the gear (ψ, ψ̇, y₁) and of the aircraft, and the loads
    /// on the airframe.
    #[inline]
    pub fn rates<S: LawScalar>(
        &self,
        controls: &Controls,
        gear: &[S; 3],
        aircraft: &[S; STATES],
    ) -> ([S; 3], [S; STATES], AirframeLoads<S>) {
        let p = self.gear;
        let load = self.aircraft.nose_load();
        let loads = loads_over(self.tyre, p, gear, load, S::constant(0.0));
        let zero = S::constant(0.0);
        let held = Motion {
            lateral_velocity: zero,
            yaw_rate: zero,
            yaw_acceleration: zero,
            steering_angle: S::constant(controls.steering),
            steering_rate: zero,
            steering_torque: zero,
        };
        let (psi, psi_dot) = (gear[PSI], gear[PSI_DOT]);
        let on_airframe = AirframeLoads {
            force: loads.fy * psi.cos(),
            moment: airframe_moment_of(p, &held, psi, psi_dot),
        };
        let inputs = AircraftInputs {
            acceleration: controls.acceleration,
            gear_force: on_airframe.force,
            gear_moment: on_airframe.moment,
        };
        let da = aircraft_rates(self.aircraft, &inputs, aircraft);
        let drive = crate::gear_drive(self.aircraft, aircraft);
        let motion = Motion {
            lateral_velocity: drive.lateral_velocity,
            yaw_rate: drive.yaw_rate,
            yaw_acceleration: da[crate::YAW_RATE],
            ..held
        };
        let steady = Drive::steady(p, drive.speed, load);
        let (dg, _) = gear_rates::<S, true>(p, &steady, &motion, gear, loads.swivel_moment(p.e));
        (dg, da, on_airframe)
    }
}

/// The onset on the aircraft: the first crossing in `range` where stability is lost with
/// speed (None if there is none).
pub fn onset_on_aircraft(
    gear: &Parameters,
    aircraft: &AircraftParams,
    range: (f64, f64),
) -> Result<Option<Crossing>, OnsetError> {
    Ok(hopf_points_on_aircraft(gear, aircraft, range)?
        .into_iter()
        .find(|h| h.growth_rate_slope > 0.0))
}

/// Every crossing of the imaginary axis of the gear on the aircraft between the speeds
/// of `range`, with frequency and criticality, as [`shimmy_core::onset::hopf_points`]
/// gives them on a rigid mount.
pub fn hopf_points_on_aircraft(
    gear: &Parameters,
    aircraft: &AircraftParams,
    range: (f64, f64),
) -> Result<Vec<Crossing>, OnsetError> {
    hopf::check_speed_range(range)?;
    hopf::hopf_points(&OnAircraft::new(gear, aircraft)?, range)
}
