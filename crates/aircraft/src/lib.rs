//! Lateral–directional ground dynamics of a light twin turboprop taxiing, for the nose
//! gear to hang under: the equations, written once over the core's scalar (so that the
//! coupled system can be linearised by automatic differentiation), free of FFI. The
//! aircraft's FMU (`crates/aircraft-fmu`) and any monolithic run of gear and aircraft use
//! them.
//!
//! Body axes as the gear's (docs/model.md, "The gear on a moving airframe"): x forward, y
//! to the left, z up; yaw, yaw rate and moments positive counter-clockwise seen from
//! above. The forward speed u follows a prescribed acceleration a (an input: the
//! longitudinal dynamics, thrust and braking, are not modelled, so the gear's
//! longitudinal force `FxAirframe` does not act); the aircraft side-slips and yaws under
//! the forces of its two main-gear tyres and the loads the nose gear passes to it at the
//! swivel point:
//!
//! ```text
//! u̇ = a  (0 while u = 0 and a < 0: the aircraft stops, it does not reverse)
//! m (v̇ + u r)  = F_L + F_R + F_n              (F_n = FyAirframe, at x_n ahead of the CG)
//! I_zz ṙ       = x_m (F_L + F_R) + x_n F_n + M_n      (M_n = MzAirframe; x_m < 0, behind)
//! ψ̇_A = r,   Ẋ = u cos ψ_A − v sin ψ_A,   Ẏ = u sin ψ_A + v cos ψ_A
//! ẏ_i = −(v + x_m r) − (|u|/σ_m) y_i,   F_i = C_m F_zm y_i/σ_m    (i = L, R)
//! ```
//!
//! Each main tyre is a stretched string like the nose tyre: its lateral deflection y_i
//! relaxes over σ_m as it rolls, and its side force is linear in the relaxed slip angle
//! y_i/σ_m. Both main wheels have the lateral velocity of their axle, v + x_m r (the
//! track only changes their longitudinal speeds), so with equal loads their deflections
//! are equal; each has its own state all the same, as a model with brakes or unequal
//! loads would need.
//!
//! What the gear is given: V = u; the swivel point's lateral velocity vLat = v + x_n r;
//! yawRate = r; Fz = the static nose-wheel load W·(−x_m)/(x_n − x_m); the steering
//! angle as commanded.

pub mod on_aircraft;
pub mod taxi;

use shimmy_core::scalar::Scalar;

/// The state slots.
pub const LATERAL_VELOCITY: usize = 0;
pub const YAW_RATE: usize = 1;
pub const HEADING: usize = 2;
pub const EAST: usize = 3;
pub const NORTH: usize = 4;
pub const LEFT_TYRE: usize = 5;
pub const RIGHT_TYRE: usize = 6;
pub const FORWARD_SPEED: usize = 7;
pub const STATES: usize = 8;
/// Names of the states, in slot order.
pub const STATE_NAMES: [&str; STATES] = [
    "lateralVelocity",
    "yawRate",
    "heading",
    "x",
    "y",
    "mainLeftDeflection",
    "mainRightDeflection",
    "forwardSpeed",
];

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.80665;

/// The aircraft: a light twin turboprop of about 6 t, in the class of the Beechcraft
/// King Air 350. The values are estimates, reasoned below, not a type's data: they make
/// the static nose-wheel load the gear's default 9 kN and put the gear in an airframe of
/// the right size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AircraftParams {
    /// Mass (kg). The King Air 350's maximum ramp weight is about 6.8 t; a taxiing
    /// aircraft below it.
    pub mass: f64,
    /// Yaw moment of inertia about the CG (kg·m²): m k² with a radius of gyration of
    /// 2.2 m, a third of the half-span and about a seventh of the length, typical of
    /// the class.
    pub yaw_inertia: f64,
    /// The swivel point's distance ahead of the CG (m).
    pub nose_gear_position: f64,
    /// The main gear's axle, behind the CG (m, negative). With the wheelbase of 5 m
    /// (estimated) it puts 15.3 % of the weight on the nose wheel: 9.0 kN.
    pub main_gear_position: f64,
    /// Cornering coefficient of one main tyre: side force per unit load and per radian
    /// of slip (1/rad). 10/rad (0.17/°) is at the low end of aircraft tyres'
    /// cornering power, as for a tyre at its rated load.
    pub main_cornering: f64,
    /// Relaxation length of a main tyre (m), about its radius (0.5 m).
    pub main_relaxation: f64,
    /// Speeds below this are taken as it in the 1/u relaxation rate (m/s): at standstill
    /// the tyres keep their deflection instead of relaxing infinitely fast.
    pub min_speed: f64,
}

impl Default for AircraftParams {
    fn default() -> Self {
        AircraftParams::DEFAULT
    }
}

impl AircraftParams {
    /// The values reasoned at each field.
    pub const DEFAULT: AircraftParams = AircraftParams {
        mass: 6000.0,
        yaw_inertia: 29_040.0, // 6000 kg · (2.2 m)²
        nose_gear_position: 4.235,
        main_gear_position: -0.765,
        main_cornering: 10.0,
        main_relaxation: 0.5,
        min_speed: 0.5,
    };

    /// The weight (N).
    pub fn weight(&self) -> f64 {
        self.mass * GRAVITY
    }

    /// The static load on the nose wheel (N), from the moments about the main axle.
    pub fn nose_load(&self) -> f64 {
        let wheelbase = self.nose_gear_position - self.main_gear_position;
        self.weight() * -self.main_gear_position / wheelbase
    }

    /// The static load on one main wheel (N).
    pub fn main_load(&self) -> f64 {
        (self.weight() - self.nose_load()) / 2.0
    }

    /// The parameters' names, as the aircraft's FMU calls them.
    pub const NAMES: [&'static str; 7] = [
        "mass",
        "yawInertia",
        "noseGearPosition",
        "mainGearPosition",
        "mainCornering",
        "mainRelaxation",
        "minSpeed",
    ];

    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "mass" => &mut self.mass,
            "yawInertia" => &mut self.yaw_inertia,
            "noseGearPosition" => &mut self.nose_gear_position,
            "mainGearPosition" => &mut self.main_gear_position,
            "mainCornering" => &mut self.main_cornering,
            "mainRelaxation" => &mut self.main_relaxation,
            "minSpeed" => &mut self.min_speed,
            _ => return None,
        })
    }

    /// Sets the parameter of that name; refused (and nothing changed) for an unknown name
    /// or a value [`AircraftParams::check`] refuses.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        let mut changed = *self;
        let slot = changed.slot(name).ok_or_else(|| {
            format!(
                "unknown aircraft parameter '{name}' (one of {})",
                Self::NAMES.join(", ")
            )
        })?;
        *slot = value;
        changed.check()?;
        *self = changed;
        Ok(())
    }

    /// The parameter of that name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut copy = *self;
        copy.slot(name).map(|v| *v)
    }

    /// Why the parameters cannot be used, if they cannot.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("mass", self.mass),
            ("yaw inertia", self.yaw_inertia),
            ("nose gear position", self.nose_gear_position),
            ("main cornering", self.main_cornering),
            ("main relaxation length", self.main_relaxation),
            ("minimum speed", self.min_speed),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("{name} must be finite and > 0, got {value}"));
            }
        }
        if !(self.main_gear_position.is_finite() && self.main_gear_position < 0.0) {
            return Err(format!(
                "the main gear must be behind the CG (position < 0 m), got {}",
                self.main_gear_position
            ));
        }
        Ok(())
    }
}

/// What drives the aircraft at one instant: its longitudinal acceleration and the loads
/// the nose gear passes to it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AircraftInputs<S> {
    /// a = u̇ (m/s²).
    pub acceleration: f64,
    /// FyAirframe (N) and MzAirframe (N·m) of the gear; S so that the coupled system's
    /// linearisation can carry their derivatives.
    pub gear_force: S,
    pub gear_moment: S,
}

/// The state derivatives. The forward speed is prescribed through the acceleration: it
/// enters as a value, so a linearisation does not perturb it.
#[inline]
pub fn rates<S: Scalar>(p: &AircraftParams, u: &AircraftInputs<S>, x: &[S; STATES]) -> [S; STATES] {
    let (v, r, heading) = (x[LATERAL_VELOCITY], x[YAW_RATE], x[HEADING]);
    // A step that brakes through u = 0 may leave the state a little below it: at rest.
    let speed = x[FORWARD_SPEED].re().max(0.0);
    let per_deflection = p.main_cornering * p.main_load() / p.main_relaxation;
    let (left, right) = (
        x[LEFT_TYRE] * per_deflection,
        x[RIGHT_TYRE] * per_deflection,
    );
    let mains = left + right;
    let side = mains + u.gear_force;
    let v_dot = side / p.mass - r * speed;
    let r_dot =
        (mains * p.main_gear_position + u.gear_force * p.nose_gear_position + u.gear_moment)
            / p.yaw_inertia;
    let (sin, cos) = (heading.sin(), heading.cos());
    let axle_slip = v + r * p.main_gear_position;
    let relaxation = speed.abs().max(p.min_speed) / p.main_relaxation;
    let stopped = speed <= 0.0 && u.acceleration < 0.0;
    let tyre = |y: S| -axle_slip - y * relaxation;
    [
        v_dot,
        r_dot,
        r,
        cos * speed - v * sin,
        sin * speed + v * cos,
        tyre(x[LEFT_TYRE]),
        tyre(x[RIGHT_TYRE]),
        S::constant(if stopped { 0.0 } else { u.acceleration }),
    ]
}

/// What the nose gear is given by the aircraft at its swivel point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearDrive<S> {
    /// V (m/s).
    pub speed: f64,
    /// vLat = v + x_n r (m/s).
    pub lateral_velocity: S,
    /// r (rad/s).
    pub yaw_rate: S,
    /// F_z (N).
    pub load: f64,
}

/// The swivel point's motion and the nose-wheel load.
#[inline]
pub fn gear_drive<S: Scalar>(p: &AircraftParams, x: &[S; STATES]) -> GearDrive<S> {
    GearDrive {
        speed: x[FORWARD_SPEED].re().max(0.0),
        lateral_velocity: x[LATERAL_VELOCITY] + x[YAW_RATE] * p.nose_gear_position,
        yaw_rate: x[YAW_RATE],
        load: p.nose_load(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_static_nose_load_is_the_gears_default() {
        let p = AircraftParams::default();
        // 6000 kg · 9.80665 m/s² · 0.765 m / 5 m = 9002.5 N.
        assert!(
            (p.nose_load() - 9002.5047).abs() < 1e-3,
            "{}",
            p.nose_load()
        );
        assert!((2.0 * p.main_load() + p.nose_load() - p.weight()).abs() < 1e-9);
        assert!(p.check().is_ok());
    }

    #[test]
    fn parameters_are_set_by_name_all_or_nothing() {
        let mut p = AircraftParams::default();
        p.set("noseGearPosition", 5.0).unwrap();
        assert_eq!(p.nose_gear_position, 5.0);
        assert_eq!(p.get("noseGearPosition"), Some(5.0));
        assert!(p
            .set("mainGearPosition", 0.5)
            .unwrap_err()
            .contains("behind"));
        assert!(p.set("wingspan", 1.0).unwrap_err().contains("unknown"));
        assert_eq!(
            p.main_gear_position,
            AircraftParams::DEFAULT.main_gear_position
        );
        for name in AircraftParams::NAMES {
            assert!(p.get(name).is_some(), "{name}");
        }
    }

    #[test]
    fn straight_taxiing_is_an_equilibrium_and_the_path_follows_the_heading() {
        let p = AircraftParams::default();
        let u = AircraftInputs {
            acceleration: 0.0,
            gear_force: 0.0,
            gear_moment: 0.0,
        };
        let heading = 0.3;
        let mut x = [0.0; STATES];
        x[HEADING] = heading;
        x[FORWARD_SPEED] = 20.0;
        let d = rates(&p, &u, &x);
        for i in [
            LATERAL_VELOCITY,
            YAW_RATE,
            HEADING,
            LEFT_TYRE,
            RIGHT_TYRE,
            FORWARD_SPEED,
        ] {
            assert_eq!(d[i], 0.0, "{}", STATE_NAMES[i]);
        }
        assert!((d[EAST] - 20.0 * heading.cos()).abs() < 1e-14);
        assert!((d[NORTH] - 20.0 * heading.sin()).abs() < 1e-14);
    }

    /// A side force F at the nose gear, the tyres undeflected: v̇ = F/m − u r and
    /// ṙ = x_n F / I_zz, by hand; and a side-slip deflects the main tyres against it.
    #[test]
    fn a_nose_gear_side_force_yaws_and_side_slips_the_aircraft() {
        let p = AircraftParams::default();
        let u = AircraftInputs {
            acceleration: 0.0,
            gear_force: 1000.0,
            gear_moment: 250.0,
        };
        let mut x = [0.0; STATES];
        x[FORWARD_SPEED] = 15.0;
        x[YAW_RATE] = 0.1;
        x[LATERAL_VELOCITY] = 0.2;
        let d = rates(&p, &u, &x);
        assert!((d[LATERAL_VELOCITY] - (1000.0 / 6000.0 - 0.1 * 15.0)).abs() < 1e-14);
        let r_dot = (4.235 * 1000.0 + 250.0) / 29_040.0;
        assert!((d[YAW_RATE] - r_dot).abs() < 1e-15);
        // The axle slides at v + x_m r = 0.2 − 0.0765 m/s to the left: the deflection
        // grows to the right.
        assert!((d[LEFT_TYRE] + (0.2 - 0.0765)).abs() < 1e-15);
        assert_eq!(d[LEFT_TYRE], d[RIGHT_TYRE]);
        let g = gear_drive(&p, &x);
        assert!((g.lateral_velocity - (0.2 + 0.4235)).abs() < 1e-15);
    }

    /// The forward speed follows the acceleration and stops at 0 instead of reversing.
    #[test]
    fn the_forward_speed_follows_the_acceleration_down_to_standstill() {
        let p = AircraftParams::default();
        let braking = AircraftInputs {
            acceleration: -2.0,
            gear_force: 0.0,
            gear_moment: 0.0,
        };
        let mut x = [0.0; STATES];
        x[FORWARD_SPEED] = 3.0;
        assert_eq!(rates(&p, &braking, &x)[FORWARD_SPEED], -2.0);
        x[FORWARD_SPEED] = 0.0;
        assert_eq!(rates(&p, &braking, &x)[FORWARD_SPEED], 0.0);
        let pulling = AircraftInputs {
            acceleration: 0.5,
            ..braking
        };
        assert_eq!(rates(&p, &pulling, &x)[FORWARD_SPEED], 0.5);
        // Braked a little through 0 by a step: at rest, and the gear is given V = 0.
        x[FORWARD_SPEED] = -1e-4;
        assert_eq!(rates(&p, &braking, &x)[FORWARD_SPEED], 0.0);
        assert_eq!(gear_drive(&p, &x).speed, 0.0);
    }

    /// Without the nose gear the aircraft on its main tyres alone is a relaxed single-
    /// track model; a side-slip decays (the tyres behind the CG weathercock it).
    #[test]
    fn the_aircraft_on_its_main_tyres_is_directionally_stable() {
        let p = AircraftParams::default();
        let u = AircraftInputs {
            acceleration: 0.0,
            gear_force: 0.0,
            gear_moment: 0.0,
        };
        let mut x = [0.0; STATES];
        x[LATERAL_VELOCITY] = 0.5;
        x[FORWARD_SPEED] = 20.0;
        let h = 1e-3;
        for _ in 0..20_000 {
            let k1 = rates(&p, &u, &x);
            let mid: [f64; STATES] = std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]);
            let k2 = rates(&p, &u, &mid);
            x = std::array::from_fn(|i| x[i] + h * k2[i]);
        }
        assert!(
            x[LATERAL_VELOCITY].abs() < 1e-3 && x[YAW_RATE].abs() < 1e-3,
            "{x:?}"
        );
    }
}
