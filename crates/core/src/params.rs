//! Model parameters: defaults of the reference gear, names users set them by, and the
//! ranges outside which the model has no physical meaning.
//!
//! [`PARAMETERS`] is the one table every front end reads: the command line's
//! `--set NAME=VALUE`, the FMU's variable table and its `modelDescription.xml`.

use std::fmt;

pub use crate::tyre::TyreKind;
use crate::tyre::{TYRE_MODELS, TYRE_MODEL_COUNT};
pub use model_values::{describe_codes, CodeName, Range};

/// The two sign conventions for the von Schlippe contact-point kinematics (see docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kinematics {
    /// Y₁ = y₁ + ψ(e − a), y₂ = Y₂ − ψ(e + a): the signs that reproduce the paper.
    AsPublished = 1,
    /// Y₁ = y₁ − ψ(e − a), y₂ = Y₂ + ψ(e + a): points behind the swivel move as −dψ.
    Consistent = 2,
}

impl Kinematics {
    pub fn from_code(code: i64) -> Option<Self> {
        match code {
            1 => Some(Kinematics::AsPublished),
            2 => Some(Kinematics::Consistent),
            _ => None,
        }
    }

    /// Sign s in Y₁ = y₁ + s·ψ(e − a) and y₂ = Y₂ − s·ψ(e + a).
    pub fn sign(self) -> f64 {
        match self {
            Kinematics::AsPublished => 1.0,
            Kinematics::Consistent => -1.0,
        }
    }
}

/// Every parameter of the gear, tyre and solver, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    pub tyre: TyreKind,
    pub kinematics: Kinematics,
    /// Half contact length a (m).
    pub a: f64,
    /// Relaxation length σ (m).
    pub sigma: f64,
    /// Caster (mechanical trail) e (m).
    pub e: f64,
    /// Structural torsional damping c (N·m·s/rad).
    pub c: f64,
    /// Yaw moment of inertia I_z (kg·m²).
    pub iz: f64,
    /// Side-force slope coefficient c_Fα (1/rad).
    pub c_f_alpha: f64,
    /// Aligning-moment slope coefficient c_Mα (m/rad).
    pub c_m_alpha: f64,
    /// Somieski side-force saturation angle α_F (rad).
    pub alpha_f: f64,
    /// Somieski aligning-moment cut-off angle α_M (rad).
    pub alpha_m: f64,
    /// von Schlippe string foundation stiffness c_vs (N/m/m).
    pub cvs: f64,
    /// Torsional stiffness polynomial k(ψ) = b₃ψ³ + b₂ψ² + b₁ψ + b₀.
    pub b0: f64,
    pub b1: f64,
    pub b2: f64,
    pub b3: f64,
    /// Tyre damping coefficient κ in M_d = −(κ/V) a² c_Fα F_z ψ̇.
    pub kappa: f64,
    /// Speed below which M_d uses V_min instead of V (m/s): keeps M_d finite at standstill.
    pub v_min: f64,
    /// Initial yaw angle ψ₀ (rad), yaw rate ψ̇₀ (rad/s) and tyre deflection y₀ (m).
    pub psi0: f64,
    pub psi_dot0: f64,
    pub y0: f64,
    /// Relative error tolerance of the adaptive integrator.
    pub tolerance: f64,
    /// Magic Formula shape factors C and curvature factors E of the side force (y) and
    /// the aligning moment (z).
    pub mf_cy: f64,
    pub mf_ey: f64,
    pub mf_cz: f64,
    pub mf_ez: f64,
}

/// Default initial yaw angle: a 1° disturbance, so a bare simulation shows the dynamics.
pub const DEFAULT_PSI0: f64 = std::f64::consts::PI / 180.0;

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            tyre: TyreKind::SOMIESKI,
            kinematics: Kinematics::AsPublished,
            a: 0.1,
            sigma: 0.3,
            e: 0.1,
            c: 10.0,
            iz: 1.0,
            c_f_alpha: 20.0,
            c_m_alpha: -2.0,
            alpha_f: 5f64.to_radians(),
            alpha_m: 10f64.to_radians(),
            cvs: 1.2411e6,
            b0: 0.0,
            b1: 8.5994e4,
            b2: 7.0,
            b3: 8.8986e4,
            kappa: 0.15,
            v_min: 0.5,
            psi0: DEFAULT_PSI0,
            psi_dot0: 0.0,
            y0: 0.0,
            tolerance: 3e-9,
            mf_cy: 1.3,
            mf_ey: 0.0,
            mf_cz: 2.4,
            mf_ez: 0.0,
        }
    }
}

/// Whether a parameter may change while a simulation runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tunability {
    /// Fixed once the simulation is initialised (structure of the model, initial state).
    Fixed,
    /// May change between communication steps.
    Tunable,
}

/// The value type a parameter is exchanged as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    Real,
    /// An integer code (the FMU exposes it as fmi2Integer).
    Integer,
}

/// One row of the parameter table.
pub struct ParamSpec {
    /// The FMU value reference: explicit and stable, never reused (see
    /// `modelDescription/modelDescription.xml`, where it is published).
    pub value_reference: u32,
    pub name: &'static str,
    pub unit: &'static str,
    /// Unit shown to people when it differs from the SI unit (angles in degrees).
    pub display_unit: Option<&'static str>,
    /// For an integer code, what is coded; the codes are listed after it by
    /// [`ParamSpec::description`].
    pub description: &'static str,
    /// The meaning of each value of an integer code (empty for other parameters).
    pub codes: &'static [CodeName],
    pub range: Range,
    pub tunability: Tunability,
    pub value_type: ParamType,
    pub get: fn(&Parameters) -> f64,
    /// Stores a value already checked against the range; fails only for a code with
    /// no meaning, so that no value is ever silently replaced.
    pub set: fn(&mut Parameters, f64) -> Result<(), ParamError>,
}

impl ParamSpec {
    pub fn default_value(&self) -> f64 {
        (self.get)(&Parameters::default())
    }

    /// The description, with the codes' meanings for an integer code:
    /// `Tyre model: 1 = Somieski (nonlinear), 2 = von Schlippe (…)`.
    pub fn full_description(&self) -> String {
        describe_codes(self.description, self.codes)
    }

    /// Checks `value` and stores it in `p`; on error `p` is unchanged.
    pub fn store(&'static self, p: &mut Parameters, value: f64) -> Result<(), ParamError> {
        check_value(self, value)?;
        (self.set)(p, value)
    }
}

impl fmt::Debug for ParamSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ParamSpec({})", self.name)
    }
}

macro_rules! real {
    ($vr:literal, $name:literal, $field:ident, $unit:literal, $disp:expr, $tun:ident, $range:expr, $desc:literal) => {
        ParamSpec {
            value_reference: $vr,
            name: $name,
            unit: $unit,
            display_unit: $disp,
            description: $desc,
            range: $range,
            tunability: Tunability::$tun,
            value_type: ParamType::Real,
            codes: &[],
            get: |p| p.$field,
            set: |p, v| {
                p.$field = v;
                Ok(())
            },
        }
    };
}

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

// Lower bounds of the parameters the model divides by (y1/sigma, pi*alpha/alphaM, M/Iz,
// 1/vMin, 2a/V). With an open bound at 0, denormals were admissible and the outputs
// overflowed to inf/NaN (found by the FMU fuzz harness: sigma = 1e-316 gave
// alpha = -inf with fmi2OK). The bounds are far below any physical value.
const MIN_LENGTH: f64 = 1e-4;
const MIN_INERTIA: f64 = 1e-6;
const MIN_SLIP_ANGLE: f64 = 1e-4;
const MIN_V_MIN: f64 = 1e-3;

/// Number of parameters (fixed at compile time so tables built from them need no heap).
pub const PARAMETER_COUNT: usize = 26;

/// The `tyreModel` codes, from the tyre registry.
const TYRE_CODES: [CodeName; TYRE_MODEL_COUNT] = {
    let mut codes = [CodeName {
        code: 0,
        name: "",
        summary: "",
    }; TYRE_MODEL_COUNT];
    let mut i = 0;
    while i < TYRE_MODEL_COUNT {
        codes[i] = CodeName {
            code: TYRE_MODELS[i].code,
            name: TYRE_MODELS[i].display_name,
            summary: TYRE_MODELS[i].summary,
        };
        i += 1;
    }
    codes
};

// Value references rise with the rows (so they are unique, and the FMU lists its
// variables in value-reference order) and stay above the inputs' and outputs' (0..99).
const _: () = {
    assert!(PARAMETER_TABLE[0].value_reference >= 100);
    let mut i = 1;
    while i < PARAMETER_COUNT {
        assert!(PARAMETER_TABLE[i - 1].value_reference < PARAMETER_TABLE[i].value_reference);
        i += 1;
    }
};

/// Every parameter, in the order the FMU and the documentation list them.
pub static PARAMETERS: &[ParamSpec] = &PARAMETER_TABLE;

static PARAMETER_TABLE: [ParamSpec; PARAMETER_COUNT] = [
    ParamSpec {
        value_reference: 100,
        name: "tyreModel",
        unit: "",
        display_unit: None,
        description: "Tyre model",
        codes: &TYRE_CODES,
        range: Range::closed(1.0, TYRE_MODEL_COUNT as f64),
        tunability: Tunability::Fixed,
        value_type: ParamType::Integer,
        get: |p| p.tyre.code() as f64,
        set: |p, v| {
            p.tyre = TyreKind::from_code(v as i64).ok_or(ParamError::NoSuchCode {
                name: "tyreModel",
                value: v,
            })?;
            Ok(())
        },
    },
    ParamSpec {
        value_reference: 101,
        name: "vonSchlippeKinematics",
        unit: "",
        display_unit: None,
        description: "von Schlippe contact-point signs",
        codes: &[
            CodeName {
                code: Kinematics::AsPublished as i64,
                name: "as published",
                summary: "",
            },
            CodeName {
                code: Kinematics::Consistent as i64,
                name: "kinematically consistent",
                summary: "",
            },
        ],
        range: Range::closed(1.0, 2.0),
        tunability: Tunability::Fixed,
        value_type: ParamType::Integer,
        get: |p| p.kinematics as i32 as f64,
        set: |p, v| {
            p.kinematics = Kinematics::from_code(v as i64).ok_or(ParamError::NoSuchCode {
                name: "vonSchlippeKinematics",
                value: v,
            })?;
            Ok(())
        },
    },
    real!(102, "a", a, "m", None, Fixed, Range::closed(MIN_LENGTH, 2.0), "Half contact length of the tyre"),
    real!(103, "sigma", sigma, "m", None, Fixed, Range::closed(MIN_LENGTH, 5.0), "Tyre relaxation length"),
    real!(104, "e", e, "m", None, Tunable, Range::closed(-2.0, 2.0), "Caster (mechanical trail)"),
    real!(105, "c", c, "N.m.s/rad", None, Tunable, Range::non_negative(1e9), "Structural torsional damping"),
    real!(106, "Iz", iz, "kg.m2", None, Tunable, Range::closed(MIN_INERTIA, 1e9), "Yaw moment of inertia about the swivel axis"),
    real!(107, "cFalpha", c_f_alpha, "1/rad", None, Tunable, Range::non_negative(1e6), "Side-force slope coefficient c_Falpha"),
    real!(108, "cMalpha", c_m_alpha, "m/rad", None, Tunable, Range::closed(-1e6, 1e6), "Aligning-moment slope coefficient c_Malpha"),
    real!(109, "alphaF", alpha_f, "rad", Some("deg"), Tunable, Range { min: MIN_SLIP_ANGLE, max: HALF_PI, min_inclusive: true, max_inclusive: false }, "Somieski side-force saturation slip angle"),
    real!(110, "alphaM", alpha_m, "rad", Some("deg"), Tunable, Range { min: MIN_SLIP_ANGLE, max: HALF_PI, min_inclusive: true, max_inclusive: false }, "Somieski aligning-moment cut-off slip angle"),
    real!(111, "cvs", cvs, "N/m2", None, Tunable, Range::non_negative(1e12), "von Schlippe string foundation stiffness c_vs"),
    real!(112, "b0", b0, "N.m", None, Tunable, Range::closed(-1e12, 1e12), "Torsional stiffness polynomial, constant term"),
    real!(113, "b1", b1, "N.m/rad", None, Tunable, Range::closed(-1e12, 1e12), "Torsional stiffness polynomial, linear term"),
    real!(114, "b2", b2, "N.m/rad2", None, Tunable, Range::closed(-1e12, 1e12), "Torsional stiffness polynomial, quadratic term"),
    real!(115, "b3", b3, "N.m/rad3", None, Tunable, Range::closed(-1e12, 1e12), "Torsional stiffness polynomial, cubic (hardening) term"),
    real!(116, "kappa", kappa, "1", None, Tunable, Range::non_negative(100.0), "Tyre damping coefficient in M_d = -(kappa/V) a^2 cFalpha Fz psiDot"),
    real!(117, "vMin", v_min, "m/s", None, Tunable, Range::closed(MIN_V_MIN, 100.0), "Speed below which the tyre damping moment uses vMin instead of V (regularises 1/V at standstill)"),
    real!(118, "psi0", psi0, "rad", Some("deg"), Fixed, Range::closed(-HALF_PI, HALF_PI), "Initial yaw angle"),
    real!(119, "psiDot0", psi_dot0, "rad/s", None, Fixed, Range::closed(-1e4, 1e4), "Initial yaw rate"),
    real!(120, "y0", y0, "m", None, Fixed, Range::closed(-10.0, 10.0), "Initial lateral tyre deflection at the front contact point"),
    real!(121, "tolerance", tolerance, "1", None, Fixed, Range::closed(1e-14, 1e-2), "Relative error tolerance of the adaptive integrator"),
    real!(122, "mfCy", mf_cy, "1", None, Tunable, Range::closed(1.0, 2.0), "Magic Formula side-force shape factor C_y (peak c_Falpha Fz alphaF and slope c_Falpha Fz are kept)"),
    real!(123, "mfEy", mf_ey, "1", None, Tunable, Range::closed(-10.0, 1.0), "Magic Formula side-force curvature factor E_y"),
    real!(124, "mfCz", mf_cz, "1", None, Tunable, Range::closed(1.0, 3.0), "Magic Formula aligning-moment shape factor C_z (peak c_Malpha Fz alphaM/pi and slope c_Malpha Fz are kept)"),
    real!(125, "mfEz", mf_ez, "1", None, Tunable, Range::closed(-10.0, 1.0), "Magic Formula aligning-moment curvature factor E_z"),
];

/// Why a parameter could not be set.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamError {
    Unknown(String),
    OutOfRange {
        name: &'static str,
        value: f64,
        range: Range,
        unit: &'static str,
    },
    NotInteger {
        name: &'static str,
        value: f64,
    },
    /// An integer code within the range that selects nothing.
    NoSuchCode {
        name: &'static str,
        value: f64,
    },
    Inconsistent(String),
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamError::Unknown(name) => {
                let known: Vec<&str> = PARAMETERS.iter().map(|s| s.name).collect();
                write!(
                    f,
                    "unknown parameter '{name}' (known: {})",
                    known.join(", ")
                )
            }
            ParamError::OutOfRange {
                name,
                value,
                range,
                unit,
            } => {
                let unit = if unit.is_empty() || *unit == "1" {
                    String::new()
                } else {
                    format!(" {unit}")
                };
                write!(
                    f,
                    "parameter '{name}' = {value} is invalid: it must be finite and in {range}{unit}"
                )
            }
            ParamError::NotInteger { name, value } => {
                write!(
                    f,
                    "parameter '{name}' = {value} is invalid: it must be an integer code"
                )
            }
            ParamError::NoSuchCode { name, value } => {
                write!(f, "parameter '{name}' = {value} is invalid: no such code")
            }
            ParamError::Inconsistent(msg) => f.write_str(msg),
        }
    }
}

impl std::error::Error for ParamError {}

pub fn find_param(name: &str) -> Option<&'static ParamSpec> {
    PARAMETERS.iter().find(|s| s.name == name)
}

/// Checks `value` against the spec's range and type without storing it.
pub fn check_value(spec: &'static ParamSpec, value: f64) -> Result<(), ParamError> {
    if !spec.range.contains(value) {
        return Err(ParamError::OutOfRange {
            name: spec.name,
            value,
            range: spec.range,
            unit: spec.unit,
        });
    }
    if spec.value_type == ParamType::Integer && value.fract() != 0.0 {
        return Err(ParamError::NotInteger {
            name: spec.name,
            value,
        });
    }
    Ok(())
}

impl Parameters {
    pub fn get(&self, name: &str) -> Result<f64, ParamError> {
        find_param(name)
            .map(|s| (s.get)(self))
            .ok_or_else(|| ParamError::Unknown(name.to_string()))
    }

    /// Sets a parameter by name; on error the parameter set is unchanged.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let spec = find_param(name).ok_or_else(|| ParamError::Unknown(name.to_string()))?;
        let mut candidate = self.clone();
        spec.store(&mut candidate, value)?;
        candidate.validate()?;
        *self = candidate;
        Ok(())
    }

    /// Parses `NAME=VALUE` and sets it.
    pub fn set_assignment(&mut self, assignment: &str) -> Result<(), ParamError> {
        let (name, value) = assignment.split_once('=').ok_or_else(|| {
            ParamError::Inconsistent(format!("'{assignment}' is not of the form NAME=VALUE"))
        })?;
        let name = name.trim();
        let text = value.trim();
        let value: f64 = match text.parse() {
            Ok(v) => v,
            Err(_) => {
                if find_param(name).is_none() {
                    return Err(ParamError::Unknown(name.to_string()));
                }
                return Err(ParamError::Inconsistent(format!(
                    "parameter '{name}': '{text}' is not a number"
                )));
            }
        };
        self.set(name, value)
    }

    /// Checks every parameter's range and the relations between parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in PARAMETERS {
            check_value(spec, (spec.get)(self))?;
        }
        Ok(())
    }

    /// k(ψ) = b₃ψ³ + b₂ψ² + b₁ψ + b₀.
    #[inline]
    pub fn stiffness<S: crate::scalar::Scalar>(&self, psi: S) -> S {
        ((psi * self.b3 + self.b2) * psi + self.b1) * psi + self.b0
    }

    /// dk/dψ.
    pub fn stiffness_slope(&self, psi: f64) -> f64 {
        (3.0 * self.b3 * psi + 2.0 * self.b2) * psi + self.b1
    }

    /// The speed used in the 1/V tyre damping: V above V_min, V_min below.
    pub fn damping_speed(&self, v: f64) -> f64 {
        v.max(self.v_min)
    }

    /// Tyre damping moment coefficient: M_d = −damping_coefficient(V, F_z)·ψ̇.
    pub fn tyre_damping_coefficient(&self, v: f64, fz: f64) -> f64 {
        self.kappa / self.damping_speed(v) * self.a * self.a * self.c_f_alpha * fz
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_reference_gear() {
        let p = Parameters::default();
        p.validate().unwrap();
        assert!((p.sigma - 3.0 * p.a).abs() < 1e-15);
        assert!((p.alpha_f - 5.0 * std::f64::consts::PI / 180.0).abs() < 1e-15);
    }

    #[test]
    fn invalid_values_are_refused_and_leave_the_set_unchanged() {
        let mut p = Parameters::default();
        for (name, v) in [
            ("sigma", -1.0),
            ("sigma", 0.0),
            ("a", f64::NAN),
            ("Iz", 0.0),
            ("alphaF", 0.0),
            ("tyreModel", 0.0),
            ("tyreModel", TyreKind::all().len() as f64 + 1.0),
            ("tyreModel", 1.5),
            ("b3", f64::INFINITY),
        ] {
            let before = p.clone();
            let err = p.set(name, v).unwrap_err();
            assert!(err.to_string().contains(name), "{err}");
            assert_eq!(p, before);
        }
        assert!(matches!(p.set("nope", 1.0), Err(ParamError::Unknown(_))));
    }

    #[test]
    fn coded_parameters_list_every_code_of_the_registry() {
        let tyre = find_param("tyreModel").unwrap();
        let text = tyre.full_description();
        assert!(
            text.starts_with("Tyre model: 1 = Somieski (nonlinear), 2 = von Schlippe"),
            "{text}"
        );
        for kind in TyreKind::all() {
            assert!(
                text.contains(&format!("{} = {}", kind.code(), kind)),
                "{text}"
            );
            assert!(tyre.range.contains(kind.code() as f64));
        }
        assert!(!tyre.range.contains(TyreKind::all().len() as f64 + 1.0));
        assert_eq!(
            find_param("vonSchlippeKinematics")
                .unwrap()
                .full_description(),
            "von Schlippe contact-point signs: 1 = as published, 2 = kinematically consistent"
        );
        assert_eq!(
            find_param("sigma").unwrap().full_description(),
            "Tyre relaxation length"
        );
    }

    #[test]
    fn every_parameter_round_trips_through_its_accessors() {
        let mut p = Parameters::default();
        for spec in PARAMETERS {
            let v = (spec.get)(&p);
            p.set(spec.name, v).unwrap();
            assert_eq!((spec.get)(&p), v, "{}", spec.name);
        }
        p.set_assignment("tyreModel=2").unwrap();
        assert_eq!(p.tyre, TyreKind::VON_SCHLIPPE);
        p.set_assignment("sigma = 0.25").unwrap();
        assert_eq!(p.sigma, 0.25);
    }
}
