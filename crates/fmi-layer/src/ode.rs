//! Models that are explicit ODEs, `x' = f(p, u, x)`, `y = g(p, u, x)`: the model writes
//! the equations ([`OdeModel`]) and [`Ode`] makes it an [`FmuModel`]: it keeps the
//! parameters, inputs, input derivatives and state, applies changes all or nothing,
//! steps with the classical Runge–Kutta method, and saves and restores all of it.
//!
//! A step from `tc` to `tc + h` is `ceil(h / max_step)` equal RK4 substeps, with each
//! Real input ramped as `u(tc) + u'(tc)·(t − tc)` when the model interpolates its
//! inputs (`u'` as last set; held otherwise). The result is deterministic; it depends
//! on the communication grid only through the substep length (RK4's error, of order
//! `max_step⁴`). A model that needs step-size control or events implements
//! [`FmuModel`] itself.

use crate::codec::{Reader, Writer};
use crate::model::{FmuModel, ModelInfo, Notes, StepFailed};
use crate::variables::{Binding, Causality, Variable};
use std::fmt;
use std::marker::PhantomData;

/// The equations of an explicit ODE model. Slices are indexed by binding: `p[i]` is
/// parameter `i` of the table, `u[i]` input `i`, `y[i]` output `i`.
pub trait OdeModel: 'static {
    /// The number of continuous states.
    const STATES: usize;
    /// The longest RK4 substep (s).
    const MAX_STEP: f64;

    fn info() -> ModelInfo;
    /// The model description's one-line `description`.
    fn description() -> String;
    /// Every variable, in value-reference order.
    fn variables() -> &'static [Variable];
    /// The state at initialisation, from the parameters (and the inputs at that time).
    fn initial_state(p: &[f64], u: &[f64], x: &mut [f64]);
    /// The state derivatives.
    fn derivatives(p: &[f64], u: &[f64], x: &[f64], dx: &mut [f64]);
    /// The outputs.
    fn outputs(p: &[f64], u: &[f64], x: &[f64], y: &mut [f64]);
    /// Relations between parameters the table's ranges cannot state; an error refuses
    /// the change that led here, and nothing is applied.
    fn check(_p: &[f64]) -> Result<(), String> {
        Ok(())
    }
}

/// An [`OdeModel`] as an [`FmuModel`].
pub struct Ode<M> {
    params: Vec<f64>,
    inputs: Vec<f64>,
    /// The inputs' first time derivatives, as last set.
    rates: Vec<f64>,
    /// None before initialisation.
    state: Option<Vec<f64>>,
    model: PhantomData<fn() -> M>,
}

impl<M> Clone for Ode<M> {
    fn clone(&self) -> Self {
        Ode {
            params: self.params.clone(),
            inputs: self.inputs.clone(),
            rates: self.rates.clone(),
            state: self.state.clone(),
            model: PhantomData,
        }
    }
}

impl<M> fmt::Debug for Ode<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Ode")
            .field("params", &self.params)
            .field("inputs", &self.inputs)
            .field("rates", &self.rates)
            .field("state", &self.state)
            .finish()
    }
}

/// The start values of the variables of one kind, by binding index.
fn starts(table: &[Variable], kind: fn(Binding) -> Option<usize>) -> Vec<f64> {
    let mut values = Vec::new();
    for v in table {
        if let Some(i) = kind(v.binding) {
            values.resize(values.len().max(i + 1), 0.0);
            values[i] = v.start.unwrap_or(0.0);
        }
    }
    values
}

fn parameter(b: Binding) -> Option<usize> {
    match b {
        Binding::Parameter(i) => Some(i),
        _ => None,
    }
}

fn input(b: Binding) -> Option<usize> {
    match b {
        Binding::Input(i) => Some(i),
        _ => None,
    }
}

impl<M: OdeModel> Default for Ode<M> {
    fn default() -> Self {
        let inputs = starts(M::variables(), input);
        Ode {
            params: starts(M::variables(), parameter),
            rates: vec![0.0; inputs.len()],
            inputs,
            state: None,
            model: PhantomData,
        }
    }
}

impl<M: OdeModel> Ode<M> {
    fn interpolates() -> bool {
        M::info().capabilities.interpolates_inputs
    }

    /// The state now: before initialisation, the one initialisation would give.
    fn current(&self) -> Vec<f64> {
        self.state.clone().unwrap_or_else(|| {
            let mut x = vec![0.0; M::STATES];
            M::initial_state(&self.params, &self.inputs, &mut x);
            x
        })
    }

    fn output_count() -> usize {
        M::variables()
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .count()
    }

    /// The inputs `t` seconds into the current step.
    fn inputs_at(&self, t: f64, u: &mut [f64]) {
        for ((u, value), rate) in u.iter_mut().zip(&self.inputs).zip(&self.rates) {
            *u = value + rate * t;
        }
    }

    /// One RK4 substep of length `h` from `t` seconds into the step.
    fn substep(&self, t: f64, h: f64, x: &mut [f64], work: &mut [Vec<f64>; 6]) {
        let [u, k1, k2, k3, k4, y] = work;
        let p = &self.params;
        self.inputs_at(t, u);
        M::derivatives(p, u, x, k1);
        let along = |k: &[f64], w: f64, y: &mut [f64]| {
            for ((y, x), k) in y.iter_mut().zip(x.iter()).zip(k) {
                *y = x + w * k;
            }
        };
        self.inputs_at(t + h / 2.0, u);
        along(k1, h / 2.0, y);
        M::derivatives(p, u, y, k2);
        along(k2, h / 2.0, y);
        M::derivatives(p, u, y, k3);
        self.inputs_at(t + h, u);
        along(k3, h, y);
        M::derivatives(p, u, y, k4);
        for (j, x) in x.iter_mut().enumerate() {
            *x += h / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
    }
}

/// Reads `n` finite values.
fn finite_values(r: &mut Reader, n: usize, what: &str) -> Result<Vec<f64>, String> {
    let values = (0..n).map(|_| r.f64(what)).collect::<Result<Vec<_>, _>>()?;
    match values.iter().all(|v| v.is_finite()) {
        true => Ok(values),
        false => Err(format!("a value of the {what} is not finite")),
    }
}

impl<M: OdeModel> FmuModel for Ode<M> {
    type Outputs = Vec<f64>;

    fn info() -> ModelInfo {
        M::info()
    }

    fn description() -> String {
        M::description()
    }

    fn variables() -> &'static [Variable] {
        M::variables()
    }

    fn input(&self, index: usize) -> f64 {
        self.inputs.get(index).copied().unwrap_or(f64::NAN)
    }

    fn parameter(&self, index: usize) -> f64 {
        self.params.get(index).copied().unwrap_or(f64::NAN)
    }

    fn outputs(&self, _start_time: f64) -> Result<Vec<f64>, String> {
        let mut y = vec![0.0; Self::output_count()];
        M::outputs(&self.params, &self.inputs, &self.current(), &mut y);
        Ok(y)
    }

    fn set_values(
        &mut self,
        changes: impl Iterator<Item = (&'static Variable, f64)>,
        _initialized: bool,
        _notes: &Notes,
    ) -> Result<(), String> {
        let (mut params, mut inputs) = (self.params.clone(), self.inputs.clone());
        for (v, value) in changes {
            let slot = match v.binding {
                Binding::Parameter(i) => params.get_mut(i),
                Binding::Input(i) => inputs.get_mut(i),
                Binding::Output(_) => None,
            };
            *slot.ok_or_else(|| format!("'{}' cannot be set", v.name))? = value;
        }
        M::check(&params).map_err(|e| format!("{e}; nothing was changed"))?;
        (self.params, self.inputs) = (params, inputs);
        Ok(())
    }

    fn set_input_derivatives(
        &mut self,
        derivatives: impl Iterator<Item = (usize, f64)>,
    ) -> Result<(), String> {
        if !Self::interpolates() {
            return Err(
                "this model holds its inputs over a step (canInterpolateInputs = false)".into(),
            );
        }
        let mut rates = self.rates.clone();
        for (i, rate) in derivatives {
            *rates.get_mut(i).ok_or("no such input")? = rate;
        }
        self.rates = rates;
        Ok(())
    }

    fn input_derivative(&self, index: usize) -> Option<f64> {
        self.rates.get(index).copied()
    }

    fn initialize(&mut self, _start_time: f64) -> Result<(), String> {
        self.state = Some(self.current());
        Ok(())
    }

    fn initialized(&self) -> bool {
        self.state.is_some()
    }

    fn do_step(&mut self, current: f64, step: f64) -> Result<(), StepFailed> {
        let n = (step / M::MAX_STEP).ceil().max(1.0);
        if n > 1e9 {
            return Err(StepFailed {
                reached: current,
                why: format!(
                    "a {step} s step needs {n:e} substeps of at most {} s",
                    M::MAX_STEP
                ),
                resumable: false,
            });
        }
        let h = step / n;
        let mut x = self.current();
        let mut work: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; M::STATES]);
        work[0] = vec![0.0; self.inputs.len()];
        for i in 0..n as u64 {
            self.substep(i as f64 * h, h, &mut x, &mut work);
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(StepFailed {
                reached: current,
                why: format!(
                    "the state is not finite at t = {} s; the instance stays at t = {current} s",
                    current + step
                ),
                resumable: false,
            });
        }
        let mut inputs = self.inputs.clone();
        self.inputs_at(step, &mut inputs);
        (self.state, self.inputs) = (Some(x), inputs);
        Ok(())
    }

    fn encode(&self, w: &mut Writer) {
        w.f64s(&self.params);
        w.f64s(&self.inputs);
        w.f64s(&self.rates);
        w.bool(self.state.is_some());
        w.f64s(&self.current());
    }

    fn decode(r: &mut Reader) -> Result<Self, String> {
        let mut ode = Ode::<M>::default();
        let params = finite_values(r, ode.params.len(), "parameters")?;
        let inputs = finite_values(r, ode.inputs.len(), "inputs")?;
        ode.rates = finite_values(r, ode.rates.len(), "input derivatives")?;
        let initialized = r.bool("initialised")?;
        let state = finite_values(r, M::STATES, "state")?;
        for v in M::variables() {
            let value = match v.binding {
                Binding::Parameter(i) => params.get(i),
                Binding::Input(i) => inputs.get(i),
                Binding::Output(_) => continue,
            };
            let value = value.copied().unwrap_or(f64::NAN);
            if !v.range.is_none_or(|range| range.contains(value)) {
                return Err(format!("'{}' = {value} is outside its range", v.name));
            }
        }
        M::check(&params)?;
        (ode.params, ode.inputs) = (params, inputs);
        ode.state = initialized.then_some(state);
        Ok(ode)
    }
}
