//! FMU state snapshots and their serialized form: the envelope (header, the FMI
//! layer's data) is written here for any model; the model writes its own part.
//!
//! Layout (all integers and floats little-endian, floats as IEEE-754 bit patterns):
//!
//! ```text
//! offset  size  field
//! 0       4     magic: the model's ([`ModelInfo::state_magic`])
//! 4       4     format version (u32): the model's payload version
//!               ([`ModelInfo::state_version`]); an FMI 3.0 instance's state has the
//!               same format with [`FMI3_TAG`] added, so that neither standard's
//!               instance restores the other's
//! 8       8     payload length in bytes (u64)
//! 16      8     FNV-1a 64 checksum of the payload (u64)
//! 24      n     payload
//! ```
//!
//! Payload: state-machine state (u8); start time (f64); stop time flag (u8) and value
//! (f64); current communication point and last successful time (f64); then the model's
//! part ([`FmuModel::encode`]). This layer's part has one layout for every model; were
//! it to change, every model's version would have to change with it.
//!
//! Decoding checks the magic, version, length, checksum, every value's range and that no
//! byte is left over; any failure is an error and produces nothing.

use super::instance::Core;
use super::model::FmuModel;
#[cfg(doc)]
use super::model::ModelInfo;
use super::state_machine::{Api, FmuState};
use super::variables::fnv1a64;
use model_values::codec::{DecodeError, Reader, Writer};

/// Added to the model's payload version ([`crate::model::ModelInfo::state_version`]) in
/// the states of FMI 3.0 instances: FMI 3.0 and FMI 2.0 instances of one FMU refuse
/// each other's states by name.
pub const FMI3_TAG: u32 = 0x0300_0000;

/// The version field of the states of `api`'s instances of model `M`.
pub fn version_of<M: FmuModel>(api: Api) -> u32 {
    let version = M::info().state_version;
    match api {
        Api::Fmi2 => version,
        Api::Fmi3 => version | FMI3_TAG,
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
        expected: u32,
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
            StateError::Version { found, expected } => write!(
                f,
                "format version {found} is not supported (this build reads {expected}; a state \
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

impl From<DecodeError> for StateError {
    fn from(e: DecodeError) -> Self {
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
    out.extend_from_slice(&version_of::<M>(api).to_le_bytes());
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
    if version != version_of::<M>(api) {
        let other = match api {
            Api::Fmi2 => Api::Fmi3,
            Api::Fmi3 => Api::Fmi2,
        };
        if version == version_of::<M>(other) {
            return Err(StateError::OtherApi {
                found: other,
                expected: api,
            });
        }
        return Err(StateError::Version {
            found: version & !FMI3_TAG,
            expected: info.state_version,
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

    type Model = crate::ode::Ode<crate::example::Oscillator>;

    #[test]
    fn a_state_of_the_previous_format_is_refused_by_name() {
        let mut bytes = encode(&Core::<Model>::default());
        let version = Model::info().state_version;
        bytes[4..8].copy_from_slice(&(version + 7).to_le_bytes());
        let e = decode::<Model>(&bytes).unwrap_err();
        assert_eq!(
            e,
            StateError::Version {
                found: version + 7,
                expected: version
            }
        );
        let both = format!(
            "format version {} is not supported (this build reads {version}",
            version + 7
        );
        assert!(e.to_string().contains(&both), "{e}");
        bytes[0] = b'X';
        let e = decode::<Model>(&bytes).unwrap_err();
        assert!(e.to_string().contains("not a Oscillator FMU state"), "{e}");
    }

    #[test]
    fn each_standard_refuses_the_other_standards_state_by_name() {
        let core = Core::<Model>::default();
        let two = encode(&core);
        let three = encode_for(Api::Fmi3, &core);
        assert_eq!(
            &three[4..8],
            &(0x0300_0000 + Model::info().state_version).to_le_bytes()
        );
        assert!(decode_for::<Model>(Api::Fmi3, &three).is_ok());
        let e = decode_for::<Model>(Api::Fmi3, &two).unwrap_err();
        assert!(
            e.to_string().contains(
                "a state of an FMI 2.0 instance of this FMU; an FMI 3.0 instance cannot restore it"
            ),
            "{e}"
        );
        let e = decode::<Model>(&three).unwrap_err();
        assert!(
            e.to_string()
                .contains("a state of an FMI 3.0 instance of this FMU; an FMI 2.0 instance cannot"),
            "{e}"
        );
    }

    #[test]
    fn round_trip_and_every_single_byte_corruption_is_caught() {
        let mut core = Core::<Model>::default();
        let bytes = encode(&core);
        let back = decode::<Model>(&bytes).unwrap();
        assert_eq!(encode(&back), bytes);
        core.state = FmuState::StepComplete;
        core.model.initialize(0.0).unwrap();
        let bytes = encode(&core);
        assert_eq!(encode(&decode::<Model>(&bytes).unwrap()), bytes);
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(decode::<Model>(&b).is_err(), "flip at {i}");
        }
        for n in 0..bytes.len() {
            assert!(decode::<Model>(&bytes[..n]).is_err(), "truncated to {n}");
        }
    }
}
