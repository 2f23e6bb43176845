//! What a model gives the export layer: one declaration of its variables and a few
//! callbacks on plain Rust data. A model never sees a pointer, a status code or the state
//! machine; all of that is in [`crate::fmi::instance`] and [`crate::fmi::v2::ffi`].
//!
//! # Declaring variables
//!
//! A model lists its variables once, with [`declare_variables!`](crate::declare_variables):
//! one line per scalar, one line per array.
//!
//! ```ignore
//! declare_variables! {
//!     pub struct Var: VARIABLES {
//!         Tau[2] => input("tau", 0.0, "N.m", "Torque applied at joint {i}"),
//!         Q0[2] => parameter("q0", 0.0, "rad", "Initial angle of joint {i}")
//!             .start_each(&[0.7, -0.1]),
//!         Energy => output("energy", "J", "Total mechanical energy"),
//!     }
//! }
//! ```
//!
//! - `Tau[2]` declares an array of two elements. FMI 2 sees them as the scalar variables
//!   `tau[1]`, `tau[2]` (structured naming), at consecutive value references; in the
//!   description `{i}` is the element's index. An FMI 3 face declares the same line as one
//!   array variable `tau` with `<Dimension start="2"/>`.
//! - Value references follow the order of the lines: `tau[1]` = 0, `tau[2]` = 1, `q0[1]` = 2,
//!   ... The model never writes one: `Var::Tau` is an [`Array<2>`](super::values::Array)
//!   handle and `Var::Energy` a [`Scalar`](super::values::Scalar) handle, and
//!   [`Values`] reads and writes through them with the sizes in the types
//!   (`values.get_array(Var::Tau)` is a `[f64; 2]`; `Var::Q0.element(2)` is `q0[2]`).
//! - Start values are the same for every element unless given per element
//!   ([`VarDecl::start_each`]); element descriptions that differ by more than the index are
//!   given with [`VarDecl::describe_each`].
//! - A model generic over its number of joints `N` declares `Q[N] => ...` in
//!   `pub struct Var<const N: usize>: VARIABLES { ... }`; the table and the handles are then
//!   associated items of `Var<N>`, fixed per monomorphisation, so a model dispatched on `N`
//!   once at instantiation keeps static sizes on every call.

use super::codec::{StateReader, StateWriter};
pub use super::logging::MessageBuffer;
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
    /// The FMI value of the item at position `ordinal` (from 0) of `items`.
    pub const fn value_at(ordinal: usize) -> i32 {
        ordinal as i32 + 1
    }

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

/// How many values a declared variable holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// One value, named as declared (`energy`).
    Scalar,
    /// `n` values. FMI 2 sees `n` scalar variables `name[1]` ... `name[n]` (structured
    /// naming); an FMI 3 face declares one array variable with `<Dimension start="n"/>`.
    Array(usize),
}

/// A signal bus: inputs or outputs that are connected together, such as a robot's joint
/// states. An FMI 3 face lists each bus of a model as a terminal (`terminalsAndIcons.xml`), so
/// that a tool connects the bus of one FMU to the bus of the same name of another at once.
#[derive(Debug, PartialEq, Eq)]
pub struct Bus {
    /// The terminal's name (`joint_states`).
    pub name: &'static str,
    pub description: &'static str,
}

/// What a variable is to the model's sample clock. A model whose state changes only at sample
/// instants `t0 + k Ts` (a sampled-data controller) declares `Ts` once, on the parameter that
/// holds it; an FMI 3 face then declares a periodic input clock of that interval, under which
/// the outputs computed at the samples are clocked variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// Not part of the sampling.
    Unsampled,
    /// The parameter holding the sample period `Ts`, s (a scalar Real parameter; one per model).
    Period,
    /// An output computed at the sample instants and held between them.
    Clocked,
}

/// The start value of a declared variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// None: the value is computed (outputs, `initial="calculated"`).
    Calculated,
    /// The same start value for every element.
    Value(f64),
    /// One start value per element of an array (as many as it has elements).
    Each(&'static [f64]),
}

/// One declared model variable: a scalar, or an array declared on one line. Its value
/// references follow from its position in the model's table (see
/// [`declare_variables!`](crate::declare_variables)), which also gives the typed handles the
/// model reads and writes it by, so names in code and references in the XML cannot drift.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarDecl {
    /// The name, without index (`q` for `q[1]` ... `q[n]`).
    pub name: &'static str,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub start: Start,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// One line; in an array's description `{i}` stands for the element's index (1-based),
    /// so `"Angle of joint {i}"` describes `q[2]` as `"Angle of joint 2"`.
    pub description: &'static str,
    /// Element descriptions that differ by more than the index (one per element); they
    /// replace [`description`](Self::description) for the scalar variables of FMI 2.
    pub element_descriptions: Option<&'static [&'static str]>,
    /// For outputs: whether the output depends directly on the inputs at the same
    /// communication point (direct feedthrough, declared in ModelStructure).
    pub depends_on_inputs: bool,
    pub shape: Shape,
    /// The signal bus the variable belongs to, if any (FMI 3 terminals; FMI 2 ignores it).
    pub bus: Option<&'static Bus>,
    /// Its part in the model's sampling (FMI 3 clocks; FMI 2 ignores it).
    pub sampling: Sampling,
    /// For the derivative of a continuous state (Model Exchange): which state, element by
    /// element (see [`VarDecl::derivative`]).
    pub derivative: Option<Derivative>,
}

/// What a derivative variable is the derivative of: element `k` of the declaration is the
/// time derivative of the state at value reference `of + k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Derivative {
    /// Value reference of the first element of the state (a continuous Real output).
    pub of: usize,
    /// Element `k` equals the variable at value reference `equals + k` (`der(q) = dq`), so it
    /// depends on that state alone; `None`: it depends on every state and input.
    pub equals: Option<usize>,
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
            start: match start {
                Some(x) => Start::Value(x),
                None => Start::Calculated,
            },
            unit,
            min: None,
            max: None,
            description,
            element_descriptions: None,
            depends_on_inputs: false,
            shape: Shape::Scalar,
            bus: None,
            sampling: Sampling::Unsampled,
            derivative: None,
        }
    }

    /// The time derivative of the continuous state whose first element has value reference
    /// `of` (a continuous Real output of as many elements), for Model Exchange. `name` is
    /// the state's name wrapped in `der( )`: `der(q_true)`, whose FMI 2 elements are
    /// `der(q_true[1])`, ...; a local variable computed from the state and the inputs.
    pub const fn derivative(
        name: &'static str,
        of: usize,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        let mut d = Self::base(
            name,
            VarType::Real,
            Causality::Local,
            Variability::Continuous,
            None,
            Some(unit),
            description,
        );
        d.derivative = Some(Derivative { of, equals: None });
        d
    }

    /// Declares a derivative equal, element by element, to the variable at value reference
    /// `vr` and up (a state: `der(q) = dq`), so that its dependencies are that state alone.
    pub const fn equal_to(mut self, vr: usize) -> Self {
        match self.derivative {
            Some(d) => {
                self.derivative = Some(Derivative {
                    of: d.of,
                    equals: Some(vr),
                })
            }
            None => panic!("only a derivative is declared equal to a state"),
        }
        self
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
    pub const fn dimensionless_parameter(
        name: &'static str,
        start: f64,
        description: &'static str,
    ) -> Self {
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

    /// A fixed enumeration parameter starting at item `start` of `ty` (its position in
    /// `ty.items`, from 0; the FMI value is one more).
    pub const fn enumeration_parameter(
        name: &'static str,
        ty: &'static EnumType,
        start: usize,
        description: &'static str,
    ) -> Self {
        assert!(
            start < ty.items.len(),
            "the start item must be an item of the type"
        );
        Self::base(
            name,
            VarType::Enumeration(ty),
            Causality::Parameter,
            Variability::Fixed,
            Some(EnumType::value_at(start) as f64),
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
    pub const fn dimensionless_input(
        name: &'static str,
        start: f64,
        description: &'static str,
    ) -> Self {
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
    pub const fn dimensionless_output(name: &'static str, description: &'static str) -> Self {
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

    /// A discrete Integer output.
    pub const fn integer_output(name: &'static str, description: &'static str) -> Self {
        Self::base(
            name,
            VarType::Integer,
            Causality::Output,
            Variability::Discrete,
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

    /// Puts the variable on signal bus `bus` (an FMI 3 terminal).
    pub const fn on_bus(mut self, bus: &'static Bus) -> Self {
        self.bus = Some(bus);
        self
    }

    /// Declares this parameter as the model's sample period (see [`Sampling::Period`]).
    pub const fn sample_period(mut self) -> Self {
        assert!(
            matches!(self.causality, Causality::Parameter) && matches!(self.ty, VarType::Real),
            "the sample period is a Real parameter"
        );
        self.sampling = Sampling::Period;
        self
    }

    /// Declares this output as computed at the sample instants (see [`Sampling::Clocked`]).
    pub const fn clocked(mut self) -> Self {
        assert!(
            matches!(self.causality, Causality::Output),
            "only outputs are clocked"
        );
        self.sampling = Sampling::Clocked;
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

    /// Start values per element (replacing the constructor's start value), for an array
    /// whose start values come from a default vector or differ per element.
    pub const fn start_each(mut self, starts: &'static [f64]) -> Self {
        self.start = Start::Each(starts);
        self
    }

    /// Descriptions per element, for an array whose elements differ by more than the index.
    pub const fn describe_each(mut self, descriptions: &'static [&'static str]) -> Self {
        self.element_descriptions = Some(descriptions);
        self
    }

    /// The declaration with its shape, checked: per-element starts and descriptions must
    /// have one entry per element (a violation fails the build where the table is a const).
    pub const fn shaped(mut self, shape: Shape) -> Self {
        self.shape = shape;
        let n = self.element_count();
        if let Start::Each(s) = self.start {
            assert!(
                matches!(shape, Shape::Array(_)) && s.len() == n,
                "start_each needs one start value per element of an array"
            );
        }
        if let Some(d) = self.element_descriptions {
            assert!(
                matches!(shape, Shape::Array(_)) && d.len() == n,
                "describe_each needs one description per element of an array"
            );
        }
        assert!(
            !matches!(self.sampling, Sampling::Period) || matches!(shape, Shape::Scalar),
            "the sample period is a scalar"
        );
        self
    }

    /// Number of values (of FMI 2 scalar variables): 1 for a scalar.
    pub const fn element_count(&self) -> usize {
        match self.shape {
            Shape::Scalar => 1,
            Shape::Array(n) => n,
        }
    }

    /// Start value of element `k` (0-based; 0 for a scalar).
    pub const fn start_of(&self, k: usize) -> Option<f64> {
        match self.start {
            Start::Calculated => None,
            Start::Value(x) => Some(x),
            Start::Each(s) => Some(s[k]),
        }
    }

    /// The FMI 2 scalar variable of element `k` (0-based; 0 for a scalar).
    pub fn element(&self, k: usize) -> ScalarVariable {
        let mut v = self.blank();
        self.element_into(k, &mut v);
        v
    }

    /// The full name of element `k`: `q[2]` for element 2 of array `q`, the name of a scalar.
    pub fn write_name(&self, k: usize, out: &mut String) {
        // A derivative array `der(x)` has the elements `der(x[k])`.
        if let (Some(_), Shape::Array(_), Some(inner)) = (
            self.derivative,
            self.shape,
            self.name
                .strip_prefix("der(")
                .and_then(|n| n.strip_suffix(')')),
        ) {
            let _ = std::fmt::Write::write_fmt(out, format_args!("der({inner}[{}])", k + 1));
            return;
        }
        match self.shape {
            Shape::Scalar => out.push_str(self.name),
            // Writing to a String cannot fail.
            Shape::Array(_) => {
                let _ = std::fmt::Write::write_fmt(out, format_args!("{}[{}]", self.name, k + 1));
            }
        }
    }

    /// A variable of this declaration's kind with no name, description, start or bounds yet.
    fn blank(&self) -> ScalarVariable {
        ScalarVariable {
            name: String::new(),
            ty: self.ty,
            causality: self.causality,
            variability: self.variability,
            start: None,
            unit: None,
            min: None,
            max: None,
            description: String::new(),
            depends_on_inputs: self.depends_on_inputs,
            derivative: None,
        }
    }

    /// [`element`](Self::element) written over `v`, reusing its strings: what a loop over
    /// every element (the GUID) uses, so that it allocates once, not twice per element.
    pub fn element_into(&self, k: usize, v: &mut ScalarVariable) {
        self.element_into_labelled(k, v, &[]);
    }

    /// Whether `labels` name the elements of this declaration: an array as long as the
    /// labels, described with `{i}` (see [`ModelInfo::element_labels`](crate::fmi::registry::ModelInfo::element_labels)).
    pub fn labelled_by(&self, labels: &[String]) -> bool {
        matches!(self.shape, Shape::Array(n) if n == labels.len() && n > 0)
            && self.element_descriptions.is_none()
            && self.description.contains("{i}")
    }

    /// [`element_into`](Self::element_into), where `{i}` stands for element `k`'s label when
    /// `labels` name this array's elements ([`labelled_by`](Self::labelled_by)).
    pub fn element_into_labelled(&self, k: usize, v: &mut ScalarVariable, labels: &[String]) {
        use std::fmt::Write;
        v.name.clear();
        v.description.clear();
        self.write_name(k, &mut v.name);
        let label = self.labelled_by(labels).then(|| labels[k].as_str());
        match (self.shape, self.element_descriptions) {
            (Shape::Scalar, _) => v.description.push_str(self.description),
            (Shape::Array(_), Some(d)) => v.description.push_str(d[k]),
            (Shape::Array(_), None) => {
                let mut parts = self.description.split("{i}");
                v.description.push_str(parts.next().unwrap_or(""));
                for part in parts {
                    // Writing to a String cannot fail.
                    let _ = match label {
                        Some(l) => write!(v.description, "{l}{part}"),
                        None => write!(v.description, "{}{part}", k + 1),
                    };
                }
            }
        }
        v.ty = self.ty;
        v.causality = self.causality;
        v.variability = self.variability;
        v.start = self.start_of(k);
        v.unit = self.unit;
        v.min = self.min;
        v.max = self.max;
        v.depends_on_inputs = self.depends_on_inputs;
        v.derivative = self.derivative.map(|d| Derivative {
            of: d.of + k,
            equals: d.equals.map(|e| e + k),
        });
    }
}

/// One FMI 2 ScalarVariable: a scalar declaration, or one element of an array declaration.
/// Its value reference is its position in [`scalar_variables`].
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// The full name: `q[2]` for element 2 of array `q`.
    pub name: String,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// Start value; `None` for outputs (initial = "calculated").
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: String,
    pub depends_on_inputs: bool,
    /// For a state derivative: the value references of its state (and of the state it
    /// equals), this element's.
    pub derivative: Option<Derivative>,
}

impl ScalarVariable {
    /// Whether the standard lets an importer set this variable in `phase`.
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        settable(self.causality, self.variability, phase)
    }

    /// The text the model's GUID hashes for this variable: every attribute the
    /// modelDescription gives it. Its form is fixed (it is what GUIDs have always hashed), so
    /// that a GUID changes when a variable does and only then.
    pub fn guid_text(&self) -> String {
        let mut text = String::new();
        // Writing to a String cannot fail.
        let _ = self.write_guid_text(&mut text);
        text
    }

    /// [`guid_text`](Self::guid_text), written to `out` (a hasher, say) instead of a new String.
    pub fn write_guid_text(&self, out: &mut impl std::fmt::Write) -> std::fmt::Result {
        write!(
            out,
            "VarDecl {{ name: {:?}, ty: {:?}, causality: {:?}, variability: {:?}, start: {:?}, unit: {:?}, min: {:?}, max: {:?}, description: {:?}, depends_on_inputs: {:?} }}",
            self.name,
            self.ty,
            self.causality,
            self.variability,
            self.start,
            self.unit,
            self.min,
            self.max,
            self.description,
            self.depends_on_inputs
        )?;
        // Only derivatives add to the form, so that no other variable's text changes.
        match self.derivative {
            Some(d) => write!(out, " derivative of {} equal to {:?}", d.of, d.equals),
            None => Ok(()),
        }
    }
}

/// Whether the standard lets an importer set a variable of this causality and variability in
/// `phase`.
fn settable(causality: Causality, variability: Variability, phase: SetPhase) -> bool {
    match (causality, variability, phase) {
        (Causality::Output | Causality::Local, _, _) => false,
        (_, Variability::Constant, _) => false,
        (Causality::Parameter | Causality::Input, _, SetPhase::BeforeInitExit) => true,
        (Causality::Input, _, SetPhase::StepComplete) => true,
        (Causality::Parameter, Variability::Tunable, SetPhase::StepComplete) => true,
        _ => false,
    }
}

/// Number of scalar values (FMI 2 value references) of a declaration table.
pub const fn value_count(decls: &[VarDecl]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < decls.len() {
        n += decls[i].element_count();
        i += 1;
    }
    n
}

/// The FMI 2 scalar variables of a declaration table, in value-reference order.
pub fn scalar_variables(decls: &[VarDecl]) -> Vec<ScalarVariable> {
    decls
        .iter()
        .flat_map(|d| (0..d.element_count()).map(move |k| d.element(k)))
        .collect()
}

/// One FMI 2 scalar variable as an instance checks it: element `k` of a declaration, read
/// from the declaration table (nothing copied), its full name made only when a message needs
/// it. An instance holds one per value reference, so fmi2Instantiate allocates one table, not
/// a name per variable.
#[derive(Clone, Copy, Debug)]
pub struct Element {
    pub decl: &'static VarDecl,
    pub k: usize,
    /// Bit `1 << phase` ([`SetPhase`]): a Real without bounds that may be set in that phase,
    /// for which a finite value is all a Real set-call has to check (computed once, so that
    /// `fmi2SetReal` does not read the declaration per value).
    plain_real: u8,
}

impl Element {
    /// Element `k` of `decl`.
    pub fn new(decl: &'static VarDecl, k: usize) -> Self {
        let plain = matches!(decl.ty, VarType::Real) && decl.min.is_none() && decl.max.is_none();
        let mut plain_real = 0;
        for phase in [SetPhase::BeforeInitExit, SetPhase::StepComplete] {
            if plain && settable(decl.causality, decl.variability, phase) {
                plain_real |= 1 << phase as u8;
            }
        }
        Self {
            decl,
            k,
            plain_real,
        }
    }

    /// The elements of a declaration table, in value-reference order.
    pub fn all(decls: &'static [VarDecl]) -> Box<[Element]> {
        decls
            .iter()
            .flat_map(|decl| (0..decl.element_count()).map(move |k| Element::new(decl, k)))
            .collect()
    }

    /// Whether a Real set-call in `phase` may store any finite value into this variable
    /// (settable then, of type Real, without bounds); if not, the full checks say.
    #[inline(always)]
    pub fn takes_any_finite_real(&self, phase: SetPhase) -> bool {
        self.plain_real & (1 << phase as u8) != 0
    }

    /// The full name: `q[2]` for element 2 of array `q`.
    pub fn name(&self) -> String {
        let mut name = String::new();
        self.decl.write_name(self.k, &mut name);
        name
    }

    /// Whether the standard lets an importer set this variable in `phase`.
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        settable(self.decl.causality, self.decl.variability, phase)
    }
}

/// The name of the scalar variable with value reference `vr` (for messages), if any.
pub fn scalar_name(decls: &[VarDecl], vr: usize) -> Option<String> {
    let mut first = 0;
    for d in decls {
        if vr < first + d.element_count() {
            let mut name = String::new();
            d.write_name(vr - first, &mut name);
            return Some(name);
        }
        first += d.element_count();
    }
    None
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

    /// A finding of the step just taken that the layer logs as a warning (such as a first
    /// contact): the model writes it into `out` (cleared, allocated once with the instance;
    /// what does not fit is cut) and returns true. Called after every successful step, so it
    /// must not allocate; `std::fmt::Write` into `out` does not.
    fn step_warning(&mut self, _out: &mut MessageBuffer) -> bool {
        false
    }

    /// Write the internal state (not the variable values, which the layer saves).
    fn save_state(&self, w: &mut StateWriter);

    /// Read what [`save_state`](Self::save_state) wrote into `self`.
    fn load_state(&mut self, r: &mut StateReader) -> ModelResult;

    // ----- Model Exchange (optional) ---------------------------------------------------
    //
    // A model with continuous states declares their derivatives ([`VarDecl::derivative`]):
    // the states, in the order of those declarations and element by element, are its state
    // vector `x`, and the layer then offers the Model Exchange interface and directional
    // derivatives, through these hooks. The defaults are those of a model without it (the
    // layer never calls them then).

    /// Called by `fmi2ExitInitializationMode` of a Model Exchange instance, after
    /// [`initialize`](Self::initialize): what changes when the importer integrates (a
    /// feature that acts under Co-Simulation only is worth a warning in `diag`).
    fn enter_model_exchange(
        &mut self,
        _time: f64,
        _values: &mut Values,
        _diag: &mut dyn Diagnostics,
    ) -> ModelResult {
        Err(NO_MODEL_EXCHANGE.into())
    }

    /// Writes the state vector `x` (as many values as the model has states).
    fn continuous_states(&self, _x: &mut [f64]) {}

    /// Sets the state vector (finite values, checked by the layer).
    fn set_continuous_states(&mut self, _x: &[f64]) -> ModelResult {
        Err(NO_MODEL_EXCHANGE.into())
    }

    /// Writes `ẋ` at `time` with the inputs in `values`.
    fn derivatives(&mut self, _time: f64, _values: &Values, _dx: &mut [f64]) -> ModelResult {
        Err(NO_MODEL_EXCHANGE.into())
    }

    /// Called by `fmi2CompletedIntegratorStep` at the accepted state, at `time`.
    fn completed_integrator_step(&mut self, _time: f64, _values: &mut Values) {}

    /// A product with the Jacobian `J = ∂unknowns/∂knowns` at `time`, the inputs in
    /// `values`: `out = J seed` ([`Product::Directional`]; `out` one value per unknown, `seed`
    /// one per known) or `out = Jᵀ seed` ([`Product::Adjoint`]: one per known, `seed` one per
    /// unknown). The layer has checked that every known is a state or a continuous input
    /// and every unknown a derivative or a continuous output; an unknown the model cannot
    /// differentiate is an `Err` naming it.
    #[allow(clippy::too_many_arguments)]
    fn jacobian_product(
        &mut self,
        _time: f64,
        _values: &Values,
        _unknowns: &[u32],
        _knowns: &[u32],
        _seed: &[f64],
        _out: &mut [f64],
        _product: Product,
    ) -> ModelResult {
        Err(NO_MODEL_EXCHANGE.into())
    }
}

/// Why a Model Exchange hook of a model without continuous states fails.
pub const NO_MODEL_EXCHANGE: &str = "this model has no continuous states (Co-Simulation only)";

/// Which product with the Jacobian [`FmuModel::jacobian_product`] forms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Product {
    /// `J v`: `fmi2GetDirectionalDerivative`, `fmi3GetDirectionalDerivative`.
    Directional,
    /// `Jᵀ v`: `fmi3GetAdjointDerivative`.
    Adjoint,
}

/// Declares a model's variables once: the table of declarations in value-reference order and
/// a unit struct whose associated constants are typed handles to them
/// ([`Scalar`](crate::fmi::values::Scalar) for a scalar, [`Array<N>`](crate::fmi::values::Array)
/// for `Name[N]`), with the value references worked out from the table.
///
/// ```ignore
/// declare_variables! {
///     pub struct Var: VARIABLES {
///         Q[2] => input("q", 0.0, "rad", "Measured angle of joint {i}"),
///         Energy => output("energy", "J", "Total mechanical energy"),
///     }
/// }
/// // Var::Q: Array<2> (q[1], q[2] at value references 0, 1); Var::Energy: Scalar (2).
/// let q: [f64; 2] = values.get_array(Var::Q);
/// ```
///
/// A model generic over its number of joints declares `q[1..N]` the same way; the table is
/// then an associated constant, one per monomorphisation:
///
/// ```ignore
/// declare_variables! {
///     pub struct Var<const N: usize>: VARIABLES {
///         Q[N] => input("q", 0.0, "rad", "Measured angle of joint {i}"),
///     }
/// }
/// // Var::<N>::VARIABLES, Var::<N>::Q: Array<N>.
/// ```
#[macro_export]
macro_rules! declare_variables {
    ($vis:vis struct $name:ident : $table:ident { $($body:tt)* }) => {
        /// Typed handles to this model's variables (value references worked out from the table).
        #[derive(Clone, Copy, Debug)]
        $vis struct $name;

        /// The variable declarations, in value-reference order.
        $vis const $table: &[$crate::fmi::model::VarDecl] = $crate::__variable_table!($($body)*);

        #[allow(non_upper_case_globals)]
        impl $name {
            $crate::__variable_handles!(0usize; $($body)*);
        }
    };
    ($vis:vis struct $name:ident < const $n:ident : usize > : $table:ident { $($body:tt)* }) => {
        /// Typed handles to this model's variables (value references worked out from the table).
        #[derive(Clone, Copy, Debug)]
        $vis struct $name<const $n: usize>;

        #[allow(non_upper_case_globals)]
        impl<const $n: usize> $name<$n> {
            /// The variable declarations, in value-reference order.
            pub const $table: &'static [$crate::fmi::model::VarDecl] =
                $crate::__variable_table!($($body)*);
            $crate::__variable_handles!(0usize; $($body)*);
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variable_table {
    ($($variant:ident $([$len:expr])? => $ctor:ident ($($args:tt)*) $(. $method:ident ($($margs:tt)*))*),* $(,)?) => {
        &[$(
            $crate::fmi::model::VarDecl::$ctor($($args)*)
                $(.$method($($margs)*))*
                .shaped($crate::__variable_shape!($($len)?))
        ),*]
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variable_shape {
    () => {
        $crate::fmi::model::Shape::Scalar
    };
    ($len:expr) => {
        $crate::fmi::model::Shape::Array($len)
    };
}

/// One handle per declaration, each at the sum of the lengths before it.
#[doc(hidden)]
#[macro_export]
macro_rules! __variable_handles {
    ($first:expr ; $(,)?) => {};
    ($first:expr ; $variant:ident [$len:expr] => $decl:expr $(, $($rest:tt)*)?) => {
        pub const $variant: $crate::fmi::values::Array<{ $len }> =
            $crate::fmi::values::Array::at($first);
        $crate::__variable_handles!($first + $len ; $($($rest)*)?);
    };
    ($first:expr ; $variant:ident => $decl:expr $(, $($rest:tt)*)?) => {
        pub const $variant: $crate::fmi::values::Scalar = $crate::fmi::values::Scalar::at($first);
        $crate::__variable_handles!($first + 1 ; $($($rest)*)?);
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::values::{Array, Scalar};

    crate::declare_variables! {
        struct Fixed: FIXED {
            Q[2] => input("q", 0.0, "rad", "Angle of joint {i}"),
            Energy => output("energy", "J", "Energy"),
            Q0[2] => parameter("q0", 0.0, "rad", "Initial angle of joint {i}")
                .start_each(&[0.7, -0.1])
                .describe_each(&["First", "Second"]),
        }
    }

    crate::declare_variables! {
        struct Generic<const N: usize>: VARIABLES {
            Q[N] => input("q", 0.0, "rad", "Angle of joint {i}"),
            Energy => output("energy", "J", "Energy"),
            Tau[N] => output("tau", "N.m", "Torque of joint {i}").feedthrough(),
        }
    }

    /// What a model generic over N does with its handles: sizes come from the types.
    fn copy_q_to_tau<const N: usize>(v: &mut Values) {
        let q: [f64; N] = v.get_array(Generic::<N>::Q);
        v.set_array(Generic::<N>::Tau, &q);
    }

    #[test]
    fn arrays_are_scalar_variables_with_structured_names_at_consecutive_references() {
        let vars = scalar_variables(FIXED);
        let names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["q[1]", "q[2]", "energy", "q0[1]", "q0[2]"]);
        assert_eq!(vars[1].description, "Angle of joint 2");
        assert_eq!(vars[4].description, "Second");
        let starts: Vec<Option<f64>> = vars.iter().map(|v| v.start).collect();
        assert_eq!(starts, [Some(0.0), Some(0.0), None, Some(0.7), Some(-0.1)]);
        assert_eq!(Fixed::Q, Array::<2>::at(0));
        assert_eq!(Fixed::Energy, Scalar::at(2));
        assert_eq!(Fixed::Q0.element(2), Scalar::at(4));
        assert_eq!(value_count(FIXED), 5);
        assert_eq!(scalar_name(FIXED, 3).as_deref(), Some("q0[1]"));
        assert_eq!(scalar_name(FIXED, 5), None);
        let v = Values::from_start(FIXED);
        assert_eq!(v.get_array(Fixed::Q0), [0.7, -0.1]);
        assert_eq!(v.len(), 5);
    }

    #[test]
    fn a_model_generic_over_n_declares_q_1_to_n() {
        for n in [3, 7] {
            let (decls, tau) = match n {
                3 => (Generic::<3>::VARIABLES, Generic::<3>::Tau.first()),
                _ => (Generic::<7>::VARIABLES, Generic::<7>::Tau.first()),
            };
            let vars = scalar_variables(decls);
            assert_eq!(vars.len(), 2 * n + 1);
            assert_eq!(vars[n - 1].name, format!("q[{n}]"));
            assert_eq!(vars[n].name, "energy");
            assert_eq!(tau, n + 1);
            assert_eq!(vars[tau].name, "tau[1]");
            assert_eq!(decls[0].shape, Shape::Array(n));
        }
        let mut v = Values::from_start(Generic::<7>::VARIABLES);
        v.set_array(Generic::<7>::Q, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        copy_q_to_tau::<7>(&mut v);
        assert_eq!(v.as_slice()[8..], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(v.get(Generic::<7>::Energy), 0.0);
    }
}
