//! What a model gives the export layer: one declaration of its variables and a few
//! callbacks on plain Rust data. A model never sees a pointer, a status code or the state
//! machine; all of that is in [`crate::fmi::instance`] and [`crate::fmi::ffi`].

use super::codec::{StateReader, StateWriter};
use super::values::Values;

/// FMI 2.0 causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

/// FMI 2.0 variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    /// Set before initialization is exited, then frozen.
    Fixed,
    /// May also be changed between communication steps.
    Tunable,
    Discrete,
    Continuous,
}

/// An FMI enumeration type: items are numbered 1, 2, ... in the order given.
#[derive(Debug, PartialEq)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    /// `(name, description)` of each item; the item's value is its 1-based position.
    pub items: &'static [(&'static str, &'static str)],
}

impl EnumType {
    /// The 1-based value of the item called `name`.
    pub fn value_of(&self, name: &str) -> Option<i32> {
        self.items
            .iter()
            .position(|(n, _)| *n == name)
            .map(|i| i as i32 + 1)
    }
}

/// The FMI type of a variable. Every value is stored as `f64` in [`Values`] (exact for
/// the integers and booleans FMI 2.0 uses), and the type says which get/set calls apply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    Enumeration(&'static EnumType),
}

/// One model variable, declared once. Its value reference is its position in the model's
/// variable table, which the [`declare_variables!`](crate::declare_variables) macro also
/// gives as an enum discriminant, so names in code and references in the XML cannot drift.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarDecl {
    pub name: &'static str,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// Start value; `None` for outputs (initial = "calculated").
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    /// For outputs: whether the output depends directly on the inputs at the same
    /// communication point (direct feedthrough, declared in ModelStructure).
    pub depends_on_inputs: bool,
}

impl VarDecl {
    const fn base(
        name: &'static str,
        ty: VarType,
        causality: Causality,
        variability: Variability,
        start: Option<f64>,
        unit: Option<&'static str>,
        description: &'static str,
    ) -> Self {
        Self {
            name,
            ty,
            causality,
            variability,
            start,
            unit,
            min: None,
            max: None,
            description,
            depends_on_inputs: false,
        }
    }

    /// A fixed Real parameter (set before initialization is exited).
    pub const fn parameter(
        name: &'static str,
        start: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Self::base(
            name,
            VarType::Real,
            Causality::Parameter,
            Variability::Fixed,
            Some(start),
            Some(unit),
            description,
        )
    }

    /// A Real parameter without a unit (a dimensionless number).
    pub const fn parameter_1(name: &'static str, start: f64, description: &'static str) -> Self {
        Self::base(
            name,
            VarType::Real,
            Causality::Parameter,
            Variability::Fixed,
            Some(start),
            None,
            description,
        )
    }

    /// A fixed Integer parameter.
    pub const fn integer_parameter(
        name: &'static str,
        start: i32,
        description: &'static str,
    ) -> Self {
        Self::base(
            name,
            VarType::Integer,
            Causality::Parameter,
            Variability::Fixed,
            Some(start as f64),
            None,
            description,
        )
    }

    /// A fixed Boolean parameter.
    pub const fn boolean_parameter(
        name: &'static str,
        start: bool,
        description: &'static str,
    ) -> Self {
        Self::base(
            name,
            VarType::Boolean,
            Causality::Parameter,
            Variability::Fixed,
            Some(if start { 1.0 } else { 0.0 }),
            None,
            description,
        )
    }

    /// A fixed enumeration parameter; `start` is the item's name.
    pub const fn enumeration_parameter(
        name: &'static str,
        ty: &'static EnumType,
        start_item: i32,
        description: &'static str,
    ) -> Self {
        Self::base(
            name,
            VarType::Enumeration(ty),
            Causality::Parameter,
            Variability::Fixed,
            Some(start_item as f64),
            None,
            description,
        )
    }

    /// A continuous Real input with its start value.
    pub const fn input(
        name: &'static str,
        start: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Self::base(
            name,
            VarType::Real,
            Causality::Input,
            Variability::Continuous,
            Some(start),
            Some(unit),
            description,
        )
    }

    /// A dimensionless continuous Real input.
    pub const fn input_1(name: &'static str, start: f64, description: &'static str) -> Self {
        Self::base(
            name,
            VarType::Real,
            Causality::Input,
            Variability::Continuous,
            Some(start),
            None,
            description,
        )
    }

    /// A continuous Real output (initial = "calculated").
    pub const fn output(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self::base(
            name,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
            None,
            Some(unit),
            description,
        )
    }

    /// A dimensionless continuous Real output.
    pub const fn output_1(name: &'static str, description: &'static str) -> Self {
        Self::base(
            name,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
            None,
            None,
            description,
        )
    }

    /// A discrete Boolean output.
    pub const fn boolean_output(name: &'static str, description: &'static str) -> Self {
        Self::base(
            name,
            VarType::Boolean,
            Causality::Output,
            Variability::Discrete,
            None,
            None,
            description,
        )
    }

    /// Makes a parameter tunable: tools may change it between communication steps.
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// Declares that this output depends directly on every input (direct feedthrough).
    pub const fn feedthrough(mut self) -> Self {
        self.depends_on_inputs = true;
        self
    }

    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    pub const fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    /// Whether the standard lets an importer set this variable in `phase`.
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        match (self.causality, self.variability, phase) {
            (Causality::Output | Causality::Local, _, _) => false,
            (_, Variability::Constant, _) => false,
            (Causality::Parameter | Causality::Input, _, SetPhase::BeforeInitExit) => true,
            (Causality::Input, _, SetPhase::StepComplete) => true,
            (Causality::Parameter, Variability::Tunable, SetPhase::StepComplete) => true,
            _ => false,
        }
    }
}

/// When a set-call happens, as far as settability is concerned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    /// Instantiated or initialization mode.
    BeforeInitExit,
    /// Between communication steps.
    StepComplete,
}

/// Why a model call failed: the text is logged with the function name and, for steps, the time.
pub type ModelResult<T = ()> = Result<T, String>;

/// Messages a model may want to pass to the importer's logger (besides errors, which are the
/// `Err` of a [`ModelResult`]).
pub trait Diagnostics {
    fn warning(&mut self, message: &str);
    fn info(&mut self, message: &str);
}

/// A model exported as an FMI 2.0 Co-Simulation FMU.
///
/// The layer keeps every variable's value in [`Values`], indexed by value reference; the
/// model keeps only its internal (non-variable) state. All methods are safe Rust.
pub trait FmuModel: Clone + Send + 'static {
    /// `modelIdentifier` and `modelName`.
    const IDENTIFIER: &'static str;
    /// One line for `modelDescription.xml`'s `description`.
    const DESCRIPTION: &'static str;
    /// Longer text for `documentation/index.html` (Markdown-ish plain text, paragraphs
    /// separated by blank lines).
    const DOCUMENTATION: &'static str;
    /// The variable table, in value-reference order (see [`declare_variables!`](crate::declare_variables)).
    const VARIABLES: &'static [VarDecl];
    /// Enumeration types used by the variables, in the order they appear in the XML.
    const ENUMS: &'static [&'static EnumType] = &[];

    /// A model in its start state; `values` holds the start values.
    fn new(values: &Values) -> Self;

    /// Called by `fmi2SetupExperiment`.
    fn setup_experiment(&mut self, _tolerance: Option<f64>, _start_time: f64) {}

    /// Called by `fmi2ExitInitializationMode`, after the importer has set parameters and
    /// start values: validate them (an `Err` rejects initialization) and set up internal state.
    fn initialize(
        &mut self,
        time: f64,
        values: &mut Values,
        diag: &mut dyn Diagnostics,
    ) -> ModelResult;

    /// Recompute the outputs from the inputs, the parameters and the internal state at `time`.
    /// Called after set-calls, before get-calls, and after every step.
    fn update_outputs(&mut self, time: f64, values: &mut Values);

    /// Advance the internal state from `time` to `time + h` with the inputs held.
    /// An `Err` (e.g. a non-finite state) fails the step; outputs are then left as they were.
    fn do_step(&mut self, time: f64, h: f64, values: &mut Values) -> ModelResult;

    /// Write the internal state (not the variable values, which the layer saves).
    fn save_state(&self, w: &mut StateWriter);

    /// Read what [`save_state`](Self::save_state) wrote into `self`.
    fn load_state(&mut self, r: &mut StateReader) -> ModelResult;
}

/// Declares a model's variables once: an enum whose discriminants are the value references,
/// and the table of declarations in the same order.
///
/// ```ignore
/// declare_variables! {
///     pub enum Var: VARIABLES {
///         QRef1 => VarDecl::output("q_ref[1]", "rad", "Reference position of joint 1"),
///     }
/// }
/// ```
#[macro_export]
macro_rules! declare_variables {
    ($vis:vis enum $name:ident : $table:ident { $($variant:ident => $decl:expr),* $(,)? }) => {
        /// Value references of this model's variables (the discriminant is the reference).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(u32)]
        $vis enum $name { $($variant),* }

        /// The variable declarations, in value-reference order.
        $vis const $table: &[$crate::fmi::model::VarDecl] = &[$($decl),*];

        impl $crate::fmi::values::VarId for $name {
            #[inline]
            fn index(self) -> usize {
                self as usize
            }
        }
    };
}
