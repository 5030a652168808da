//! What the FMI layer needs of a model: the [`FmuModel`] trait.
//!
//! The layer (state machine, argument checks, value-reference lookup, logging, the FMU
//! state envelope, `modelDescription.xml`) is written once, generic over this trait; a
//! model is one implementation of it (the gear: [`crate::gear::Gear`]). The split follows
//! the FMI Reference FMUs' `model.h`: the layer checks everything the variable table
//! and the standard decide (does the reference exist, has it this type, may it be set
//! in this state, is the value in its range), and calls the model only with requests
//! that passed; the model decides what only it can (relations between values, whether
//! a step succeeds) and reports failures as text, which the layer logs.

use crate::variables::Variable;
use shimmy_core::codec::{Reader, Writer};
use std::cell::Cell;
use std::fmt;

/// The fixed facts of a model, for the model description and the FMU state envelope.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelIdentifier` and `modelName`: the library's and the archive's base name.
    pub identifier: &'static str,
    /// The first four bytes of a serialized FMU state of this model.
    pub state_magic: [u8; 4],
    /// `<DefaultExperiment>`: start, stop, tolerance, step size.
    pub default_experiment: [f64; 4],
    /// Whether `fmi2GetRealOutputDerivatives` (order 1) is provided.
    pub output_derivatives: bool,
}

/// Why a step ended before its end point.
#[derive(Debug, Clone, PartialEq)]
pub struct StepFailed {
    /// The last time the model reached (it stays there, consistent).
    pub reached: f64,
    pub why: String,
}

/// Messages a model has for the importer while it serves a call: events (logged under
/// `logEvents`) and warnings (the call then returns fmi2Warning).
pub struct Notes<'a> {
    log: &'a dyn Fn(bool, &str),
    warned: Cell<bool>,
}

impl<'a> Notes<'a> {
    /// `log(is_warning, message)` sends one message.
    pub fn new(log: &'a dyn Fn(bool, &str)) -> Self {
        Notes {
            log,
            warned: Cell::new(false),
        }
    }

    pub fn event(&self, message: &str) {
        (self.log)(false, message)
    }

    pub fn warning(&self, message: &str) {
        self.warned.set(true);
        (self.log)(true, message)
    }

    pub fn warned(&self) -> bool {
        self.warned.get()
    }
}

/// A model the FMI layer can export.
///
/// Indices passed to the model are those of the variable table's bindings
/// ([`crate::variables::Binding`]): the n-th input, output or parameter.
pub trait FmuModel: Clone + Default + fmt::Debug + Send + 'static {
    /// The outputs at one instant, indexed by output index.
    type Outputs: AsRef<[f64]>;

    fn info() -> ModelInfo;

    /// The model description's one-line `description`.
    fn description() -> String;

    /// The GUID of the model's variable table (`fmi2Instantiate` checks it).
    fn guid() -> &'static str;

    /// Every variable, in value-reference order (also the order of `<ModelVariables>`).
    fn variables() -> &'static [Variable];

    /// The output index of `vr` when it is a Real output. An importer reads its outputs
    /// after every step, so this is the hottest lookup: a model may answer it from a
    /// constant table instead of the general search the default does.
    #[inline]
    fn real_output_index(vr: u32) -> Option<usize> {
        match crate::variables::find(Self::variables(), vr) {
            Some(&Variable {
                binding: crate::variables::Binding::Output(i),
                var_type: crate::variables::VarType::Real,
                ..
            }) => Some(i),
            _ => None,
        }
    }

    /// The value of input `index` as last set (or as advanced by the last step).
    fn input(&self, index: usize) -> f64;

    /// The value of parameter `index`.
    fn parameter(&self, index: usize) -> f64;

    /// The outputs at the current instant; before initialisation, those the current
    /// parameters and inputs give at the start time (an error when they give none).
    fn outputs(&self, start_time: f64) -> Result<Self::Outputs, String>;

    /// Applies `changes` (variable, value) together or not at all. Each reference was
    /// found, has the right type, may be set in the current state, and its value is in
    /// the variable's range; `initialized` says whether initialisation is over.
    fn set_values(
        &mut self,
        changes: impl Iterator<Item = (&'static Variable, f64)>,
        initialized: bool,
        notes: &Notes,
    ) -> Result<(), String>;

    /// Sets the first time derivatives of inputs (index, value; each value finite).
    fn set_input_derivatives(
        &mut self,
        derivatives: impl Iterator<Item = (usize, f64)>,
    ) -> Result<(), String>;

    /// The first time derivative of input `index` as last set, if the model can say
    /// (FMI 3.0 reads it back as the variable `der(<input>)`; FMI 2.0 has no getter).
    fn input_derivative(&self, _index: usize) -> Option<f64> {
        None
    }

    /// Where the value references of the variables only FMI 3.0 has begin: the
    /// independent variable `time` has this one, `der(<input>)` of the Real input with
    /// index i has this + 1 + i. Every variable of [`FmuModel::variables`] must have a
    /// smaller one (the FMI 3.0 model description checks it).
    fn fmi3_value_references_from() -> u32 {
        1000
    }

    /// The outputs' first time derivatives at the current instant.
    fn output_derivatives(&self) -> Result<Self::Outputs, String>;

    /// The importer's `fmi2SetupExperiment` tolerance (already checked finite and > 0).
    fn setup_experiment(&mut self, tolerance: Option<f64>, notes: &Notes);

    /// Ends initialisation at `start_time`: from here the model can step.
    fn initialize(&mut self, start_time: f64) -> Result<(), String>;

    /// Whether [`FmuModel::initialize`] has run.
    fn initialized(&self) -> bool;

    /// Advances from `current` to `current + step` (both checked by the layer).
    fn do_step(&mut self, current: f64, step: f64) -> Result<(), StepFailed>;

    /// Writes everything the model holds (the FMU state's model part).
    fn encode(&self, w: &mut Writer);

    /// Reads what [`FmuModel::encode`] wrote, checking every value.
    fn decode(r: &mut Reader) -> Result<Self, String>;
}
