//! A model behind the layer with its variable values, type-erased so that one `Instance` type
//! and one set of C functions serve every model.

use std::any::Any;

use super::codec::{StateReader, StateWriter};
use super::model::{Diagnostics, FmuModel, MessageBuffer, Product, VarDecl, scalar_name};
use super::values::Values;

/// A model behind the layer, with its variable values; type-erased so that one `Instance`
/// type and one set of C functions serve every model.
pub trait ModelHost: Send {
    fn decls(&self) -> &'static [VarDecl];
    fn values(&self) -> &Values;
    fn values_mut(&mut self) -> &mut Values;
    fn reset(&mut self);
    fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64);
    fn initialize(&mut self, time: f64, diag: &mut dyn Diagnostics) -> Result<(), String>;
    fn update_outputs(&mut self, time: f64);
    fn do_step(&mut self, time: f64, h: f64) -> Result<(), String>;
    /// See [`FmuModel::step_warning`].
    fn step_warning(&mut self, out: &mut MessageBuffer) -> bool;
    fn save_state(&self, w: &mut StateWriter);
    fn load_state(&mut self, r: &mut StateReader) -> Result<(), String>;
    fn clone_box(&self) -> Box<dyn ModelHost>;
    /// Copies `other` into `self` if both host the same model.
    fn assign_from(&mut self, other: &dyn ModelHost) -> bool;
    fn as_any(&self) -> &dyn Any;
    // Model Exchange: see the hooks of [`FmuModel`].
    fn enter_model_exchange(&mut self, time: f64, diag: &mut dyn Diagnostics)
    -> Result<(), String>;
    fn continuous_states(&self, x: &mut [f64]);
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String>;
    fn derivatives(&mut self, time: f64, dx: &mut [f64]) -> Result<(), String>;
    fn completed_integrator_step(&mut self, time: f64);
    #[allow(clippy::too_many_arguments)]
    fn jacobian_product(
        &mut self,
        time: f64,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
        product: Product,
    ) -> Result<(), String>;
}

/// The generic host of one [`FmuModel`].
#[derive(Clone)]
pub struct Host<M: FmuModel> {
    model: M,
    values: Values,
    /// What `fmi2Reset` returns to: the model and the values as instantiated.
    initial: Box<(M, Values)>,
}

impl<M: FmuModel> Host<M> {
    /// A built-in model at the start values of its declarations.
    pub fn new() -> Self {
        let values = Values::from_start(M::VARIABLES);
        Self::from_parts(M::new(&values), values)
    }

    /// A model as built from a description, at the given start values (what reset returns to).
    pub fn from_parts(model: M, values: Values) -> Self {
        Self {
            initial: Box::new((model.clone(), values.clone())),
            model,
            values,
        }
    }
}

impl<M: FmuModel> Default for Host<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: FmuModel> ModelHost for Host<M> {
    fn decls(&self) -> &'static [VarDecl] {
        M::VARIABLES
    }
    fn values(&self) -> &Values {
        &self.values
    }
    fn values_mut(&mut self) -> &mut Values {
        &mut self.values
    }
    fn reset(&mut self) {
        self.model.clone_from(&self.initial.0);
        self.values.clone_from(&self.initial.1);
    }
    fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64) {
        self.model.setup_experiment(tolerance, start_time);
    }
    fn initialize(&mut self, time: f64, diag: &mut dyn Diagnostics) -> Result<(), String> {
        self.model.initialize(time, &mut self.values, diag)
    }
    fn update_outputs(&mut self, time: f64) {
        self.model.update_outputs(time, &mut self.values);
    }
    fn do_step(&mut self, time: f64, h: f64) -> Result<(), String> {
        self.model.do_step(time, h, &mut self.values)
    }
    fn step_warning(&mut self, out: &mut MessageBuffer) -> bool {
        self.model.step_warning(out)
    }
    fn save_state(&self, w: &mut StateWriter) {
        w.f64s(self.values.as_slice());
        self.model.save_state(w);
    }
    fn load_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        r.f64s_into(self.values.as_mut_slice())?;
        if let Some((i, _)) = self
            .values
            .as_slice()
            .iter()
            .enumerate()
            .find(|(_, x)| !x.is_finite())
        {
            return Err(format!(
                "serialized state holds a non-finite value for {}",
                scalar_name(M::VARIABLES, i).unwrap_or_default()
            ));
        }
        self.model.load_state(r)
    }
    fn clone_box(&self) -> Box<dyn ModelHost> {
        Box::new(self.clone())
    }
    fn assign_from(&mut self, other: &dyn ModelHost) -> bool {
        match other.as_any().downcast_ref::<Self>() {
            Some(o) => {
                self.model.clone_from(&o.model);
                self.values.clone_from(&o.values);
                true
            }
            None => false,
        }
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn enter_model_exchange(
        &mut self,
        time: f64,
        diag: &mut dyn Diagnostics,
    ) -> Result<(), String> {
        self.model
            .enter_model_exchange(time, &mut self.values, diag)
    }
    fn continuous_states(&self, x: &mut [f64]) {
        self.model.continuous_states(x);
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.model.set_continuous_states(x)
    }
    fn derivatives(&mut self, time: f64, dx: &mut [f64]) -> Result<(), String> {
        self.model.derivatives(time, &self.values, dx)
    }
    fn completed_integrator_step(&mut self, time: f64) {
        self.model.completed_integrator_step(time, &mut self.values);
    }
    fn jacobian_product(
        &mut self,
        time: f64,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
        product: Product,
    ) -> Result<(), String> {
        self.model
            .jacobian_product(time, &self.values, unknowns, knowns, seed, out, product)
    }
}
