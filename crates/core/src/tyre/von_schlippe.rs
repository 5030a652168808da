//! von Schlippe's stretched-string tyre: loads linear in the front and rear contact
//! deflections, the rear contact point following the front one 2a of travel later.
//!
//! The delay is a distance, not a time, because the speed is an input that varies and
//! may reach zero. The front point's lateral position Y₁ is kept against travelled
//! distance s as the integrator's own dense output, step by step, so reading Y₁(s − 2a)
//! is as accurate as the integration itself.
//!
//! On a moving airframe the trace stays on the ground while the gear frame moves over
//! it: what is kept is the trace's position on the ground, G = Y₁ + D, with D the
//! ground's drift across the airframe under the front contact
//! ([`ContactState::ground_drift`]), and the rear point meets it at G(s − 2a) − D.
//! Taking the drift at the front contact for the whole contact line neglects the
//! frame's turn over the contact length (docs/model.md, "von Schlippe on a moving
//! airframe").

use super::{ContactState, LawInputs, Regime, TyreLoads, TyreModel};
use crate::codec::{DecodeError, Reader, Writer};
use crate::integrator::{
    eval_dense, eval_dense_short_chain, eval_dense_slope, DenseCoefficients, DenseOutput,
    DENSE_TERMS,
};
use crate::model::plus;
use crate::params::{Parameters, TyreKind};
use crate::scalar::Scalar;
use std::sync::atomic::{AtomicUsize, Ordering};

const PSI: usize = 0;
const Y1: usize = 2;
const S: usize = 3;

/// How many generations of the start-up kink are stepped onto exactly: each pass through
/// the delay smooths the kink by one derivative, so after these the integrator's order
/// is no longer affected.
const START_KINK_GENERATIONS: usize = 5;
/// The same for a jump of the inputs during the run.
const INPUT_KINK_GENERATIONS: usize = 3;
const MAX_PENDING_BREAKPOINTS: usize = 64;
/// Steps that together travel less than this fraction of 2a are merged into one linear
/// segment: it bounds the memory when the wheel crawls or stands still.
const MERGE_FRACTION: f64 = 1e-3;

/// One stretch of the trace: s(θ) and Y₁(θ), θ ∈ [0, 1], in the integrator's dense-output
/// form. A step is stored as its continuous extension; merged short steps are stored as
/// straight lines (only the first two coefficients non-zero), so Y₁ is linear in s.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    s: DenseCoefficients,
    y: DenseCoefficients,
    /// 1/travel when distance is linear in θ (constant speed over the step): θ is then
    /// one multiplication. Worked out once here: a division in every lookup sat on the
    /// critical path of every right-hand-side evaluation.
    per_travel: Option<f64>,
    /// Where the following segment starts (+∞ for the newest), kept here so that a
    /// lookup confirms its segment from this one's fields alone.
    next_start: f64,
}

impl Segment {
    fn new(s: DenseCoefficients, y: DenseCoefficients) -> Self {
        let curvature: f64 = s[2..].iter().map(|c| c.abs()).sum();
        // At constant speed the higher coefficients are the rounding of the stages'
        // differences, a few ulps of the distance itself (which grows with the run),
        // not of the step's travel: below that, s(θ) cannot be told from a line.
        let rounding = 16.0 * f64::EPSILON * (s[0].abs() + s[1].abs());
        let straight = curvature <= 1e-14 * s[1].abs() + rounding;
        Segment {
            s,
            y,
            per_travel: (straight && s[1] > 0.0).then(|| 1.0 / s[1]),
            next_start: f64::INFINITY,
        }
    }

    fn line(s0: f64, s1: f64, y0: f64, y1: f64) -> Self {
        let mut s = [0.0; DENSE_TERMS];
        let mut y = [0.0; DENSE_TERMS];
        (s[0], s[1]) = (s0, s1 - s0);
        (y[0], y[1]) = (y0, y1 - y0);
        Segment::new(s, y)
    }
    fn start(&self) -> f64 {
        self.s[0]
    }
    fn end(&self) -> f64 {
        self.s[0] + self.s[1]
    }
    fn start_value(&self) -> f64 {
        self.y[0]
    }
    fn end_value(&self) -> f64 {
        self.y[0] + self.y[1]
    }
    /// Whether this is the last segment that starts at or before `target`: the one a
    /// lookup of `target` reads.
    fn covers(&self, target: f64) -> bool {
        self.start() <= target && target < self.next_start
    }

    /// Y₁ at `target` ≥ start; past the end (a gap of rounding size before the next
    /// segment, or beyond the newest) the end value.
    fn value_at(&self, target: f64) -> f64 {
        if target >= self.end() {
            self.end_value()
        } else {
            let theta = match self.per_travel {
                Some(per_travel) => ((target - self.s[0]) * per_travel).clamp(0.0, 1.0),
                None => solve_theta(&self.s, target),
            };
            eval_dense_short_chain(&self.y, theta)
        }
    }
}

/// θ ∈ [0, 1] with s(θ) = target, for a non-decreasing step polynomial s(θ).
fn solve_theta(s: &DenseCoefficients, target: f64) -> f64 {
    let (s0, s1) = (s[0], s[0] + s[1]);
    if s1 <= s0 {
        // No travel over the segment: the latest position laid there counts.
        return 1.0;
    }
    let mut theta = ((target - s0) / (s1 - s0)).clamp(0.0, 1.0);
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let tol = 4.0 * f64::EPSILON * s1.abs().max(1.0);
    for _ in 0..60 {
        let f = eval_dense(s, theta) - target;
        if f.abs() <= tol {
            break;
        }
        if f > 0.0 {
            hi = theta;
        } else {
            lo = theta;
        }
        let slope = eval_dense_slope(s, theta);
        let newton = theta - f / slope;
        theta = if slope > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= f64::EPSILON {
            break;
        }
    }
    theta
}

/// Where the last lookup found its segment, as an index into the live segments. The
/// delayed point moves forward with the solution, so the next lookup almost always
/// finds its segment there or in the next one: that check replaces a binary search,
/// whose unpredictable branches cost more than the rest of a right-hand-side
/// evaluation. A cache only: never compared, serialized or trusted (every hint is
/// checked, and a wrong one falls back to the search, which gives the same segment).
#[derive(Debug, Default)]
struct Cursor(AtomicUsize);

impl Cursor {
    fn get(&self) -> usize {
        self.0.load(Ordering::Relaxed)
    }
    fn set(&self, index: usize) {
        self.0.store(index, Ordering::Relaxed)
    }
}

impl Clone for Cursor {
    fn clone(&self) -> Self {
        Cursor(AtomicUsize::new(self.get()))
    }
}

impl PartialEq for Cursor {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Where the front contact point laid the trace on the ground, G = Y₁ + D, against
/// travelled distance, over the last 2a.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DelayHistory {
    /// Y₁ on the straight trace laid before the start (s ≤ start).
    initial: f64,
    start: f64,
    /// Segments in order of distance; those before `first` are forgotten and dropped
    /// in bulk, which keeps lookups on one contiguous slice.
    segments: Vec<Segment>,
    first: usize,
    /// Distances where the solution has derivative jumps still ahead.
    breakpoints: Vec<f64>,
    delay: f64,
    cursor: Cursor,
}

impl DelayHistory {
    pub fn reset(&mut self, s: f64, value: f64, delay: f64) {
        self.initial = value;
        self.start = s;
        self.delay = delay;
        self.segments.clear();
        self.first = 0;
        self.breakpoints.clear();
        for k in 1..=START_KINK_GENERATIONS {
            self.breakpoints.push(s + delay * k as f64);
        }
    }

    fn live(&self) -> &[Segment] {
        &self.segments[self.first..]
    }

    pub fn len(&self) -> usize {
        self.segments.len() - self.first
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Y₁ at distance `target`; where several instants share a distance (the wheel
    /// stood still) the latest one is taken, as the trace keeps the last position laid.
    #[inline]
    pub fn value_at(&self, target: f64) -> f64 {
        if target <= self.start {
            return self.initial;
        }
        let live = self.live();
        let hint = self.cursor.get();
        if let Some(seg) = live.get(hint) {
            if seg.covers(target) {
                return seg.value_at(target);
            }
        }
        if let Some(seg) = live.get(hint + 1) {
            if seg.covers(target) {
                self.cursor.set(hint + 1);
                return seg.value_at(target);
            }
        }
        self.value_by_search(target)
    }

    /// [`Self::value_at`] when the cursor's segment and the next do not hold the target.
    #[cold]
    fn value_by_search(&self, target: f64) -> f64 {
        let live = self.live();
        // How many live segments start at or before the target.
        let idx = live.partition_point(|seg| seg.start() <= target);
        self.cursor.set(idx.saturating_sub(1));
        match idx.checked_sub(1).and_then(|i| live.get(i)) {
            Some(seg) => seg.value_at(target),
            None => live.first().map_or(self.initial, Segment::start_value),
        }
    }

    /// Appends one accepted step and forgets what lies more than one delay behind.
    pub fn push_step(&mut self, s: DenseCoefficients, y: DenseCoefficients) {
        let new = Segment::new(s, y);
        let merge_below = MERGE_FRACTION * self.delay;
        let live_len = self.len();
        match self.segments.last_mut() {
            Some(last) if live_len > 0 && (new.end() - last.start()) < merge_below => {
                *last = Segment::line(last.start(), new.end(), last.start_value(), new.end_value());
            }
            _ => {
                if let Some(last) = self.segments.last_mut() {
                    last.next_start = new.start();
                }
                self.segments.push(new);
            }
        }
        let now = self.segments.last().map_or(self.start, Segment::end);
        let keep_from = now - self.delay;
        let mut forgotten = 0;
        while self.len() > 1 && self.segments[self.first].end() < keep_from {
            self.first += 1;
            forgotten += 1;
        }
        if self.first > 64 && self.first * 2 > self.segments.len() {
            self.segments.drain(..self.first);
            self.first = 0;
        }
        // The cursor indexes the live slice: keep it on the same segment.
        self.cursor.set(self.cursor.get().saturating_sub(forgotten));
        let passed = now + 1e-12 * now.abs().max(1.0);
        if self.breakpoints.iter().any(|&b| b <= passed) {
            self.breakpoints.retain(|&b| b > passed);
        }
    }

    pub fn next_breakpoint(&self, s: f64) -> Option<f64> {
        let ahead = s + 1e-12 * s.abs().max(1.0);
        self.breakpoints
            .iter()
            .copied()
            .filter(|&b| b > ahead)
            .fold(None, |m: Option<f64>, b| Some(m.map_or(b, |m| m.min(b))))
    }

    pub fn note_discontinuity(&mut self, s: f64) {
        for k in 1..=INPUT_KINK_GENERATIONS {
            if self.breakpoints.len() >= MAX_PENDING_BREAKPOINTS {
                break;
            }
            self.breakpoints.push(s + self.delay * k as f64);
        }
    }

    fn write(&self, w: &mut Writer) {
        w.f64(self.initial);
        w.f64(self.start);
        w.f64(self.delay);
        let live = self.live();
        w.u64(live.len() as u64);
        for seg in live {
            w.f64s(&seg.s);
            w.f64s(&seg.y);
        }
        w.u64(self.breakpoints.len() as u64);
        w.f64s(&self.breakpoints);
    }

    fn read(r: &mut Reader) -> Result<Self, DecodeError> {
        let initial = r.f64("history initial value")?;
        let start = r.f64("history start")?;
        let delay = r.f64("history delay")?;
        let n = r.len("history segments", 16 * DENSE_TERMS)?;
        let mut segments = Vec::with_capacity(n);
        for _ in 0..n {
            let s = r.f64s("segment distance")?;
            segments.push(Segment::new(s, r.f64s("segment position")?));
        }
        let nb = r.len("history breakpoints", 8)?;
        if nb > MAX_PENDING_BREAKPOINTS + START_KINK_GENERATIONS {
            return Err(DecodeError(format!("{nb} history breakpoints is too many")));
        }
        let mut breakpoints = Vec::with_capacity(nb);
        for _ in 0..nb {
            breakpoints.push(r.f64("breakpoint")?);
        }
        let all_finite = [initial, start, delay].iter().all(|v| v.is_finite())
            && breakpoints.iter().all(|v| v.is_finite())
            && segments
                .iter()
                .all(|g| g.s.iter().chain(g.y.iter()).all(|v| v.is_finite()));
        let ordered = segments.windows(2).all(|w| w[0].start() <= w[1].start());
        for i in 1..segments.len() {
            segments[i - 1].next_start = segments[i].start();
        }
        if !all_finite || !ordered || delay <= 0.0 {
            return Err(DecodeError("inconsistent delay history".into()));
        }
        Ok(DelayHistory {
            initial,
            start,
            segments,
            first: 0,
            breakpoints,
            delay,
            cursor: Cursor::default(),
        })
    }
}

#[derive(Debug, Clone)]
pub struct VonSchlippe {
    history: DelayHistory,
    /// What the loads need of the parameters at every evaluation, worked out when they
    /// are set: the string's load gains, the delay 2a, and ±(e + a) of the rear point.
    gains: (f64, f64),
    delay: f64,
    rear_psi_weight: f64,
    front_psi_weight: f64,
}

/// Load gains of the string: F_y = gain_f·(y₁ + y₂), M_z = gain_m·(y₁ − y₂).
fn gains(p: &Parameters) -> (f64, f64) {
    let gain_f = p.cvs * (p.a + p.sigma);
    let gain_m = p.cvs * (p.a * p.a / 3.0 + p.sigma * (p.a + p.sigma));
    (gain_f, gain_m)
}

impl VonSchlippe {
    pub fn new(p: &Parameters) -> Self {
        let mut tyre = VonSchlippe {
            history: DelayHistory::default(),
            gains: (0.0, 0.0),
            delay: 0.0,
            rear_psi_weight: 0.0,
            front_psi_weight: 0.0,
        };
        tyre.configure(p);
        tyre
    }

    /// Y₁, the front contact point in the gear frame: what the memory records.
    #[inline]
    fn front<S: Scalar>(&self, _p: &Parameters, psi: S, y1: S) -> S {
        y1 + psi * self.front_psi_weight
    }

    /// The string's loads, the rear deflection y₂ = Y₂ − s·ψ(e + a) from the delayed
    /// front position Y₂.
    #[inline]
    fn law<S: Scalar>(&self, _p: &Parameters, x: &LawInputs<S>, _regime: Regime) -> TyreLoads<S> {
        let y2 = x.delayed_front - x.psi * self.rear_psi_weight;
        let (gain_f, gain_m) = self.gains;
        TyreLoads {
            fy: (x.y1 + y2) * gain_f,
            mz: (x.y1 - y2) * gain_m,
        }
    }

    /// Where the trace laid 2a of travel ago lies in the gear frame now: its ground
    /// position less the drift since ([`ContactState::ground_drift`]). A subtraction of
    /// +0 (the gear on fixed ground) keeps every bit, a −0 included, so no test for it
    /// sits in every evaluation.
    #[inline]
    fn delayed_front(&self, x: &ContactState) -> f64 {
        self.history.value_at(x.s - self.delay) - x.ground_drift
    }

    /// The rear contact deflection y₂ at the given state.
    pub fn rear_at(&self, _p: &Parameters, x: &ContactState) -> f64 {
        self.delayed_front(x) - x.psi * self.rear_psi_weight
    }

    pub fn history(&self) -> &DelayHistory {
        &self.history
    }
}

impl TyreModel for VonSchlippe {
    fn kind(&self) -> TyreKind {
        TyreKind::VON_SCHLIPPE
    }

    fn configure(&mut self, p: &Parameters) {
        self.gains = gains(p);
        self.delay = 2.0 * p.a;
        self.rear_psi_weight = p.kinematics.sign() * (p.e + p.a);
        self.front_psi_weight = p.kinematics.sign() * (p.e - p.a);
    }

    fn loads(&self, p: &Parameters, x: &ContactState, regime: Regime) -> TyreLoads {
        self.law(p, &LawInputs::of(x, self.delayed_front(x)), regime)
    }

    crate::tyre_law_entries!(with memory);

    fn delay_distance(&self, _p: &Parameters) -> Option<f64> {
        Some(self.delay)
    }

    fn reset(&mut self, p: &Parameters, x: &ContactState) {
        let front = plus(self.front(p, x.psi, x.y1), x.ground_drift);
        self.history.reset(x.s, front, 2.0 * p.a);
    }

    fn records_steps(&self) -> bool {
        true
    }

    fn accept_step(
        &mut self,
        _p: &Parameters,
        step: &DenseOutput,
        ground_drift: Option<&DenseCoefficients>,
    ) {
        let w = self.front_psi_weight;
        let mut front = [0.0; DENSE_TERMS];
        for (k, f) in front.iter_mut().enumerate() {
            *f = step.coeff[Y1][k] + w * step.coeff[PSI][k];
        }
        if let Some(drift) = ground_drift {
            for (f, d) in front.iter_mut().zip(drift) {
                *f += d;
            }
        }
        self.history.push_step(step.coeff[S], front);
    }

    fn max_step(&self, p: &Parameters, v_max: f64) -> f64 {
        // A stage never reads ahead of the stored history.
        if v_max > 0.0 {
            2.0 * p.a / v_max
        } else {
            f64::INFINITY
        }
    }

    fn next_breakpoint(&self, s: f64) -> Option<f64> {
        self.history.next_breakpoint(s)
    }

    fn note_discontinuity(&mut self, _p: &Parameters, s: f64) {
        self.history.note_discontinuity(s);
    }

    fn memory_len(&self) -> usize {
        self.history.len()
    }

    fn write_memory(&self, w: &mut Writer) {
        self.history.write(w);
    }

    fn read_memory(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        self.history = DelayHistory::read(r)?;
        Ok(())
    }

    fn clone_box(&self) -> Box<dyn TyreModel> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_step(s0: f64, ds: f64, y0: f64, dy: f64) -> (DenseCoefficients, DenseCoefficients) {
        let seg = Segment::line(s0, s0 + ds, y0, y0 + dy);
        (seg.s, seg.y)
    }

    #[test]
    fn history_reads_the_initial_trace_then_the_stored_steps() {
        let mut h = DelayHistory::default();
        h.reset(0.0, 0.5, 0.2);
        assert_eq!(h.value_at(-1.0), 0.5);
        let (s, y) = linear_step(0.0, 0.1, 0.5, 0.1);
        h.push_step(s, y);
        assert!((h.value_at(0.05) - 0.55).abs() < 1e-15);
        assert!((h.value_at(0.1) - 0.6).abs() < 1e-15);
    }

    #[test]
    fn a_lookup_finds_the_segment_a_search_finds_whatever_the_cursor_says() {
        // Steps of varied length, some of zero travel (the wheel stood still), and
        // lookups in a scrambled order: each must equal the binary search's answer.
        let mut h = DelayHistory::default();
        h.reset(0.0, 0.0, 0.2);
        let mut s0 = 0.0;
        for k in 0..300 {
            let ds = [0.003, 0.0, 0.011, 0.0007, 0.02][k % 5];
            let (s, y) = linear_step(s0, ds, k as f64, 1.0);
            h.push_step(s, y);
            s0 += ds;
        }
        let searched = |target: f64| {
            let fresh = h.clone();
            fresh.cursor.set(fresh.len() + 7);
            fresh.value_at(target)
        };
        let (lo, hi) = (s0 - 0.25, s0 + 0.01);
        let mut state = 12345u64;
        for i in 0..5000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            // Mostly forward in small moves, as the integrator reads; sometimes a jump.
            let target = if i % 7 == 0 {
                lo + u * (hi - lo)
            } else {
                lo + (i as f64 / 5000.0) * (hi - lo)
            };
            assert_eq!(
                h.value_at(target).to_bits(),
                searched(target).to_bits(),
                "{target}"
            );
        }
    }

    #[test]
    fn memory_stays_bounded_when_the_wheel_stands_still() {
        let mut h = DelayHistory::default();
        h.reset(0.0, 0.0, 0.2);
        for k in 0..100_000 {
            let (s, y) = linear_step(1.0, 0.0, k as f64, 1.0);
            h.push_step(s, y);
        }
        assert!(h.len() <= 2, "{}", h.len());
        // The latest position laid at that distance is what the rear point meets.
        assert_eq!(h.value_at(1.0), 100_000.0);
        for k in 0..100_000 {
            let s0 = 1.0 + k as f64 * 1e-6;
            let (s, y) = linear_step(s0, 1e-6, 0.0, 0.0);
            h.push_step(s, y);
        }
        assert!(h.len() <= 2 * 1000 + 2, "{}", h.len());
    }

    #[test]
    fn steady_yaw_gives_the_rear_deflections_and_moment_signs_of_each_convention() {
        // docs/model.md: settled at constant ψ, y₁ = σψ and y₂ = (σ − 2a)ψ as published,
        // y₂ = (σ + 2a)ψ with the consistent signs; the moment about the swivel then
        // pushes the wheel away (published) or centres it (consistent).
        use crate::params::Kinematics;
        let psi = 0.01;
        for (kin, y2_expected, moment_sign) in [
            (Kinematics::AsPublished, (0.3 - 0.2) * psi, 1.0),
            (Kinematics::Consistent, (0.3 + 0.2) * psi, -1.0),
        ] {
            let p = Parameters {
                kinematics: kin,
                ..Parameters::default()
            };
            let y1 = p.sigma * psi;
            let tyre = VonSchlippe::new(&p);
            // A straight trace: the front position a contact length ago is today's.
            let front = tyre.front(&p, psi, y1);
            let y2 = front - psi * tyre.rear_psi_weight;
            assert!((y2 - y2_expected).abs() < 1e-15, "{kin:?}: {y2}");
            let inputs = LawInputs {
                psi,
                psi_dot: 0.0,
                y1,
                fz: 9000.0,
                delayed_front: front,
            };
            let m = tyre.law(&p, &inputs, 0).swivel_moment(p.e);
            assert_eq!(m.signum(), moment_sign, "{kin:?}: {m}");
        }
    }

    #[test]
    fn serialized_history_round_trips_and_rejects_garbage() {
        let mut h = DelayHistory::default();
        h.reset(0.0, 0.1, 0.2);
        let (s, y) = linear_step(0.0, 0.05, 0.1, 0.02);
        h.push_step(s, y);
        let mut w = Writer::new();
        h.write(&mut w);
        let back = DelayHistory::read(&mut Reader::new(&w.bytes)).unwrap();
        assert_eq!(back, h);
        for cut in 0..w.bytes.len() {
            assert!(DelayHistory::read(&mut Reader::new(&w.bytes[..cut])).is_err());
        }
    }
}
