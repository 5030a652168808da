//! The paper's method: quasi-static sweeps of long simulations. Each speed starts from
//! the state the previous one ended in, so a sweep up and a sweep down show any
//! hysteresis. The amplitude is half peak-to-peak of ψ (and y₁) over the settled tail.

use super::{check_speed_range, AnalysisError};
use shimmy_core::model::Inputs;
use shimmy_core::params::Parameters;
use shimmy_core::simulation::Simulation;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Up,
    Down,
}

impl Direction {
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::Up => "sweep-up",
            Direction::Down => "sweep-down",
        }
    }
}

/// One speed of a sweep.
#[derive(Debug, Clone, Copy)]
pub struct SweepPoint {
    pub speed: f64,
    /// Half peak-to-peak of ψ (rad) and y₁ (m) over the recorded tail.
    pub amplitude_psi: f64,
    pub amplitude_y: f64,
    /// Mean period from the upward mean crossings of ψ (NaN when it does not oscillate).
    pub period: f64,
    pub direction: Direction,
}

#[derive(Debug, Clone, Copy)]
pub struct SweepSettings {
    /// Time simulated at each speed before recording (s).
    pub settle: f64,
    /// Recorded tail (s).
    pub record: f64,
    /// Sampling interval of the tail (s).
    pub sample: f64,
    /// Yaw angle the down-sweep starts from at the top speed (rad).
    pub down_start_psi: f64,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            settle: 3.0,
            record: 0.5,
            sample: 2e-4,
            down_start_psi: 10f64.to_radians(),
        }
    }
}

/// Evenly spaced speeds from `from` to `to` (both included) with spacing ≤ `step`.
pub fn speed_grid(from: f64, to: f64, step: f64) -> Result<Vec<f64>, AnalysisError> {
    check_speed_range(from, to)?;
    if !(step.is_finite() && step > 0.0) {
        return Err(AnalysisError::Invalid(format!(
            "speed step must be > 0 m/s, got {step}"
        )));
    }
    let n = ((to - from) / step).ceil().max(1.0) as usize;
    if n > 100_000 {
        return Err(AnalysisError::Invalid(format!(
            "{n} sweep speeds is too many: use a larger step"
        )));
    }
    Ok((0..=n)
        .map(|k| from + (to - from) * k as f64 / n as f64)
        .collect())
}

/// Half range of a sampled signal with each extremum refined by a parabola.
fn half_range(v: &[f64]) -> f64 {
    let n = v.len();
    if n < 3 {
        return 0.0;
    }
    let (mut imax, mut imin) = (0, 0);
    for i in 0..n {
        if v[i] > v[imax] {
            imax = i;
        }
        if v[i] < v[imin] {
            imin = i;
        }
    }
    let refine = |i: usize| {
        if i == 0 || i + 1 >= n {
            return v[i];
        }
        let (a, b, c) = (v[i - 1], v[i], v[i + 1]);
        let den = a - 2.0 * b + c;
        if den == 0.0 {
            b
        } else {
            b - 0.125 * (c - a) * (c - a) / den
        }
    };
    0.5 * (refine(imax) - refine(imin))
}

fn mean_period(v: &[f64], dt: f64) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mut crossings = Vec::new();
    for i in 1..v.len() {
        let (a, b) = (v[i - 1] - mean, v[i] - mean);
        if a < 0.0 && b >= 0.0 {
            crossings.push((i - 1) as f64 * dt + dt * (-a / (b - a)));
        }
    }
    if crossings.len() < 2 {
        return f64::NAN;
    }
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

/// Runs `sim` at `speed` for the settle time, then records the tail.
pub fn settle_and_measure(
    sim: &mut Simulation,
    speed: f64,
    load: f64,
    settings: &SweepSettings,
    direction: Direction,
) -> Result<SweepPoint, AnalysisError> {
    sim.set_inputs(speed, 0.0, load, 0.0);
    let t0 = sim.time();
    sim.advance_to(t0 + settings.settle)?;
    let n = (settings.record / settings.sample).ceil() as usize + 1;
    let mut psi = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    let start = sim.time();
    for k in 0..n {
        sim.advance_to(start + k as f64 * settings.sample)?;
        let x = sim.state();
        psi.push(x[0]);
        y.push(x[2]);
    }
    Ok(SweepPoint {
        speed,
        amplitude_psi: half_range(&psi),
        amplitude_y: half_range(&y),
        period: mean_period(&psi, settings.sample),
        direction,
    })
}

/// One sweep over `speeds` in the given order, starting from the parameters' initial
/// state (or from ψ = `down_start_psi` for a down-sweep). `tick` is called after each
/// speed.
pub fn sweep_one(
    p: &Parameters,
    load: f64,
    speeds: &[f64],
    direction: Direction,
    settings: &SweepSettings,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>, AnalysisError> {
    let mut q = p.clone();
    if direction == Direction::Down {
        q.psi0 = settings.down_start_psi;
        q.psi_dot0 = 0.0;
        q.y0 = 0.0;
    }
    let first = speeds
        .first()
        .copied()
        .ok_or_else(|| AnalysisError::Invalid("no speeds to sweep".into()))?;
    let mut sim = Simulation::new(q, Inputs::constant(first, load), 0.0)?;
    let mut out = Vec::with_capacity(speeds.len());
    for &v in speeds {
        out.push(settle_and_measure(&mut sim, v, load, settings, direction)?);
        tick();
    }
    Ok(out)
}

/// Up-sweep and down-sweep over `speeds` (increasing), run in parallel.
pub fn sweep(
    p: &Parameters,
    load: f64,
    speeds: &[f64],
    settings: &SweepSettings,
    tick: &(dyn Fn() + Sync),
) -> Result<(Vec<SweepPoint>, Vec<SweepPoint>), AnalysisError> {
    p.validate()?;
    if speeds.windows(2).any(|w| w[1] <= w[0]) || speeds.iter().any(|v| v.is_nan() || *v <= 0.0) {
        return Err(AnalysisError::Invalid(
            "sweep speeds must be positive and increasing".into(),
        ));
    }
    let down_speeds: Vec<f64> = speeds.iter().rev().copied().collect();
    let (up, down) = rayon::join(
        || sweep_one(p, load, speeds, Direction::Up, settings, tick),
        || sweep_one(p, load, &down_speeds, Direction::Down, settings, tick),
    );
    let mut down = down?;
    down.reverse();
    Ok((up?, down))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_grid_includes_both_ends_and_refuses_bad_input() {
        let g = speed_grid(5.0, 10.0, 2.0).unwrap();
        assert_eq!(g.len(), 4);
        assert_eq!((g[0], g[3]), (5.0, 10.0));
        assert!(speed_grid(10.0, 5.0, 1.0).is_err());
        assert!(speed_grid(-1.0, 5.0, 1.0).is_err());
        assert!(speed_grid(1.0, 5.0, 0.0).is_err());
    }

    #[test]
    fn sampled_amplitude_and_period_of_a_sine() {
        let dt = 1e-3;
        let v: Vec<f64> = (0..2000)
            .map(|k| 0.4 * (2.0 * std::f64::consts::PI * 10.0 * k as f64 * dt + 0.3).sin())
            .collect();
        assert!((half_range(&v) - 0.4).abs() < 1e-6);
        assert!((mean_period(&v, dt) - 0.1).abs() < 1e-6);
    }
}
