//! The variables only FMI 3.0 has, and the FMI 3.0 gets and sets that may name them.
//!
//! - `time`: the independent variable FMI 3.0 requires (exactly one per FMU); its value
//!   is the current communication point; it is never set.
//! - `der(<input>)` for each Real input: FMI 3.0 Co-Simulation has no
//!   `fmi3SetInputDerivatives`; an input's first derivative is an input variable of its
//!   own, with the `derivative` attribute naming the input (FMI 3.0, section 2.4.7.4:
//!   "an input … is the derivative of another input"). Setting it is what
//!   `fmi2SetRealInputDerivatives` (order 1) does, with the same meaning: the slope at the
//!   start of the next step, kept until set again.
//!
//! Value references: from [`FmuModel::fmi3_value_references_from`] on (by default 1000:
//! `time` 1000, then `der(<input>)` of Real input i at 1001 + i); every other variable
//! has the value reference it has in FMI 2.0.

#![allow(non_upper_case_globals, non_snake_case)]

use crate::instance::Instance;
use crate::model::FmuModel;
use crate::state_machine::{Call, FmuState};
use crate::types::*;
use crate::variables::{self, Binding, VarType, Variable};

/// A variable of FMI 3.0 that is not a row of the model's table.
#[derive(Debug, Clone, Copy)]
pub enum Extra {
    /// The independent variable.
    Time,
    /// The first time derivative of this input.
    Derivative(&'static Variable),
}

/// The value reference of `time`.
pub fn time_vr<M: FmuModel>() -> u32 {
    M::fmi3_value_references_from()
}

/// The value reference of `der(input)`.
pub fn derivative_vr<M: FmuModel>(input: &Variable) -> Option<u32> {
    if !M::info().capabilities.interpolates_inputs {
        return None;
    }
    match input.binding {
        Binding::Input(i) if input.var_type == VarType::Real => u32::try_from(i)
            .ok()?
            .checked_add(time_vr::<M>().checked_add(1)?),
        _ => None,
    }
}

/// The Real inputs, each with the value reference of its derivative.
pub fn derivatives<M: FmuModel>() -> impl Iterator<Item = (&'static Variable, u32)> {
    M::variables()
        .iter()
        .filter_map(|v| derivative_vr::<M>(v).map(|d| (v, d)))
}

/// What `vr` is, if it is not in the model's table.
pub fn extra<M: FmuModel>(vr: u32) -> Option<Extra> {
    if vr == time_vr::<M>() {
        return Some(Extra::Time);
    }
    derivatives::<M>()
        .find(|&(_, d)| d == vr)
        .map(|(v, _)| Extra::Derivative(v))
}

/// What `vr` is when it is not a variable of the model's table (None: a table variable,
/// or nothing).
fn resolve<M: FmuModel>(vr: u32) -> Option<Extra> {
    match variables::find(M::variables(), vr) {
        Some(_) => None,
        None => extra::<M>(vr),
    }
}

/// The name of the derivative of `input`.
pub fn derivative_name(input: &Variable) -> String {
    format!("der({})", input.name)
}

impl<M: FmuModel> Instance<M> {
    /// `fmi3GetFloat64`: the table's Real variables as `fmi2GetReal` reads them, `time`
    /// and the input derivatives.
    pub fn get_float64(&self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        let from = time_vr::<M>();
        if vrs.iter().all(|&vr| vr < from) {
            // The importer's usual call: only table variables, the FMI 2.0 path.
            return self.get_real(vrs, out);
        }
        let F = self.names().get_real;
        if let Err(s) = self.check(Call::GetValues, F) {
            return s;
        }
        for &vr in vrs {
            if resolve::<M>(vr).is_none() {
                if let Err(s) = self.lookup(F, vr, VarType::Real) {
                    return s;
                }
            }
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            match resolve::<M>(vr) {
                None => {
                    let s = self.get_values(F, &[vr], std::slice::from_mut(slot), VarType::Real);
                    if s != fmi2OK {
                        return s;
                    }
                }
                Some(Extra::Time) => *slot = self.core.time,
                Some(Extra::Derivative(input)) => {
                    let Binding::Input(i) = input.binding else {
                        return self
                            .error(F, "internal inconsistency: a derivative of a non-input");
                    };
                    match self.core.model.input_derivative(i) {
                        Some(d) => *slot = d,
                        None => {
                            return self.error(
                                F,
                                &format!(
                                    "variable '{}' (vr {vr}) cannot be read back from this model",
                                    derivative_name(input)
                                ),
                            )
                        }
                    }
                }
            }
        }
        fmi2OK
    }

    /// `fmi3SetFloat64`: the table's Real variables as `fmi2SetReal` sets them, and the
    /// input derivatives as `fmi2SetRealInputDerivatives` does; all checked before
    /// anything is applied, and applied together or not at all.
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        let from = time_vr::<M>();
        if vrs.iter().all(|&vr| vr < from) {
            return self.set_real(vrs, values);
        }
        let F = self.names().set_real;
        if let Err(s) = self.check(Call::SetValues, F) {
            return s;
        }
        let state = self.core.state;
        let mut table_vrs = Vec::with_capacity(vrs.len());
        let mut table_values = Vec::with_capacity(vrs.len());
        let mut rates = Vec::new();
        for (&vr, &value) in vrs.iter().zip(values) {
            match resolve::<M>(vr) {
                None => {
                    if let Err(s) = self.validate_set(F, vr, value, VarType::Real) {
                        return s;
                    }
                    table_vrs.push(vr);
                    table_values.push(value);
                }
                Some(Extra::Time) => {
                    return self.error(
                        F,
                        &format!(
                            "variable 'time' (vr {vr}) cannot be set: it is the independent variable (time advances only with fmi3DoStep)"
                        ),
                    )
                }
                Some(Extra::Derivative(input)) => {
                    let name = derivative_name(input);
                    // Settable when its input is (FMI 2.0: SetRealInputDerivatives).
                    let settable = matches!(
                        state,
                        FmuState::Instantiated
                            | FmuState::InitializationMode
                            | FmuState::StepComplete
                    );
                    if !settable {
                        return self.error(
                            F,
                            &format!(
                                "variable '{name}' (vr {vr}) cannot be set: not settable in state {}",
                                self.api().state_name(state)
                            ),
                        );
                    }
                    if !value.is_finite() {
                        return self.error(
                            F,
                            &format!(
                                "variable '{name}' (vr {vr}): value {value} is invalid: it must be finite; value kept at its previous setting"
                            ),
                        );
                    }
                    if let Binding::Input(i) = input.binding {
                        rates.push((i, value));
                    }
                }
            }
        }
        // Both kinds in one call: the model applies each kind atomically, so keep a
        // copy to undo the first if the second is refused.
        let backup = (!table_vrs.is_empty() && !rates.is_empty()).then(|| self.core.model.clone());
        if !table_vrs.is_empty() {
            let s = self.set_values(F, &table_vrs, &table_values, VarType::Real);
            if s != fmi2OK {
                return s;
            }
        }
        if !rates.is_empty() {
            if let Err(e) = self.core.model.set_input_derivatives(rates.into_iter()) {
                if let Some(model) = backup {
                    self.core.model = model;
                }
                return self.error(F, &e);
            }
        }
        fmi2OK
    }
}
