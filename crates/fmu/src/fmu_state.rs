//! FMU state snapshots and their serialized form: the envelope (header, the FMI
//! layer's data) is written here for any model; the model writes its own part.
//!
//! Layout (all integers and floats little-endian, floats as IEEE-754 bit patterns):
//!
//! ```text
//! offset  size  field
//! 0       4     magic: the model's (NoseGearShimmy: "NGS1")
//! 4       4     format version (u32) = 4 (3 stored the parameters twice, before the
//!               FMI layer was generic over the model; 2 had no tolerance flag; 1 held
//!               5-coefficient delay segments and no integration method); an FMI 3.0
//!               instance's state has the same format with [`FMI3_TAG`] added
//!               (0x03000004), so that neither standard's instance restores the other's
//! 8       8     payload length in bytes (u64)
//! 16      8     FNV-1a 64 checksum of the payload (u64)
//! 24      n     payload
//! ```
//!
//! Payload: state-machine state (u8); start time (f64); stop time flag (u8) and value
//! (f64); current communication point and last successful time (f64); then the model's
//! part ([`FmuModel::encode`]). The gear's: simulation flag (u8), then either every
//! parameter of `PARAMETERS` (count u64, values f64) or the simulation
//! (`Simulation::write_state`, which holds the parameters: state, integrator step size,
//! FSAL derivative, solver options incl. the integration method, tyre memory incl. the
//! von Schlippe delay history of 8-coefficient segments); speed, speed rate, load, load
//! rate (f64); whether the parameter `tolerance` was set explicitly (u8).
//!
//! Decoding checks the magic, version, length, checksum, every value's range and that no
//! byte is left over; any failure is an error and produces nothing.

use super::instance::Core;
use super::model::FmuModel;
use super::state_machine::{Api, FmuState};
use super::variables::fnv1a64;
use shimmy_core::codec::{Reader, Writer};

pub const VERSION: u32 = 4;

/// Added to [`VERSION`] in the states of FMI 3.0 instances: FMI 3.0 and FMI 2.0 instances
/// of this FMU refuse each other's states by name.
pub const FMI3_TAG: u32 = 0x0300_0000;

/// The version field of the states of `api`'s instances.
pub fn version_of(api: Api) -> u32 {
    match api {
        Api::Fmi2 => VERSION,
        Api::Fmi3 => VERSION | FMI3_TAG,
    }
}

/// Why bytes are not an FMU state this build can restore.
#[derive(Debug, Clone, PartialEq)]
pub enum StateError {
    Truncated {
        len: usize,
    },
    BadMagic {
        model: &'static str,
    },
    Version {
        found: u32,
    },
    /// A state of this format saved by an instance of the other standard.
    OtherApi {
        found: Api,
        expected: Api,
    },
    Length {
        payload: usize,
        header: u64,
    },
    Checksum,
    /// A field is missing, out of range, or bytes are left over.
    Field(String),
    /// The state-machine state does not fit the data (Fatal, or initialised data in a
    /// state before initialisation).
    Inconsistent(String),
    /// The model's part was refused by the model.
    Model(String),
}

impl std::fmt::Display for StateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StateError::Truncated { len } => write!(
                f,
                "{len} bytes is shorter than the {HEADER_LEN}-byte header (truncated)"
            ),
            StateError::BadMagic { model } => write!(f, "bad magic: not a {model} FMU state"),
            StateError::Version { found } => write!(
                f,
                "format version {found} is not supported (this build reads {VERSION}; a state \
                 serialized by another version of this FMU cannot be restored)"
            ),
            StateError::OtherApi { found, expected } => write!(
                f,
                "this is a state of an {} instance of this FMU; an {} instance cannot restore \
                 it (save and restore states through the same standard's functions)",
                found.as_str(),
                expected.as_str()
            ),
            StateError::Length { payload, header } => write!(
                f,
                "payload is {payload} bytes, header says {header} (truncated or padded)"
            ),
            StateError::Checksum => f.write_str("checksum mismatch (corrupted)"),
            StateError::Field(m) | StateError::Inconsistent(m) | StateError::Model(m) => {
                f.write_str(m)
            }
        }
    }
}

impl std::error::Error for StateError {}

impl From<shimmy_core::codec::DecodeError> for StateError {
    fn from(e: shimmy_core::codec::DecodeError) -> Self {
        StateError::Field(e.0)
    }
}
pub const HEADER_LEN: usize = 24;
const FNV_SEED: u64 = 0xcbf2_9ce4_8422_2325;

/// The states in which the model has been initialised.
fn states_with_simulation(s: FmuState) -> bool {
    matches!(
        s,
        FmuState::StepComplete
            | FmuState::StepFailed
            | FmuState::StepCanceled
            | FmuState::Terminated
    )
}

/// The serialized state of an FMI 2.0 instance.
pub fn encode<M: FmuModel>(core: &Core<M>) -> Vec<u8> {
    encode_for(Api::Fmi2, core)
}

/// Reads the serialized state of an FMI 2.0 instance.
pub fn decode<M: FmuModel>(bytes: &[u8]) -> Result<Core<M>, StateError> {
    decode_for(Api::Fmi2, bytes)
}

/// The serialized state of an instance of `api`.
pub fn encode_for<M: FmuModel>(api: Api, core: &Core<M>) -> Vec<u8> {
    let mut w = Writer::new();
    w.u8(core.state as u8);
    w.f64(core.start_time);
    w.bool(core.stop_time.is_some());
    w.f64(core.stop_time.unwrap_or(0.0));
    w.f64(core.time);
    w.f64(core.last_successful_time);
    core.model.encode(&mut w);
    let payload = w.bytes;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&M::info().state_magic);
    out.extend_from_slice(&version_of(api).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a64(FNV_SEED, &payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Reads the serialized state of an instance of `api`.
pub fn decode_for<M: FmuModel>(api: Api, bytes: &[u8]) -> Result<Core<M>, StateError> {
    let info = M::info();
    if bytes.len() < HEADER_LEN {
        return Err(StateError::Truncated { len: bytes.len() });
    }
    if bytes[0..4] != info.state_magic {
        return Err(StateError::BadMagic {
            model: info.identifier,
        });
    }
    let mut h = Reader::new(&bytes[4..HEADER_LEN]);
    let version = h.u32("version")?;
    if version != version_of(api) {
        let other = match api {
            Api::Fmi2 => Api::Fmi3,
            Api::Fmi3 => Api::Fmi2,
        };
        if version == version_of(other) {
            return Err(StateError::OtherApi {
                found: other,
                expected: api,
            });
        }
        return Err(StateError::Version {
            found: version & !FMI3_TAG,
        });
    }
    let len = h.u64("length")?;
    let checksum = h.u64("checksum")?;
    let payload = &bytes[HEADER_LEN..];
    if payload.len() as u64 != len {
        return Err(StateError::Length {
            payload: payload.len(),
            header: len,
        });
    }
    if fnv1a64(FNV_SEED, payload) != checksum {
        return Err(StateError::Checksum);
    }
    let mut r = Reader::new(payload);
    let state = FmuState::from_code(r.u8("state")?)
        .ok_or_else(|| StateError::Field("invalid state code".into()))?;
    if state == FmuState::Fatal {
        // fmi2GetFMUstate is refused in Fatal: no state of this FMU holds it, and
        // restoring one must not make a healthy instance unusable.
        return Err(StateError::Inconsistent(
            "state code Fatal: no FMU state can hold it".into(),
        ));
    }
    let start_time = r.f64("start time")?;
    let has_stop = r.bool("stop flag")?;
    let stop = r.f64("stop time")?;
    let time = r.f64("time")?;
    let last_successful_time = r.f64("last successful time")?;
    if ![start_time, stop, time, last_successful_time]
        .iter()
        .all(|t| t.is_finite())
    {
        return Err(StateError::Field("times are not finite".into()));
    }
    if !has_stop && stop != 0.0 {
        // encode writes 0 there: anything else is not a state this FMU wrote.
        return Err(StateError::Field(
            "a stop time without the stop flag".into(),
        ));
    }
    let model = M::decode(&mut r).map_err(StateError::Model)?;
    r.finish()?;
    let initialized = model.initialized();
    if state != FmuState::Error && initialized != states_with_simulation(state) {
        return Err(StateError::Inconsistent(format!(
            "state {state:?} inconsistent with simulation flag {initialized}"
        )));
    }
    Ok(Core {
        state,
        start_time,
        stop_time: has_stop.then_some(stop),
        time,
        last_successful_time,
        model,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::gear::Gear;

    #[test]
    fn a_state_of_the_previous_format_is_refused_by_name() {
        let mut bytes = encode(&Core::<Gear>::default());
        bytes[4..8].copy_from_slice(&3u32.to_le_bytes());
        let e = decode::<Gear>(&bytes).unwrap_err();
        assert_eq!(e, StateError::Version { found: 3 });
        assert!(
            e.to_string()
                .contains("format version 3 is not supported (this build reads 4"),
            "{e}"
        );
        bytes[0] = b'X';
        let e = decode::<Gear>(&bytes).unwrap_err();
        assert!(
            e.to_string().contains("not a NoseGearShimmy FMU state"),
            "{e}"
        );
    }

    #[test]
    fn each_standard_refuses_the_other_standards_state_by_name() {
        let core = Core::<Gear>::default();
        let two = encode(&core);
        let three = encode_for(Api::Fmi3, &core);
        assert_eq!(&three[4..8], &0x0300_0004u32.to_le_bytes());
        assert!(decode_for::<Gear>(Api::Fmi3, &three).is_ok());
        let e = decode_for::<Gear>(Api::Fmi3, &two).unwrap_err();
        assert!(
            e.to_string().contains(
                "a state of an FMI 2.0 instance of this FMU; an FMI 3.0 instance cannot restore it"
            ),
            "{e}"
        );
        let e = decode::<Gear>(&three).unwrap_err();
        assert!(
            e.to_string()
                .contains("a state of an FMI 3.0 instance of this FMU; an FMI 2.0 instance cannot"),
            "{e}"
        );
    }

    #[test]
    fn round_trip_and_every_single_byte_corruption_is_caught() {
        let mut core = Core::<Gear>::default();
        let bytes = encode(&core);
        let back = decode::<Gear>(&bytes).unwrap();
        assert_eq!(encode(&back), bytes);
        core.state = FmuState::StepComplete;
        core.model.initialize(0.0).unwrap();
        let bytes = encode(&core);
        assert_eq!(encode(&decode::<Gear>(&bytes).unwrap()), bytes);
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(decode::<Gear>(&b).is_err(), "flip at {i}");
        }
        for n in 0..bytes.len() {
            assert!(decode::<Gear>(&bytes[..n]).is_err(), "truncated to {n}");
        }
    }
}
