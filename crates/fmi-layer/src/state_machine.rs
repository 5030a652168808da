//! The Co-Simulation state machines of FMI 2.0 and FMI 3.0 as tables: for each call, the
//! set of states in which it is allowed. The states and calls are shared; only the
//! tables differ ([`Api`] selects one).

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

/// The standard an instance was created through: it selects the state-machine table,
/// the function names in messages and the FMU-state tag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Api {
    Fmi2,
    Fmi3,
}

impl Api {
    pub fn as_str(self) -> &'static str {
        match self {
            Api::Fmi2 => "FMI 2.0",
            Api::Fmi3 => "FMI 3.0",
        }
    }

    /// How the standard names a state in messages (FMI 3.0 calls StepComplete "Step
    /// Mode"; this FMU's StepFailed is where a step that could not be completed leaves
    /// an instance in either standard).
    pub fn state_name(self, s: FmuState) -> String {
        match (self, s) {
            (Api::Fmi3, FmuState::StepComplete) => "StepMode".into(),
            _ => format!("{s:?}"),
        }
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
    /// `fmi3GetNumberOfVariableDependencies` and `fmi3GetVariableDependencies` (FMI 3.0
    /// only).
    GetVariableDependencies,
}

/// The last call: the tables have one row per call, up to this one.
const LAST_CALL: Call = Call::GetVariableDependencies;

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

/// The table (the FMI 2.0 standard, section 4.2.4, its state machine of Co-Simulation).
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
    // FMI 2.0 has no such function.
    (Call::GetVariableDependencies, 0),
];

/// How many calls the state machine distinguishes.
const CALLS: usize = LAST_CALL as usize + 1;

/// `base` with the rows of `changes` replaced.
const fn with_changes(base: &[(Call, u16)], changes: &[(Call, u16)]) -> [(Call, u16); CALLS] {
    let mut table = [(Call::SetDebugLogging, 0u16); CALLS];
    let mut i = 0;
    while i < CALLS && i < base.len() {
        table[i] = base[i];
        i += 1;
    }
    let mut j = 0;
    while j < changes.len() {
        table[changes[j].0 as usize] = changes[j];
        j += 1;
    }
    table
}

/// The FMI 3.0 Co-Simulation table (FMI 3.0, sections 3.2 and 4.2, for an FMU without
/// Event Mode, clocks or structural parameters; the masks follow the Reference FMUs'),
/// written as its differences from FMI 2.0's: StepComplete is Step Mode; StepFailed is
/// where a step that could not be completed leaves the instance (the Reference FMUs'
/// StepDiscarded). `fmi3EnterInitializationMode` takes FMI 2.0's `fmi2SetupExperiment`
/// arguments, so SetupExperiment is never allowed; start values may be read in
/// Instantiated; there are no status getters and no StepCanceled; input derivatives
/// are variables (set like inputs, as FMI 2.0 allows SetRealInputDerivatives). The
/// dependency functions are allowed in the states whose "Allowed Function Calls" list
/// them (Instantiated, Initialization Mode, Step Mode, Terminated: the standard's
/// development text since modelica/fmi-standard#2174; the released 3.0.2 lists them in
/// no state, and the Reference FMUs allow them in any): StepFailed is this FMU's Step
/// Mode after a step it could not complete.
const TABLE3: [(Call, u16); CALLS] = with_changes(
    TABLE,
    &[
        (Call::SetupExperiment, 0),
        (Call::Terminate, mask(&[StepComplete, StepFailed])),
        (
            Call::GetValues,
            mask(&[
                Instantiated,
                InitializationMode,
                StepComplete,
                StepFailed,
                Terminated,
                Error,
            ]),
        ),
        (
            Call::GetRealOutputDerivatives,
            mask(&[StepComplete, StepFailed, Terminated]),
        ),
        (
            Call::GetDirectionalDerivative,
            mask(&[InitializationMode, StepComplete, StepFailed, Terminated]),
        ),
        (Call::GetStatus, 0),
        (
            Call::GetVariableDependencies,
            mask(&[
                Instantiated,
                InitializationMode,
                StepComplete,
                StepFailed,
                Terminated,
            ]),
        ),
    ],
);

fn table(api: Api) -> &'static [(Call, u16)] {
    match api {
        Api::Fmi2 => TABLE,
        Api::Fmi3 => &TABLE3,
    }
}

/// Whether `call` is allowed in `state` (FMI 2.0).
#[inline]
pub fn allowed(call: Call, state: FmuState) -> bool {
    allowed_in(Api::Fmi2, call, state)
}

/// Whether `call` is allowed in `state` by the state machine of `api`.
#[inline]
pub fn allowed_in(api: Api, call: Call, state: FmuState) -> bool {
    // Every get, set and step asks this: the tables list the calls in declaration order
    // (a test checks it), so they are indexed, not searched.
    table(api)
        .get(call as usize)
        .is_some_and(|(c, m)| *c == call && m & state.bit() != 0)
}

/// The states `call` is allowed in (FMI 2.0; for messages).
pub fn allowed_states(call: Call) -> Vec<FmuState> {
    allowed_states_in(Api::Fmi2, call)
}

/// The states `call` is allowed in by the state machine of `api`.
pub fn allowed_states_in(api: Api, call: Call) -> Vec<FmuState> {
    FmuState::ALL
        .iter()
        .copied()
        .filter(|s| allowed_in(api, call, *s))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lists_every_call_in_declaration_order() {
        for table in [TABLE, &TABLE3[..]] {
            for (i, (call, _)) in table.iter().enumerate() {
                assert_eq!(*call as usize, i, "{call:?}");
            }
            assert_eq!(table.len(), LAST_CALL as usize + 1);
        }
    }

    #[test]
    fn key_rules_of_fmi3() {
        let a = |c, s| allowed_in(Api::Fmi3, c, s);
        assert!(a(Call::EnterInitializationMode, Instantiated));
        assert!(!a(Call::SetupExperiment, Instantiated));
        assert!(a(Call::GetValues, Instantiated));
        assert!(!a(Call::GetValues, Fatal));
        assert!(a(Call::DoStep, StepComplete));
        assert!(!a(Call::DoStep, StepFailed));
        assert!(a(Call::Terminate, StepFailed));
        assert!(!a(Call::Terminate, Instantiated));
        assert!(!a(Call::GetStatus, StepComplete));
        assert!(a(Call::FreeInstance, Fatal));
        for s in [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
        ] {
            assert!(a(Call::GetVariableDependencies, s), "{s:?}");
        }
        assert!(!a(Call::GetVariableDependencies, Error));
        assert!(!a(Call::GetVariableDependencies, Fatal));
        assert!(allowed_states(Call::GetVariableDependencies).is_empty());
        assert_eq!(Api::Fmi3.state_name(StepComplete), "StepMode");
        assert_eq!(Api::Fmi2.state_name(StepComplete), "StepComplete");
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
            Call::GetVariableDependencies,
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
