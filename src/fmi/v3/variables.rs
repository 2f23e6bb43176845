//! The FMI 3 view of a model's declarations: one variable per declaration line (an array is
//! one variable with a `<Dimension>`), their value references, the independent variable `time`
//! and the sample clock. The XML of the FMI 3 face and its calls both read this one mapping.
//!
//! Value references, for a table whose declarations hold `n` values (FMI 2 value references
//! `0 .. n`):
//! - a declaration's FMI 3 value reference is the FMI 2 value reference of its first element:
//!   a scalar keeps its FMI 2 value reference, and an array `q[1..N]` at FMI 2 references
//!   `k .. k+N` is the one FMI 3 variable `q` at `k` (its values are passed as `N` consecutive
//!   values). References `k+1 .. k+N` name no FMI 3 variable.
//! - `time` (causality independent) is at `n`;
//! - the sample clock, if the model declares a sample period ([`Sampling::Period`]), is at
//!   `n + 1`, named [`CLOCK_NAME`].

use crate::fmi::model::{Causality, Sampling, ScalarVariable, Shape, VarDecl, VarType};

/// The name of the sample clock of a model that declares a sample period.
pub const CLOCK_NAME: &str = "sample_clock";

/// One FMI 3 variable made of a declaration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable3 {
    /// Its value reference (the FMI 2 value reference of its first element).
    pub vr: u32,
    /// The declaration it is made of.
    pub decl: &'static VarDecl,
    /// Index of its first value in the variable store (equal to `vr`).
    pub first: usize,
    /// Number of values (1 for a scalar).
    pub count: usize,
    /// Whether it is a clocked variable of the sample clock.
    pub clocked: bool,
}

impl Variable3 {
    pub fn name(&self) -> &'static str {
        self.decl.name
    }

    pub fn is_array(&self) -> bool {
        matches!(self.decl.shape, Shape::Array(_))
    }

    /// The value indices it covers.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.first..self.first + self.count
    }
}

/// The sample clock: a periodic input clock of constant interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock3 {
    pub vr: u32,
    /// Value index of the parameter holding the sample period.
    pub period_index: usize,
}

/// Type codes of [`Slot3::code`]: a variable's type, or what else a value reference names.
pub mod code {
    pub const REAL: u8 = 0;
    pub const INTEGER: u8 = 1;
    pub const ENUMERATION: u8 = 2;
    pub const BOOLEAN: u8 = 3;
    /// An inner element of an array (FMI 3 addresses the array by its first element's).
    pub const ELEMENT: u8 = 4;
    pub const TIME: u8 = 5;
    pub const CLOCK: u8 = 6;
}

/// The code of a declared type.
pub const fn type_code(ty: VarType) -> u8 {
    match ty {
        VarType::Real => code::REAL,
        VarType::Integer => code::INTEGER,
        VarType::Enumeration(_) => code::ENUMERATION,
        VarType::Boolean => code::BOOLEAN,
    }
}

/// What one value reference names, packed for the lookup every get and set call makes (one
/// index, no search); [`Layout3::named`] tells the rest when a call is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot3 {
    /// Value index of the variable's first value.
    pub first: u32,
    /// Its number of values.
    pub count: u32,
    /// [`code`]: the variable's type, or ELEMENT, TIME, CLOCK.
    pub code: u8,
    pub clocked: bool,
}

/// What a value reference names in the FMI 3 face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Named<'a> {
    Variable(&'a Variable3),
    Time,
    Clock(Clock3),
    /// Element `index` (from 1) of an array, which FMI 3 addresses by the array's reference.
    Element(&'a Variable3, usize),
    Unknown,
}

/// The FMI 3 variables of a declaration table.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout3 {
    pub variables: Vec<Variable3>,
    /// Value reference of `time`.
    pub time_vr: u32,
    pub clock: Option<Clock3>,
    /// For each value index, the position in `variables` of the variable holding it.
    owner: Vec<u32>,
    /// By value reference: what it names.
    slots: Vec<Slot3>,
}

impl Layout3 {
    /// The layout of `decls`; an `Err` names a declaration the sampling rules refuse (a second
    /// sample period, clocked outputs without a sample period).
    pub fn new(decls: &'static [VarDecl]) -> Result<Self, String> {
        let mut variables = Vec::with_capacity(decls.len());
        let mut owner = Vec::new();
        let mut first = 0;
        let mut period = None;
        let mut any_clocked = None;
        for d in decls {
            let count = d.element_count();
            match d.sampling {
                Sampling::Period => {
                    if let Some((other, _)) = period {
                        return Err(format!(
                            "{} and {other} are both declared as the sample period",
                            d.name
                        ));
                    }
                    period = Some((d.name, first));
                }
                Sampling::Clocked => any_clocked = any_clocked.or(Some(d.name)),
                Sampling::Unsampled => {}
            }
            owner.extend(std::iter::repeat_n(variables.len() as u32, count));
            variables.push(Variable3 {
                vr: first as u32,
                decl: d,
                first,
                count,
                clocked: d.sampling == Sampling::Clocked,
            });
            first += count;
        }
        if let (None, Some(name)) = (period, any_clocked) {
            return Err(format!(
                "{name} is clocked, but no parameter is declared as the sample period"
            ));
        }
        let n = first as u32;
        let mut slots = Vec::with_capacity(first + 2);
        for v in &variables {
            for k in 0..v.count {
                slots.push(Slot3 {
                    first: v.first as u32,
                    count: v.count as u32,
                    code: if k == 0 {
                        type_code(v.decl.ty)
                    } else {
                        code::ELEMENT
                    },
                    clocked: v.clocked,
                });
            }
        }
        let other = |code| Slot3 {
            first: n,
            count: 1,
            code,
            clocked: false,
        };
        slots.push(other(code::TIME));
        if period.is_some() {
            slots.push(other(code::CLOCK));
        }
        Ok(Self {
            variables,
            time_vr: n,
            clock: period.map(|(_, period_index)| Clock3 {
                vr: n + 1,
                period_index,
            }),
            owner,
            slots,
        })
    }

    /// What value reference `vr` names, in short (see [`named`](Self::named)).
    #[inline]
    pub fn slot(&self, vr: u32) -> Option<Slot3> {
        self.slots.get(vr as usize).copied()
    }

    /// What value reference `vr` names.
    pub fn named(&self, vr: u32) -> Named<'_> {
        if vr == self.time_vr {
            return Named::Time;
        }
        if let Some(c) = self.clock
            && vr == c.vr
        {
            return Named::Clock(c);
        }
        match self.owner.get(vr as usize) {
            Some(&i) => {
                let v = &self.variables[i as usize];
                match vr as usize - v.first {
                    0 => Named::Variable(v),
                    k => Named::Element(v, k + 1),
                }
            }
            None => Named::Unknown,
        }
    }

    /// The variable whose first value is at value index `index`.
    pub fn owner_of(&self, index: usize) -> Option<&Variable3> {
        self.owner.get(index).map(|&i| &self.variables[i as usize])
    }

    /// The FMI 3 variables with causality `c`, in order.
    pub fn with_causality(&self, c: Causality) -> impl Iterator<Item = &Variable3> {
        self.variables.iter().filter(move |v| v.decl.causality == c)
    }
}

/// The FMI 3 type name of a declared type (enumerations are read and written as Int64).
pub fn type_name3(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
        VarType::Enumeration(_) => "Enumeration",
    }
}

/// The description of the FMI 3 variable of `d`: `{i}` reads as "i" (the variable is the whole
/// array), and for a scalar it is the declared one.
pub fn description3(d: &VarDecl, labels: &[String]) -> String {
    let mut s = d.description.replace("{i}", "i");
    if d.labelled_by(labels) {
        let names: Vec<String> = labels
            .iter()
            .enumerate()
            .map(|(k, l)| format!("{} {l}", k + 1))
            .collect();
        s.push_str(&format!("; i: {}", names.join(", ")));
    }
    s
}

/// The start values of a variable's elements (from `vars`, the FMI 2 scalar variables with
/// their start values, overrides applied), or `None` for a calculated output.
pub fn starts3(v: &Variable3, vars: &[ScalarVariable]) -> Option<Vec<f64>> {
    vars[v.range()].iter().map(|s| s.start).collect()
}

#[cfg(test)]
// The handles of the test tables are not all read: the tests check the value references.
#[allow(dead_code)]
mod tests {
    use super::*;

    crate::declare_variables! {
        struct Var: VARIABLES {
            Q[2] => input("q", 0.0, "rad", "Angle of joint {i}"),
            Tau[2] => output("tau", "N.m", "Torque of joint {i}").feedthrough().clocked(),
            Energy => output("energy", "J", "Energy"),
            Ts => parameter("ts", 1e-3, "s", "Sample period").sample_period(),
        }
    }

    #[test]
    fn arrays_are_one_variable_at_their_first_elements_reference() {
        let l = Layout3::new(VARIABLES).unwrap();
        let vrs: Vec<(u32, &str, usize)> = l
            .variables
            .iter()
            .map(|v| (v.vr, v.name(), v.count))
            .collect();
        assert_eq!(
            vrs,
            [(0, "q", 2), (2, "tau", 2), (4, "energy", 1), (5, "ts", 1)]
        );
        assert_eq!(l.time_vr, 6);
        assert_eq!(
            l.clock,
            Some(Clock3 {
                vr: 7,
                period_index: 5
            })
        );
        assert!(matches!(l.named(2), Named::Variable(v) if v.name() == "tau" && v.clocked));
        assert!(matches!(l.named(3), Named::Element(v, 2) if v.name() == "tau"));
        assert_eq!(l.named(6), Named::Time);
        assert!(matches!(l.named(7), Named::Clock(_)));
        assert_eq!(l.named(8), Named::Unknown);
        assert_eq!(l.owner_of(1).unwrap().name(), "q");
        // The short lookup agrees with the long one.
        for vr in 0..9 {
            let s = l.slot(vr);
            match l.named(vr) {
                Named::Variable(v) => assert_eq!(
                    s,
                    Some(Slot3 {
                        first: v.vr,
                        count: v.count as u32,
                        code: type_code(v.decl.ty),
                        clocked: v.clocked
                    })
                ),
                Named::Element(..) => assert_eq!(s.unwrap().code, code::ELEMENT),
                Named::Time => assert_eq!(s.unwrap().code, code::TIME),
                Named::Clock(_) => assert_eq!(s.unwrap().code, code::CLOCK),
                Named::Unknown => assert_eq!(s, None),
            }
        }
        assert_eq!(description3(&VARIABLES[0], &[]), "Angle of joint i");
        let labels = ["shoulder".to_string(), "elbow".to_string()];
        assert_eq!(
            description3(&VARIABLES[0], &labels),
            "Angle of joint i; i: 1 shoulder, 2 elbow"
        );
    }

    #[test]
    fn the_sampling_rules_are_checked() {
        static TWO: [VarDecl; 2] = [
            VarDecl::parameter("a", 1.0, "s", "A").sample_period(),
            VarDecl::parameter("b", 1.0, "s", "B").sample_period(),
        ];
        assert!(Layout3::new(&TWO).unwrap_err().contains("both"));
        static ORPHAN: [VarDecl; 1] = [VarDecl::output("y", "s", "Y").clocked()];
        assert!(
            Layout3::new(&ORPHAN)
                .unwrap_err()
                .contains("no parameter is declared as the sample period")
        );
        static NONE: [VarDecl; 1] = [VarDecl::output("y", "s", "Y")];
        let l = Layout3::new(&NONE).unwrap();
        assert_eq!((l.time_vr, l.clock), (1, None));
    }
}
