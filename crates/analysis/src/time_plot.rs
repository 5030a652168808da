//! The figure of one simulated run, as `shimmy simulate --plot` draws it: ψ(t) and, below
//! it, F_y(t) and M_z(t), with the speed on a second axis when it ramps.
//!
//! A run may hold millions of samples; each signal is kept as the smallest and largest
//! value of each of a few thousand equal stretches of time ([`Envelope`]), which draws
//! the same picture as every sample (a dense oscillation fills the same band) in memory
//! that does not grow with the duration.

use super::plot::{LineStyle, Panel, TopAxis};
use shimmy_core::time_history::Sample;

/// Stretches per signal: more than a figure's width in pixels.
const BUCKETS: usize = 4000;

/// Min/max per stretch of `per_bucket` samples, in time order.
#[derive(Debug, Clone)]
pub struct Envelope {
    per_bucket: usize,
    in_bucket: usize,
    low: (f64, f64),
    high: (f64, f64),
    points: Vec<(f64, f64)>,
}

impl Envelope {
    /// For a run of `samples` samples.
    pub fn new(samples: usize) -> Self {
        Envelope {
            per_bucket: samples.div_ceil(BUCKETS).max(1),
            in_bucket: 0,
            low: (0.0, f64::INFINITY),
            high: (0.0, f64::NEG_INFINITY),
            points: Vec::with_capacity(2 * BUCKETS.min(samples) + 2),
        }
    }

    pub fn push(&mut self, t: f64, value: f64) {
        if value < self.low.1 {
            self.low = (t, value);
        }
        if value > self.high.1 {
            self.high = (t, value);
        }
        self.in_bucket += 1;
        if self.in_bucket == self.per_bucket {
            self.close_bucket();
        }
    }

    fn close_bucket(&mut self) {
        if self.in_bucket == 0 {
            return;
        }
        let (a, b) = if self.low.0 <= self.high.0 {
            (self.low, self.high)
        } else {
            (self.high, self.low)
        };
        self.points.push(a);
        if b != a {
            self.points.push(b);
        }
        self.in_bucket = 0;
        self.low = (0.0, f64::INFINITY);
        self.high = (0.0, f64::NEG_INFINITY);
    }

    pub fn finish(mut self) -> Vec<(f64, f64)> {
        self.close_bucket();
        self.points
    }
}

/// The three signals of a run, each as its envelope.
#[derive(Debug, Clone)]
pub struct RunFigure {
    psi_deg: Envelope,
    fy: Envelope,
    mz: Envelope,
}

impl RunFigure {
    pub fn new(samples: usize) -> Self {
        RunFigure {
            psi_deg: Envelope::new(samples),
            fy: Envelope::new(samples),
            mz: Envelope::new(samples),
        }
    }

    pub fn push(&mut self, s: &Sample) {
        self.psi_deg.push(s.time, s.outputs.psi.to_degrees());
        self.fy.push(s.time, s.outputs.fy);
        self.mz.push(s.time, s.outputs.mz);
    }

    /// The panels, stacked: ψ, F_y, M_z against time. `title` names the run; with a
    /// speed ramp `speed = Some((V at t = 0, dV/dt))`, the top of the ψ panel shows V.
    pub fn panels(self, title: &str, speed: Option<(f64, f64)>) -> Vec<Panel> {
        let mut psi = Panel::new(
            &format!("Yaw angle ψ: {title}"),
            "time t (s)",
            "yaw angle ψ (deg)",
        );
        psi.add("", self.psi_deg.finish(), LineStyle::Thin, 0);
        if let Some((v0, rate)) = speed.filter(|(_, rate)| *rate != 0.0) {
            psi.top_axis = Some(TopAxis {
                label: "forward speed V (m/s)".into(),
                scale: rate,
                offset: v0,
            });
        }
        let mut fy = Panel::new("Side force F_y", "time t (s)", "side force F_y (N)");
        fy.add("", self.fy.finish(), LineStyle::Thin, 1);
        let mut mz = Panel::new(
            "Aligning moment M_z",
            "time t (s)",
            "aligning moment M_z (N·m)",
        );
        mz.add("", self.mz.finish(), LineStyle::Thin, 2);
        vec![psi, fy, mz]
    }
}

/// A taxi run of the gear on the aircraft: the gear's yaw ψ, the aircraft's yaw rate r
/// and its lateral deviation from the runway axis against time, the speed on a second
/// axis, and the time at which the speed passes the onset marked in each panel.
#[derive(Debug, Clone)]
pub struct TaxiFigure {
    psi_deg: Envelope,
    yaw_rate_deg: Envelope,
    deviation: Envelope,
}

impl TaxiFigure {
    pub fn new(samples: usize) -> Self {
        TaxiFigure {
            psi_deg: Envelope::new(samples),
            yaw_rate_deg: Envelope::new(samples),
            deviation: Envelope::new(samples),
        }
    }

    /// One sample: time (s), ψ (rad), r (rad/s), lateral deviation (m).
    pub fn push(&mut self, t: f64, psi: f64, yaw_rate: f64, deviation: f64) {
        self.psi_deg.push(t, psi.to_degrees());
        self.yaw_rate_deg.push(t, yaw_rate.to_degrees());
        self.deviation.push(t, deviation);
    }

    /// The three panels. `speed = (V at t = 0, dV/dt)`; `onset = (time, label)` marks
    /// when the speed passes the onset.
    pub fn panels(self, title: &str, speed: (f64, f64), onset: Option<(f64, &str)>) -> Vec<Panel> {
        let signals = [
            (
                format!("Nose-gear yaw ψ: {title}"),
                "gear yaw ψ (deg)",
                self.psi_deg,
            ),
            (
                "Aircraft yaw rate r".to_string(),
                "yaw rate r (deg/s)",
                self.yaw_rate_deg,
            ),
            (
                "Lateral deviation from the runway axis".to_string(),
                "deviation y (m)",
                self.deviation,
            ),
        ];
        let mut panels = Vec::new();
        for (k, (heading, label, envelope)) in signals.into_iter().enumerate() {
            let mut panel = Panel::new(&heading, "time t (s)", label);
            let points = envelope.finish();
            let (low, high) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                    (l.min(p.1), h.max(p.1))
                });
            panel.add("", points, LineStyle::Thin, k);
            if let Some((t, name)) = onset.filter(|_| low < high) {
                panel.add(name, vec![(t, low), (t, high)], LineStyle::Dashed, 6);
            }
            if k == 0 && speed.1 != 0.0 {
                panel.top_axis = Some(TopAxis {
                    label: "forward speed V (m/s)".into(),
                    scale: speed.1,
                    offset: speed.0,
                });
            }
            panels.push(panel);
        }
        panels
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_keeps_each_stretchs_extremes_in_time_order_and_stays_small() {
        let n = 1_000_003;
        let mut e = Envelope::new(n);
        let signal = |k: usize| ((k as f64) * 0.37).sin() * (1.0 + k as f64 * 1e-6);
        for k in 0..n {
            e.push(k as f64, signal(k));
        }
        let per = e.per_bucket;
        let points = e.finish();
        assert!(points.len() <= 2 * BUCKETS + 2, "{}", points.len());
        assert!(points.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        // The first stretch's extremes, worked out directly.
        let first: Vec<f64> = (0..per).map(signal).collect();
        let lo = first.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = first.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let got: Vec<f64> = points[..2].iter().map(|p| p.1).collect();
        assert!(
            got.contains(&lo) && got.contains(&hi),
            "{got:?} vs {lo}, {hi}"
        );
        // The overall extremes survive.
        let all_hi = (0..n).map(signal).fold(f64::NEG_INFINITY, f64::max);
        assert!(points.iter().any(|p| p.1 == all_hi));
    }

    #[test]
    fn a_short_run_keeps_every_sample() {
        let mut e = Envelope::new(5);
        for k in 0..5 {
            e.push(k as f64, k as f64 * 2.0);
        }
        assert_eq!(
            e.finish(),
            vec![(0.0, 0.0), (1.0, 2.0), (2.0, 4.0), (3.0, 6.0), (4.0, 8.0)]
        );
    }
}
