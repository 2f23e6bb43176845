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
    pub enum Var: VARIABLES {
        U1 => VarDecl::input_1("u[1]", 0.0, "Input 1"),
        U2 => VarDecl::input_1("u[2]", 0.0, "Input 2"),
        U3 => VarDecl::input_1("u[3]", 0.0, "Input 3"),
        U4 => VarDecl::input_1("u[4]", 0.0, "Input 4"),
        U5 => VarDecl::input_1("u[5]", 0.0, "Input 5"),
        U6 => VarDecl::input_1("u[6]", 0.0, "Input 6"),
        U7 => VarDecl::input_1("u[7]", 0.0, "Input 7"),
        U8 => VarDecl::input_1("u[8]", 0.0, "Input 8"),
        U9 => VarDecl::input_1("u[9]", 0.0, "Input 9"),
        U10 => VarDecl::input_1("u[10]", 0.0, "Input 10"),
        Y1 => VarDecl::output_1("y[1]", "Copy of u[1]").feedthrough(),
        Y2 => VarDecl::output_1("y[2]", "Copy of u[2]").feedthrough(),
        Y3 => VarDecl::output_1("y[3]", "Copy of u[3]").feedthrough(),
        Y4 => VarDecl::output_1("y[4]", "Copy of u[4]").feedthrough(),
        Y5 => VarDecl::output_1("y[5]", "Copy of u[5]").feedthrough(),
        Y6 => VarDecl::output_1("y[6]", "Copy of u[6]").feedthrough(),
        Y7 => VarDecl::output_1("y[7]", "Copy of u[7]").feedthrough(),
        Y8 => VarDecl::output_1("y[8]", "Copy of u[8]").feedthrough(),
        Y9 => VarDecl::output_1("y[9]", "Copy of u[9]").feedthrough(),
        Y10 => VarDecl::output_1("y[10]", "Copy of u[10]").feedthrough(),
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
        let u: [f64; WIDTH] = v.get_array(Var::U1);
        v.set_array(Var::Y1, &u);
    }

    fn do_step(&mut self, _: f64, _: f64, _: &mut Values) -> ModelResult {
        Ok(())
    }

    fn save_state(&self, _: &mut StateWriter) {}

    fn load_state(&mut self, _: &mut StateReader) -> ModelResult {
        Ok(())
    }
}
