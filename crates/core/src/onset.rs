//! The exact shimmy onset: Hopf points of the gear's straight-running equilibrium.
//!
//! The gear is a [`System`] of the generic analysis ([`crate::hopf`]): its states
//! (ψ, ψ̇, y₁), its right-hand side the integrator's own ([`crate::model::gear_rates`]
//! closed by the tyre's load law), and for a tyre with memory a delay τ = 2a/V on the
//! front contact position it remembers. About the equilibrium it is the linear delay
//! equation `ẋ = A₀x(t) + A₁x(t − τ)` (A₁ = 0 without memory), whose matrices and
//! normal-form derivatives come from dual-number evaluations of those equations. This
//! module gives the gear's view of the results: speeds, frequencies, criticality, and
//! the limit-cycle amplitude of ψ and y₁.

use crate::hopf::{self, Crossing, Linear};
pub use crate::hopf::{
    routh_hurwitz_unstable, Criticality, OnsetError, StabilityCount, System, C64,
};
use crate::model::{gear_rates, Drive, GEAR_STATES, PSI, PSI_DOT, Y1};
use crate::params::Parameters;
use crate::scalar::{seeded, Dual64, HyperHyperDual64, Scalar};
use crate::switches;
use crate::tyre::{new_tyre, LawScalar, TyreModel};
use nalgebra::{DMatrix, Matrix3};

type CMat = [[C64; 3]; 3];

/// Default speed range scanned for crossings (m/s).
pub const DEFAULT_SCAN: (f64, f64) = (1.0, 150.0);

/// The gear at a vertical load, as a system of the generic analysis.
pub struct Gear<'a> {
    p: &'a Parameters,
    load: f64,
    tyre: Box<dyn TyreModel>,
    /// The straight-running equilibrium, which does not depend on the speed: at ψ̇ = 0
    /// the string equation is ẏ₁ = V(ψ − y₁/σ), zero at y₁ = σψ for every V > 0, and
    /// the yaw balance k(ψ) = M_s does not contain V. Solved once.
    equilibrium: Vec<f64>,
    /// The tyre's memory length, if it has one (asked once: it is a virtual call).
    delay_distance: Option<f64>,
    /// M_s at the equilibrium and its derivatives in each present and delayed state,
    /// which do not contain V either: the tyre's part of every Jacobian, evaluated once.
    moment: MomentSlopes,
}

#[derive(Default)]
struct MomentSlopes {
    value: f64,
    present: [f64; GEAR_STATES],
    delayed: [f64; GEAR_STATES],
}

impl<'a> Gear<'a> {
    pub fn new(p: &'a Parameters, load: f64) -> Result<Self, OnsetError> {
        p.validate().map_err(OnsetError::Params)?;
        let mut gear = Gear {
            p,
            load,
            tyre: new_tyre(p),
            equilibrium: Vec::new(),
            delay_distance: None,
            moment: MomentSlopes::default(),
        };
        gear.delay_distance = gear.tyre.delay_distance(p);
        gear.equilibrium =
            hopf::equilibrium_by_newton(&gear, 1.0, &[0.0; GEAR_STATES]).map_err(|_| {
                OnsetError::NoEquilibrium(
                    "no straight-running equilibrium found near psi = 0".into(),
                )
            })?;
        if gear.equilibrium[PSI].abs() > 1.5 {
            return Err(OnsetError::NoEquilibrium(
                "no straight-running equilibrium found near psi = 0".into(),
            ));
        }
        let x = &gear.equilibrium;
        let plain: [Dual64; GEAR_STATES] = std::array::from_fn(|i| Dual64::from_re(x[i]));
        for j in 0..GEAR_STATES {
            let mut seeded = plain;
            seeded[j].eps = 1.0;
            gear.moment.present[j] = gear.swivel_moment(&seeded, &plain).eps;
            gear.moment.delayed[j] = gear.swivel_moment(&plain, &seeded).eps;
        }
        gear.moment.value = gear.swivel_moment(&plain, &plain).re;
        Ok(gear)
    }

    /// M_s from the tyre's load law, with the front contact position `delayed` ago.
    fn swivel_moment<S: LawScalar>(&self, x: &[S], delayed: &[S]) -> S {
        let (p, tyre) = (self.p, self.tyre.as_ref());
        let delayed_front = S::front(tyre, p, delayed[PSI], delayed[Y1]);
        crate::tyre::loads_over(tyre, p, x, self.load, delayed_front).swivel_moment(p.e)
    }

    /// A₀ and A₁ at the equilibrium from the cached tyre part: the same dual-number
    /// operations on the same numbers as the generic path, so the same bits, without
    /// evaluating the tyre again.
    fn jacobian_arrays(&self, speed: f64) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
        let x = &self.equilibrium;
        let drive = Drive::steady(self.p, speed, self.load);
        let column = |j: usize, slope: f64, seed: bool| {
            let state: [Dual64; GEAR_STATES] =
                std::array::from_fn(|i| Dual64::new(x[i], if seed && i == j { 1.0 } else { 0.0 }));
            let moment = Dual64::new(self.moment.value, slope);
            gear_rates(self.p, &drive, &state, moment).0.map(|d| d.eps)
        };
        let delayed = self.delay(speed) > 0.0;
        let mut a0 = [[0.0; 3]; 3];
        let mut a1 = [[0.0; 3]; 3];
        // The delayed states reach the rates only through M_s, linearly: A₁ is the rates'
        // response to a unit moment times each delayed slope (the same products the
        // dual numbers would form column by column).
        let per_moment = if delayed {
            column(0, 1.0, false)
        } else {
            [0.0; 3]
        };
        for j in 0..GEAR_STATES {
            // Without delay the two arguments are one state (as in the generic path).
            let present = if delayed {
                self.moment.present[j]
            } else {
                self.moment.present[j] + self.moment.delayed[j]
            };
            let c0 = column(j, present, true);
            for i in 0..GEAR_STATES {
                a0[i][j] = c0[i];
                if delayed {
                    a1[i][j] = per_moment[i] * self.moment.delayed[j];
                }
            }
        }
        (a0, a1)
    }
}

impl System for Gear<'_> {
    fn dimension(&self) -> usize {
        GEAR_STATES
    }

    fn rhs<S: LawScalar>(&self, speed: f64, x: &[S], delayed: &[S], dx: &mut [S]) {
        let moment = self.swivel_moment(x, delayed);
        let drive = Drive::steady(self.p, speed, self.load);
        let (rates, _) = gear_rates(self.p, &drive, &[x[PSI], x[PSI_DOT], x[Y1]], moment);
        dx.copy_from_slice(&rates);
    }

    fn delay(&self, speed: f64) -> f64 {
        self.delay_distance.map_or(0.0, |distance| distance / speed)
    }

    fn equilibrium(&self, _speed: f64) -> Result<Vec<f64>, OnsetError> {
        Ok(self.equilibrium.clone())
    }

    fn jacobians(&self, speed: f64, x: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        if x != self.equilibrium.as_slice() {
            return hopf::jacobians_by_ad(self, speed, x);
        }
        let (a0, a1) = self.jacobian_arrays(speed);
        let matrix = |m: [[f64; 3]; 3]| DMatrix::from_fn(3, 3, |i, j| m[i][j]);
        (matrix(a0), matrix(a1))
    }

    fn unstable_count_at(&self, speed: f64) -> Result<usize, OnsetError> {
        hopf::check_speed(speed)?;
        // The fast paths, on the stack: without delay a decision of Routh–Hurwitz, with
        // von Schlippe's one delayed channel the crossing frequencies.
        let (a0, a1) = self.jacobian_arrays(speed);
        let decided = match self.delay_distance {
            None => routh_hurwitz_unstable(&a0),
            Some(_) => switches_count(&a0, &a1, self.delay(speed)).map(|(n, _)| n),
        };
        match decided {
            Some(n) => Ok(n),
            None => Ok(hopf::unstable_count(&hopf::linearise(self, speed)?)),
        }
    }

    fn stability_at(&self, speed: f64) -> Result<StabilityCount, OnsetError> {
        hopf::check_speed(speed)?;
        if self.delay_distance.is_some() {
            let (a0, a1) = self.jacobian_arrays(speed);
            if let Some((unstable, critical_omega)) = switches_count(&a0, &a1, self.delay(speed)) {
                return Ok(StabilityCount {
                    unstable,
                    critical_omega,
                    max_real: f64::NAN,
                });
            }
        }
        Ok(hopf::stability(&hopf::linearise(self, speed)?))
    }
}

/// [`hopf::count_by_switches`]'s count for three states held in arrays (the gear's A₁ has
/// rank one whatever the tyre: the delayed states reach only the yaw equation, through
/// M_s), with the critical frequency: P from A₀,
/// Q = det(λI − A₀ − A₁) − P, the count at zero delay by Routh–Hurwitz on A₀ + A₁.
/// None where one of them does not decide (the caller counts another way).
fn switches_count(a0: &[[f64; 3]; 3], a1: &[[f64; 3]; 3], delay: f64) -> Option<(usize, f64)> {
    let sum: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| a0[i][j] + a1[i][j]));
    switches::count_from_characteristic_polynomials(
        &switches::characteristic_polynomial3(a0),
        &switches::characteristic_polynomial3(&sum),
        routh_hurwitz_unstable(&sum)?,
        delay,
    )
}

/// Yaw angle of the straight-running equilibrium.
pub fn equilibrium(p: &Parameters, load: f64) -> Result<f64, OnsetError> {
    Ok(Gear::new(p, load)?.equilibrium[PSI])
}

/// The linearised gear at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation {
    pub speed: f64,
    /// Yaw angle of the straight-running equilibrium (0 unless b₀ ≠ 0).
    pub psi_eq: f64,
    /// The whole equilibrium state (ψ, ψ̇, y₁).
    pub equilibrium: [f64; GEAR_STATES],
    pub a0: [[f64; 3]; 3],
    pub a1: [[f64; 3]; 3],
    /// Delay in time, τ = 2a/V (0 when the tyre has no memory).
    pub delay: f64,
    /// Quadratic and cubic coefficients of the ψ̈ equation in ψ and y₁.
    pub b_psi: f64,
    pub b_y1: f64,
    pub c_psi: f64,
    pub c_y1: f64,
}

impl Linearisation {
    pub fn has_delay(&self) -> bool {
        self.delay > 0.0 && self.a1.iter().flatten().any(|v| *v != 0.0)
    }

    /// Δ(λ) = λI − A₀ − A₁ e^{−λτ}.
    pub fn characteristic_matrix(&self, lambda: C64) -> CMat {
        let z = if self.has_delay() {
            (-lambda * self.delay).exp()
        } else {
            C64::new(0.0, 0.0)
        };
        let mut m = [[C64::new(0.0, 0.0); 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let mut v = -(C64::new(self.a0[i][j], 0.0) + z * self.a1[i][j]);
                if i == j {
                    v += lambda;
                }
                m[i][j] = v;
            }
        }
        m
    }

    /// det Δ(λ).
    pub fn characteristic(&self, lambda: C64) -> C64 {
        det3(&self.characteristic_matrix(lambda))
    }

    /// Eigenvalues of A₀ (the whole spectrum when there is no delay).
    pub fn jacobian_eigenvalues(&self) -> [C64; 3] {
        let m = Matrix3::from_fn(|i, j| self.a0[i][j]);
        let ev = m.complex_eigenvalues();
        [ev[0], ev[1], ev[2]]
    }
}

fn det3(m: &CMat) -> C64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// The linearised equations at speed `speed` and vertical load `load`.
pub fn linearise(p: &Parameters, speed: f64, load: f64) -> Result<Linearisation, OnsetError> {
    Linearising::new(p, load)?.at(speed)
}

/// The gear set up once for a scan over speed (parameters checked, tyre built,
/// equilibrium solved): [`Linearising::at`] gives what [`linearise`] gives, to the bit.
pub struct Linearising<'a> {
    gear: Gear<'a>,
    /// ∂²ψ̈/∂ψ², ∂²ψ̈/∂y₁², ∂³ψ̈/∂ψ³, ∂³ψ̈/∂y₁³ at the equilibrium (they do not depend on
    /// the speed: V multiplies states only linearly).
    curvature: [f64; 4],
}

impl<'a> Linearising<'a> {
    pub fn new(p: &'a Parameters, load: f64) -> Result<Self, OnsetError> {
        let gear = Gear::new(p, load)?;
        let x = gear.equilibrium.clone();
        // Along one state, the three directions equal: the diagonal derivatives.
        let along = |k: usize| {
            let seeds: Vec<HyperHyperDual64> = (0..GEAR_STATES)
                .map(|i| {
                    let d = if i == k { 1.0 } else { 0.0 };
                    seeded(x[i], d, d, d)
                })
                .collect();
            let mut dx = [HyperHyperDual64::constant(0.0); GEAR_STATES];
            gear.rhs(1.0, &seeds, &seeds, &mut dx);
            (dx[PSI_DOT].eps1eps2, dx[PSI_DOT].eps1eps2eps3)
        };
        let (b_psi, c_psi) = along(PSI);
        let (b_y1, c_y1) = along(Y1);
        Ok(Linearising {
            gear,
            curvature: [b_psi, b_y1, c_psi, c_y1],
        })
    }

    /// The linearised equations at `speed`.
    pub fn at(&self, speed: f64) -> Result<Linearisation, OnsetError> {
        let lin = hopf::linearise(&self.gear, speed)?;
        let array = |m: &DMatrix<f64>| std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        let [b_psi, b_y1, c_psi, c_y1] = self.curvature;
        Ok(Linearisation {
            speed,
            psi_eq: lin.equilibrium[PSI],
            equilibrium: std::array::from_fn(|i| lin.equilibrium[i]),
            a0: array(&lin.a0),
            a1: array(&lin.a1),
            delay: if lin.has_delay() { lin.delay } else { 0.0 },
            b_psi,
            b_y1,
            c_psi,
            c_y1,
        })
    }
}

impl Linearisation {
    /// The generic analysis's form of the same linearisation.
    fn linear(&self) -> Linear {
        let matrix = |m: &[[f64; 3]; 3]| DMatrix::from_fn(3, 3, |i, j| m[i][j]);
        Linear {
            speed: self.speed,
            equilibrium: self.equilibrium.to_vec(),
            a0: matrix(&self.a0),
            a1: matrix(&self.a1),
            delay: self.delay,
        }
    }
}

/// How many roots of det Δ lie in the right half-plane: [`count_unstable`]'s count, from
/// the Routh–Hurwitz criterion where it decides, and for von Schlippe from the
/// frequencies where roots cross the imaginary axis ([`count_by_switches`]).
pub fn unstable_count(lin: &Linearisation) -> usize {
    if !lin.has_delay() {
        if let Some(n) = routh_hurwitz_unstable(&lin.a0) {
            return n;
        }
    }
    hopf::unstable_count(&lin.linear())
}

/// Counts the roots of det Δ in the right half-plane by the argument principle.
pub fn count_unstable(lin: &Linearisation) -> StabilityCount {
    hopf::count_unstable(&lin.linear())
}

/// The same count from the crossing frequencies of the delay's one channel
/// ([`hopf::count_by_switches`]); None without a delay or where that does not decide.
pub fn count_by_switches(lin: &Linearisation) -> Option<StabilityCount> {
    hopf::count_by_switches(&lin.linear())
}

/// One crossing of the imaginary axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfPoint {
    pub speed: f64,
    /// Frequency of the critical pair (rad/s).
    pub omega: f64,
    /// d Re λ / dV at the crossing: positive where the gear loses stability with speed.
    pub growth_rate_slope: f64,
    /// Normal-form coefficient c₁ (real and imaginary part) with the eigenvector below.
    pub c1: (f64, f64),
    /// First Lyapunov coefficient ℓ₁ = Re c₁ / ω.
    pub first_lyapunov: f64,
    pub criticality: Criticality,
    /// Predicted limit-cycle half-amplitudes of ψ (rad) and y₁ (m) per √(m/s) of
    /// distance from the Hopf speed, on the side where small cycles exist.
    pub amplitude_coefficient: (f64, f64),
    /// +1 if the small cycles exist above the Hopf speed, −1 below, 0 if degenerate.
    pub branch_side: i8,
    /// Unstable roots just below and just above the crossing.
    pub unstable_below: usize,
    pub unstable_above: usize,
}

impl HopfPoint {
    /// True where the equilibrium loses stability as the speed increases.
    pub fn destabilising(&self) -> bool {
        self.unstable_above > self.unstable_below
    }
}

impl HopfPoint {
    fn of_gear(c: Crossing) -> Self {
        let a = &c.amplitude_coefficients;
        HopfPoint {
            speed: c.speed,
            omega: c.omega,
            growth_rate_slope: c.growth_rate_slope,
            c1: c.c1,
            first_lyapunov: c.first_lyapunov,
            criticality: c.criticality,
            amplitude_coefficient: (a[PSI], a[Y1]),
            branch_side: c.branch_side,
            unstable_below: c.unstable_below,
            unstable_above: c.unstable_above,
        }
    }
}

/// Newton's method on det Δ(iω; V) = 0 for (V, ω).
pub fn refine_crossing(
    p: &Parameters,
    load: f64,
    speed: f64,
    omega: f64,
) -> Result<(f64, f64), OnsetError> {
    hopf::refine_crossing(&Gear::new(p, load)?, speed, omega)
}

/// A root of det Δ(λ) = 0 near `guess`, by Newton's method.
pub fn root_near(lin: &Linearisation, guess: C64) -> Result<C64, OnsetError> {
    hopf::root_near(&lin.linear(), guess)
}

/// Follows one characteristic root as the speed moves from `from_speed` (where it is
/// `root`) to `to_speed`, in small steps so that Newton's method stays on the same root.
pub fn follow_root(
    p: &Parameters,
    load: f64,
    from_speed: f64,
    root: C64,
    to_speed: f64,
) -> Result<C64, OnsetError> {
    let gear = Gear::new(p, load)?;
    let steps = 200;
    let mut lambda = root;
    for k in 1..=steps {
        let v = from_speed + (to_speed - from_speed) * k as f64 / steps as f64;
        lambda = hopf::root_near(&hopf::linearise(&gear, v)?, lambda)?;
    }
    Ok(lambda)
}

/// Every crossing of the imaginary axis for speeds in `range`, in increasing speed.
pub fn hopf_points(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
) -> Result<Vec<HopfPoint>, OnsetError> {
    // The range first, then the load, then the parameters: the order of the messages.
    hopf::check_speed_range(range)?;
    if !(load.is_finite() && load >= 0.0) {
        return Err(OnsetError::InvalidRange(format!(
            "vertical load must be >= 0 N, got {load}"
        )));
    }
    let gear = Gear::new(p, load)?;
    Ok(hopf::hopf_points(&gear, range)?
        .into_iter()
        .map(HopfPoint::of_gear)
        .collect())
}

/// Number of characteristic roots in the right half-plane at one speed.
pub fn unstable_roots(p: &Parameters, load: f64, speed: f64) -> Result<usize, OnsetError> {
    Ok(count_unstable(&linearise(p, speed, load)?).unstable)
}

/// The shimmy onset: the lowest speed in `range` at which the gear loses stability.
pub fn onset(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
) -> Result<Option<HopfPoint>, OnsetError> {
    Ok(hopf_points(p, load, range)?
        .into_iter()
        .find(HopfPoint::destabilising))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::TyreKind;

    #[test]
    fn null_vectors_annihilate_the_matrix() {
        let p = Parameters::default();
        let lin = linearise(&p, 20.0, 9000.0).unwrap();
        let ev = lin.jacobian_eigenvalues();
        let m = lin.linear().characteristic_matrix(ev[0]);
        let q = crate::hopf::null_vector(&m).unwrap();
        let r = &m * &q;
        assert!(r.norm() < 1e-8 * q.norm() * 1e5, "{r:?}");
    }

    /// The gear's shortcuts give what the generic path gives: the equilibrium solved once
    /// is Newton's at each speed, and the Jacobians are the dual-number ones.
    #[test]
    fn the_gear_equilibrium_is_the_same_at_every_speed() {
        for b0 in [0.0, 300.0, -800.0] {
            let p = Parameters {
                b0,
                ..Parameters::default()
            };
            let gear = Gear::new(&p, 9000.0).unwrap();
            for v in [0.5, 7.0, 30.0, 140.0] {
                let x = crate::hopf::equilibrium_by_newton(&gear, v, &[0.0; 3]).unwrap();
                for (a, b) in x.iter().zip(&gear.equilibrium) {
                    assert!(
                        (a - b).abs() <= 1e-14 * (1.0 + b.abs()),
                        "b0 = {b0}, V = {v}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_routh_hurwitz_count_is_the_eigenvalue_count() {
        // Random matrices with entries over ten decades, and the gear's own Jacobians
        // through and around onset: where the criterion answers, it answers as the
        // eigenvalues do; it declines only next to the imaginary axis.
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let eigen_count = |a: &[[f64; 3]; 3]| {
            Matrix3::from_fn(|i, j| a[i][j])
                .complex_eigenvalues()
                .iter()
                .filter(|l| l.re > 0.0)
                .count()
        };
        let (mut answered, mut declined) = (0, 0);
        for _ in 0..20_000 {
            let mut a = [[0.0; 3]; 3];
            for v in a.iter_mut().flatten() {
                *v = (2.0 * uniform() - 1.0) * 10f64.powf(10.0 * uniform() - 5.0);
            }
            match routh_hurwitz_unstable(&a) {
                Some(n) => {
                    assert_eq!(n, eigen_count(&a), "{a:?}");
                    answered += 1;
                }
                None => declined += 1,
            }
        }
        assert!(
            declined * 100 < answered,
            "{declined} declined of {answered}"
        );
        for tyre in [
            TyreKind::SOMIESKI,
            TyreKind::from_code(3).expect("registered"),
        ] {
            let p = Parameters {
                tyre,
                ..Parameters::default()
            };
            for k in 0..=400 {
                let v = 1.0 + 0.2 * k as f64;
                let lin = linearise(&p, v, 9000.0).unwrap();
                assert!(!lin.has_delay());
                let exact = count_unstable(&lin).unstable;
                assert_eq!(unstable_count(&lin), exact, "{tyre} at V = {v}");
                if let Some(n) = routh_hurwitz_unstable(&lin.a0) {
                    assert_eq!(n, exact, "{tyre} at V = {v}");
                }
            }
        }
        // A pair on the axis (λ = ±2i, −1): declined, not guessed.
        let on_axis = [[0.0, 1.0, 0.0], [-4.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
        assert_eq!(routh_hurwitz_unstable(&on_axis), None);
    }

    #[test]
    fn argument_count_agrees_with_eigenvalues_without_delay() {
        let p = Parameters::default();
        for v in [5.0, 15.0, 17.0, 19.0, 30.0, 80.0] {
            let mut lin = linearise(&p, v, 9000.0).unwrap();
            let exact = count_unstable(&lin).unstable;
            // A vanishing delay term routes the count through the argument principle.
            lin.delay = 1e-3;
            lin.a1[1][2] = 1e-300;
            assert_eq!(count_unstable(&lin).unstable, exact, "V = {v}");
        }
    }
}
