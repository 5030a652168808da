//! The FMI 2.0 Co-Simulation state machine as a table: for each call, the set of states
//! in which it is allowed.

/// States of an instance. `StepInProgress` is never entered: steps are synchronous.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum FmuState {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    StepFailed = 3,
    StepCanceled = 4,
    Terminated = 5,
    Error = 6,
    Fatal = 7,
}

impl FmuState {
    pub const ALL: [FmuState; 8] = [
        FmuState::Instantiated,
        FmuState::InitializationMode,
        FmuState::StepComplete,
        FmuState::StepFailed,
        FmuState::StepCanceled,
        FmuState::Terminated,
        FmuState::Error,
        FmuState::Fatal,
    ];

    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(code as usize).copied()
    }

    const fn bit(self) -> u16 {
        1 << (self as u8)
    }
}

/// Every call the state machine distinguishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    FreeInstance,
    GetValues,
    SetValues,
    FmuState,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    GetDirectionalDerivative,
    DoStep,
    CancelStep,
    GetStatus,
}

const fn mask(states: &[FmuState]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

use FmuState::*;

const ANY_BUT_FATAL: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);

/// The table (FMI 2.0, section 4.2.4, as summarised in `shared/FMI2-CS.md`).
const TABLE: &[(Call, u16)] = &[
    (Call::SetDebugLogging, ANY_BUT_FATAL),
    (Call::SetupExperiment, mask(&[Instantiated])),
    (Call::EnterInitializationMode, mask(&[Instantiated])),
    (Call::ExitInitializationMode, mask(&[InitializationMode])),
    (
        Call::Terminate,
        mask(&[StepComplete, StepFailed, StepCanceled]),
    ),
    (Call::Reset, ANY_BUT_FATAL),
    (Call::FreeInstance, ANY_BUT_FATAL | Fatal.bit()),
    (
        Call::GetValues,
        mask(&[
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]),
    ),
    // Further restricted per variable (see `Instance::check_settable`).
    (
        Call::SetValues,
        mask(&[Instantiated, InitializationMode, StepComplete]),
    ),
    (Call::FmuState, ANY_BUT_FATAL),
    (
        Call::SetRealInputDerivatives,
        mask(&[Instantiated, InitializationMode, StepComplete]),
    ),
    (
        Call::GetRealOutputDerivatives,
        mask(&[StepComplete, StepFailed, StepCanceled, Terminated]),
    ),
    (
        Call::GetDirectionalDerivative,
        mask(&[
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]),
    ),
    (Call::DoStep, mask(&[StepComplete])),
    // Only allowed while a step is in progress, which never happens here.
    (Call::CancelStep, 0),
    (
        Call::GetStatus,
        mask(&[StepComplete, StepFailed, StepCanceled, Terminated]),
    ),
];

/// Whether `call` is allowed in `state`.
#[inline]
pub fn allowed(call: Call, state: FmuState) -> bool {
    // Every get, set and step asks this: the table lists the calls in declaration order
    // (a test checks it), so it is indexed, not searched.
    TABLE
        .get(call as usize)
        .is_some_and(|(c, m)| *c == call && m & state.bit() != 0)
}

/// The states `call` is allowed in (for messages).
pub fn allowed_states(call: Call) -> Vec<FmuState> {
    FmuState::ALL
        .iter()
        .copied()
        .filter(|s| allowed(call, *s))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lists_every_call_in_declaration_order() {
        for (i, (call, _)) in TABLE.iter().enumerate() {
            assert_eq!(*call as usize, i, "{call:?}");
        }
        assert_eq!(TABLE.len(), Call::GetStatus as usize + 1);
    }

    #[test]
    fn every_call_has_a_row() {
        for call in [
            Call::SetDebugLogging,
            Call::SetupExperiment,
            Call::EnterInitializationMode,
            Call::ExitInitializationMode,
            Call::Terminate,
            Call::Reset,
            Call::FreeInstance,
            Call::GetValues,
            Call::SetValues,
            Call::FmuState,
            Call::SetRealInputDerivatives,
            Call::GetRealOutputDerivatives,
            Call::GetDirectionalDerivative,
            Call::DoStep,
            Call::CancelStep,
            Call::GetStatus,
        ] {
            assert_eq!(
                TABLE.iter().filter(|(c, _)| *c == call).count(),
                1,
                "{call:?}"
            );
        }
    }

    #[test]
    fn key_rules_of_the_standard() {
        assert!(allowed(Call::DoStep, StepComplete));
        assert!(!allowed(Call::DoStep, InitializationMode));
        assert!(!allowed(Call::DoStep, StepFailed));
        assert!(!allowed(Call::GetValues, Instantiated));
        assert!(allowed(Call::GetValues, Error));
        assert!(allowed(Call::FreeInstance, Fatal));
        assert!(!allowed(Call::Reset, Fatal));
        assert!(!allowed(Call::SetupExperiment, InitializationMode));
        for s in FmuState::ALL {
            assert_eq!(FmuState::from_code(s as u8), Some(s));
        }
        assert_eq!(FmuState::from_code(8), None);
    }
}
