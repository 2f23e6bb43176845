//! `Feedthrough`: a trivial model whose outputs copy its inputs. It is the FFI floor for the
//! benchmarks (the cost of the export layer with no physics and no control law) and is not
//! packaged into `dist/`.

use crate::declare_variables;
use crate::fmi::codec::{StateReader, StateWriter};
use crate::fmi::model::{Diagnostics, FmuModel, ModelResult, VarDecl};
use crate::fmi::values::Values;

/// Number of inputs (and of outputs that copy them).
pub const WIDTH: usize = 10;

declare_variables! {
    pub struct Var: VARIABLES {
        U[WIDTH] => dimensionless_input("u", 0.0, "Input {i}"),
        Y[WIDTH] => dimensionless_output("y", "Copy of u[{i}]").feedthrough(),
    }
}

#[derive(Clone, Debug)]
pub struct Feedthrough;

impl FmuModel for Feedthrough {
    const IDENTIFIER: &'static str = "Feedthrough";
    const DESCRIPTION: &'static str = "Trivial model for benchmarks: y = u";
    const DOCUMENTATION: &'static str = "Outputs y[i] copy inputs u[i]; there is no state.";
    const VARIABLES: &'static [VarDecl] = VARIABLES;

    fn new(_values: &Values) -> Self {
        Feedthrough
    }

    fn initialize(&mut self, _: f64, _: &mut Values, _: &mut dyn Diagnostics) -> ModelResult {
        Ok(())
    }

    fn update_outputs(&mut self, _time: f64, v: &mut Values) {
        let u = v.get_array(Var::U);
        v.set_array(Var::Y, &u);
    }

    fn do_step(&mut self, _: f64, _: f64, _: &mut Values) -> ModelResult {
        Ok(())
    }

    fn save_state(&self, _: &mut StateWriter) {}

    fn load_state(&mut self, _: &mut StateReader) -> ModelResult {
        Ok(())
    }
}
