//! Which typed get/set call reads or writes which variable, and whether a set is allowed.

use super::model::{Causality, Element, SetPhase, VarType};

/// Outcome of a check: OK, or the reason it failed.
type Outcome<T = ()> = Result<T, String>;

/// The type of the values a get or set call passes (`fmi2GetReal` and `fmi2SetReal` pass
/// Reals, ...), checked against each variable's declared [`VarType`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueType {
    Real,
    Integer,
    Boolean,
}

impl ValueType {
    /// Whether values of this type read and write variables of type `ty` (enumerations are
    /// read and written as Integers).
    pub(super) fn matches(self, ty: VarType) -> bool {
        matches!(
            (self, ty),
            (ValueType::Real, VarType::Real)
                | (
                    ValueType::Integer,
                    VarType::Integer | VarType::Enumeration(_)
                )
                | (ValueType::Boolean, VarType::Boolean)
        )
    }

    pub(super) fn name(self) -> &'static str {
        match self {
            ValueType::Real => "Real",
            ValueType::Integer => "Integer",
            ValueType::Boolean => "Boolean",
        }
    }
}

pub(super) fn type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::Enumeration(_) => "an Enumeration",
    }
}

/// Whether `x` may be stored into variable `vr` now, and why not.
pub(super) fn check_settable(
    vr: u32,
    d: &Element,
    x: f64,
    kind: ValueType,
    phase: SetPhase,
) -> Outcome {
    check_type(vr, d, kind)?;
    check_value(vr, d, x, phase)
}

/// Whether variable `vr` is of `kind` (the get or set call's type), and why not.
pub(super) fn check_type(vr: u32, d: &Element, kind: ValueType) -> Outcome {
    if kind.matches(d.decl.ty) {
        Ok(())
    } else {
        Err(format!(
            "value reference {vr} ({}) is {}, not {}",
            d.name(),
            type_name(d.decl.ty),
            kind.name()
        ))
    }
}

/// Whether `x`, of the variable's own type, may be stored into variable `vr` now, and why not.
pub(super) fn check_value(vr: u32, d: &Element, x: f64, phase: SetPhase) -> Outcome {
    check_settable_now(vr, d, phase)?;
    check_element(vr, d, x)
}

/// Whether variable `vr` may be set now (whatever the value), and why not.
#[inline(always)]
pub(super) fn check_settable_now(vr: u32, d: &Element, phase: SetPhase) -> Outcome {
    match d.settable_in(phase) {
        true => Ok(()),
        false => Err(not_settable(vr, d, phase)),
    }
}

#[cold]
fn not_settable(vr: u32, d: &Element, phase: SetPhase) -> String {
    {
        let why = match (d.decl.causality, phase) {
            (Causality::Output | Causality::Local, _) => "it is an output".to_string(),
            (_, SetPhase::StepComplete) => format!(
                "it is a {:?} {:?}, which can only be set before initialization is exited",
                d.decl.variability, d.decl.causality
            )
            .to_lowercase(),
            _ => "its variability forbids it".to_string(),
        };
        format!("cannot set value reference {vr} ({}): {why}", d.name())
    }
}

/// Whether `x` is a value variable `vr` may hold (finite, an item, within its bounds).
#[inline(always)]
pub(super) fn check_element(vr: u32, d: &Element, x: f64) -> Outcome {
    let item = match d.decl.ty {
        VarType::Enumeration(e) => x >= 1.0 && x <= e.items.len() as f64,
        _ => true,
    };
    let bounded = !(d.decl.min.is_some_and(|m| x < m) || d.decl.max.is_some_and(|m| x > m));
    match x.is_finite() && item && bounded {
        true => Ok(()),
        false => Err(bad_element(vr, d, x)),
    }
}

#[cold]
fn bad_element(vr: u32, d: &Element, x: f64) -> String {
    if !x.is_finite() {
        return format!(
            "value {x} for value reference {vr} ({}) is not finite; the value is unchanged",
            d.name()
        );
    }
    if let VarType::Enumeration(e) = d.decl.ty
        && (x < 1.0 || x > e.items.len() as f64)
    {
        let items: Vec<_> = e
            .items
            .iter()
            .enumerate()
            .map(|(i, (n, _))| format!("{} = {n}", i + 1))
            .collect();
        return format!(
            "value {x} for {} is not an item of {} ({})",
            d.name(),
            e.name,
            items.join(", ")
        );
    }
    format!(
        "value {x} for {} is outside [{}, {}]",
        d.name(),
        d.decl.min.map_or("-inf".into(), |m| m.to_string()),
        d.decl.max.map_or("inf".into(), |m| m.to_string())
    )
}
