//! Soak: random V(t) through 0 and up to 100 m/s and random F_z(t) >= 0, through the
//! C API with communication steps 1e-4..0.1 s and fmi2SetRealInputDerivatives ramps,
//! for each tyre model. Checked: every step fmi2OK and all outputs finite; the tyre
//! memory (von Schlippe delay history) and the serialized state stay bounded; at random
//! points the state is serialized, a segment is run, the state restored (in the same
//! instance, and sometimes in a fresh one) and the segment re-run: bit-identical.
//!
//! CI: `SOAK_SECONDS` simulated seconds per tyre model (default 600). Long run:
//! `SOAK_HOURS=1` (one simulated hour per tyre model).

mod reliability_support;

use nose_gear_shimmy::fmi::types::*;
use reliability_support::*;
use std::time::Instant;

/// Largest tyre-memory length and serialized state size allowed (far above what the
/// bounded history needs; a leak would grow with simulated time without limit).
const MAX_MEMORY_LEN: usize = 4096;
const MAX_STATE_BYTES: usize = 1 << 20;

fn run_segment(u: &Unit, seg: &Segment, t: &mut f64, record: &mut Vec<u64>) {
    u.set_inputs(seg.speed, seg.load);
    u.set_rates(seg.speed_rate, seg.load_rate);
    for _ in 0..seg.steps {
        let s = u.step(*t, seg.h);
        assert_eq!(s, fmi2OK, "t = {t}, {seg:?}: {}", u.sink.last());
        *t += seg.h;
        let o = u.outputs();
        assert!(o.iter().all(|x| x.is_finite()), "t = {t}: {o:?}");
        record.extend(o.iter().map(|x| x.to_bits()));
    }
}

/// Resident set size of this process in bytes (Linux), if known.
fn rss_bytes() -> Option<usize> {
    let text = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: usize = text.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

fn soak(tyre: i32, seconds: f64, seed: u64) {
    let wall = Instant::now();
    let rss0 = rss_bytes();
    let mut rng = Rng::new(seed);
    let u = Unit::initialised("soak", tyre, 0.0, 9000.0);
    let mut t = 0.0;
    let (mut steps, mut replays, mut cross) = (0usize, 0usize, 0usize);
    let (mut max_mem, mut max_bytes) = (0usize, 0usize);
    let mut next_report = 600.0;
    while t < seconds {
        let seg = random_segment(&mut rng, t, seconds);
        let replay = rng.chance(0.05);
        let saved = replay.then(|| u.serialized());
        let t_start = t;
        let mut first = Vec::new();
        run_segment(&u, &seg, &mut t, &mut first);
        steps += seg.steps;
        if let Some(bytes) = saved {
            // Same instance.
            let mut again = Vec::new();
            let mut t2 = t_start;
            u.restore(&bytes);
            run_segment(&u, &seg, &mut t2, &mut again);
            assert!(
                first == again,
                "replay at t = {t_start} differs (tyre {tyre})"
            );
            assert_eq!(t2.to_bits(), t.to_bits());
            replays += 1;
            if rng.chance(0.3) {
                // A fresh instance continues identically from the serialized state.
                let v = Unit::new("soak-copy");
                v.restore(&bytes);
                let mut t3 = t_start;
                let mut third = Vec::new();
                run_segment(&v, &seg, &mut t3, &mut third);
                assert!(first == third, "fresh-instance replay at {t_start} differs");
                cross += 1;
            }
        }
        max_mem = max_mem.max(u.memory_len());
        if rng.chance(0.1) {
            max_bytes = max_bytes.max(u.serialized().len());
        }
        assert!(
            u.memory_len() <= MAX_MEMORY_LEN,
            "memory {}",
            u.memory_len()
        );
        assert!(max_bytes <= MAX_STATE_BYTES, "state {max_bytes} bytes");
        if t >= next_report {
            eprintln!(
                "soak tyre {tyre}: t = {t:.0} s, {steps} steps, memory {} (max {max_mem}), {:.0} s wall",
                u.memory_len(),
                wall.elapsed().as_secs_f64()
            );
            next_report += 600.0;
        }
    }
    let rss_growth = match (rss0, rss_bytes()) {
        (Some(a), Some(b)) => b.saturating_sub(a),
        _ => 0,
    };
    // Both tests may run in parallel threads of one process: a generous bound.
    assert!(rss_growth < 64 << 20, "RSS grew by {rss_growth} bytes");
    eprintln!(
        "soak tyre {tyre}: RSS growth {} kB; {t:.1} simulated s, {steps} communication steps, {replays} save/restore replays ({cross} in a fresh instance), max tyre memory {max_mem} samples, max serialized state {max_bytes} bytes, {:.1} s wall",
        rss_growth / 1024,
        wall.elapsed().as_secs_f64()
    );
}

fn seconds() -> f64 {
    match std::env::var("SOAK_HOURS") {
        Ok(h) => h.trim().parse::<f64>().expect("SOAK_HOURS") * 3600.0,
        Err(_) => env_or("SOAK_SECONDS", 600.0),
    }
}

/// Every tyre model of the registry, each with its own seed (a new tyre soaks with its row).
#[test]
fn soak_every_tyre_model() {
    for kind in nose_gear_shimmy::TyreKind::all() {
        let code = kind.code();
        soak(
            code as i32,
            seconds(),
            env_or("SOAK_SEED", 11) + code as u64 - 1,
        );
    }
}
