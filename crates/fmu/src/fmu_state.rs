//! FMU state snapshots and their serialized form.
//!
//! Layout (all integers and floats little-endian, floats as IEEE-754 bit patterns):
//!
//! ```text
//! offset  size  field
//! 0       4     magic "NGS1"
//! 4       4     format version (u32) = 3 (2 had no tolerance flag; 1 held
//!               5-coefficient delay segments and no integration method)
//! 8       8     payload length in bytes (u64)
//! 16      8     FNV-1a 64 checksum of the payload (u64)
//! 24      n     payload
//! ```
//!
//! Payload: state-machine state (u8); parameter count (u64) and every parameter of
//! `PARAMETERS` (f64); speed, speed rate, load, load rate (f64); start time (f64); stop
//! time flag (u8) and value (f64); current communication point and last successful time
//! (f64); whether the parameter `tolerance` was set explicitly (u8); simulation flag
//! (u8) and, if set, the simulation (`Simulation::write_state`:
//! state, integrator step size, FSAL derivative, solver options incl. the integration
//! method, tyre memory incl. the von Schlippe delay history of 8-coefficient segments).
//!
//! Decoding checks the magic, version, length, checksum, every value's range and that no
//! byte is left over; any failure is an error and produces nothing.

use super::instance::{Core, InputValues};
use super::state_machine::FmuState;
use super::variables::fnv1a64;
use shimmy_core::codec::{Reader, Writer};
use shimmy_core::params::{Parameters, PARAMETERS};
use shimmy_core::simulation::Simulation;

pub const MAGIC: &[u8; 4] = b"NGS1";
pub const VERSION: u32 = 3;
pub const HEADER_LEN: usize = 24;
const FNV_SEED: u64 = 0xcbf2_9ce4_8422_2325;

fn states_with_simulation(s: FmuState) -> bool {
    matches!(
        s,
        FmuState::StepComplete
            | FmuState::StepFailed
            | FmuState::StepCanceled
            | FmuState::Terminated
    )
}

pub fn encode(core: &Core) -> Vec<u8> {
    let mut w = Writer::new();
    w.u8(core.state as u8);
    w.u64(PARAMETERS.len() as u64);
    for spec in PARAMETERS {
        w.f64((spec.get)(&core.params));
    }
    let i = core.inputs;
    w.f64s(&[i.speed, i.speed_rate, i.load, i.load_rate]);
    w.f64(core.start_time);
    w.bool(core.stop_time.is_some());
    w.f64(core.stop_time.unwrap_or(0.0));
    w.f64(core.time);
    w.f64(core.last_successful_time);
    w.bool(core.tolerance_explicit);
    w.bool(core.sim.is_some());
    if let Some(sim) = &core.sim {
        sim.write_state(&mut w);
    }
    let payload = w.bytes;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a64(FNV_SEED, &payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

pub fn decode(bytes: &[u8]) -> Result<Core, String> {
    if bytes.len() < HEADER_LEN {
        return Err(format!(
            "{} bytes is shorter than the {HEADER_LEN}-byte header (truncated)",
            bytes.len()
        ));
    }
    if &bytes[0..4] != MAGIC {
        return Err("bad magic: not a NoseGearShimmy FMU state".into());
    }
    let mut h = Reader::new(&bytes[4..HEADER_LEN]);
    let version = h.u32("version").map_err(|e| e.0)?;
    if version != VERSION {
        return Err(format!(
            "format version {version} is not supported (this build reads {VERSION}; a state \
             serialized by another version of this FMU cannot be restored)"
        ));
    }
    let len = h.u64("length").map_err(|e| e.0)?;
    let checksum = h.u64("checksum").map_err(|e| e.0)?;
    let payload = &bytes[HEADER_LEN..];
    if payload.len() as u64 != len {
        return Err(format!(
            "payload is {} bytes, header says {len} (truncated or padded)",
            payload.len()
        ));
    }
    if fnv1a64(FNV_SEED, payload) != checksum {
        return Err("checksum mismatch (corrupted)".into());
    }
    let mut r = Reader::new(payload);
    let e = |d: shimmy_core::codec::DecodeError| d.0;
    let state = FmuState::from_code(r.u8("state").map_err(e)?).ok_or("invalid state code")?;
    if state == FmuState::Fatal {
        // fmi2GetFMUstate is refused in Fatal: no state of this FMU holds it, and
        // restoring one must not make a healthy instance unusable.
        return Err("state code Fatal: no FMU state can hold it".into());
    }
    let count = r.u64("parameter count").map_err(e)?;
    if count != PARAMETERS.len() as u64 {
        return Err(format!(
            "state holds {count} parameters, this build has {}",
            PARAMETERS.len()
        ));
    }
    let mut params = Parameters::default();
    for spec in PARAMETERS {
        let v = r.f64(spec.name).map_err(e)?;
        spec.store(&mut params, v).map_err(|x| x.to_string())?;
    }
    params.validate().map_err(|x| x.to_string())?;
    let [speed, speed_rate, load, load_rate] = r.f64s("inputs").map_err(e)?;
    let inputs = InputValues {
        speed,
        speed_rate,
        load,
        load_rate,
    };
    let valid = speed.is_finite()
        && speed >= 0.0
        && load.is_finite()
        && (0.0..=super::variables::MAX_LOAD).contains(&load)
        && speed_rate.is_finite()
        && load_rate.is_finite();
    if !valid {
        return Err("inputs are not finite and >= 0, or the load exceeds its maximum".into());
    }
    let start_time = r.f64("start time").map_err(e)?;
    let has_stop = r.bool("stop flag").map_err(e)?;
    let stop = r.f64("stop time").map_err(e)?;
    let time = r.f64("time").map_err(e)?;
    let last_successful_time = r.f64("last successful time").map_err(e)?;
    if ![start_time, stop, time, last_successful_time]
        .iter()
        .all(|t| t.is_finite())
    {
        return Err("times are not finite".into());
    }
    let tolerance_explicit = r.bool("tolerance flag").map_err(e)?;
    let has_sim = r.bool("simulation flag").map_err(e)?;
    let sim = if has_sim {
        Some(Simulation::read_state(&mut r).map_err(e)?)
    } else {
        None
    };
    r.finish().map_err(e)?;
    if let Some(sim) = &sim {
        let i = sim.inputs();
        if !(i.load.abs() <= super::variables::MAX_LOAD && i.load_rate.is_finite()) {
            return Err("the simulation's load exceeds its maximum".into());
        }
        // Individually valid values can still be inconsistent (e.g. a branch of the
        // tyre law that does not match the state): never accept a state whose outputs
        // are not finite.
        let o = sim.outputs();
        let all = o.in_order().into_iter().chain([o.speed, o.load]);
        if !all.into_iter().all(f64::is_finite) {
            return Err("the state's outputs are not finite (inconsistent state)".into());
        }
    }
    if state != FmuState::Error && has_sim != states_with_simulation(state) {
        return Err(format!(
            "state {state:?} inconsistent with simulation flag {has_sim}"
        ));
    }
    Ok(Core {
        state,
        params,
        inputs,
        start_time,
        stop_time: has_stop.then_some(stop),
        time,
        last_successful_time,
        sim,
        tolerance_explicit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_every_single_byte_corruption_is_caught() {
        let mut core = Core::default();
        let bytes = encode(&core);
        let back = decode(&bytes).unwrap();
        assert_eq!(encode(&back), bytes);
        core.state = FmuState::StepComplete;
        core.sim = Some(
            Simulation::new(
                core.params.clone(),
                shimmy_core::model::Inputs::constant(30.0, 9000.0),
                0.0,
            )
            .unwrap(),
        );
        let bytes = encode(&core);
        assert_eq!(encode(&decode(&bytes).unwrap()), bytes);
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(decode(&b).is_err(), "flip at {i}");
        }
        for n in 0..bytes.len() {
            assert!(decode(&bytes[..n]).is_err(), "truncated to {n}");
        }
    }
}
