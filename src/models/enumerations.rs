//! The FMUs' enumeration types, adapted from the pure-Rust selections ([`Choice`]): the items,
//! their FMI values (1, 2, ... in the order of the Rust enum) and the tags of the serialized
//! state all come from the one list on the Rust enum.

use crate::choice::Choice;
use crate::fmi::model::EnumType;
use crate::fmi::values::{Scalar, Values};

/// The FMI enumeration type `name` whose items are those of `C`, in order.
pub const fn enum_type<C: Choice>(name: &'static str, description: &'static str) -> EnumType {
    EnumType {
        name,
        description,
        items: C::ITEMS,
    }
}

/// How the FMUs number a [`Choice`]: by its position, as its enumeration type does.
pub trait FmiEnum: Choice {
    /// The item's value in its FMI enumeration type.
    fn to_fmi(self) -> i32 {
        EnumType::value_at(self.ordinal())
    }

    /// The item with FMI value `value`, if any.
    fn from_fmi(value: i32) -> Option<Self> {
        usize::try_from(value)
            .ok()?
            .checked_sub(1)
            .and_then(Self::from_ordinal)
    }

    /// The tag that stands for the item in a serialized state (its FMI value).
    fn state_tag(self) -> u32 {
        self.to_fmi() as u32
    }

    /// The item a state tag stands for, if any.
    fn from_state_tag(tag: u32) -> Option<Self> {
        i32::try_from(tag).ok().and_then(Self::from_fmi)
    }
}

impl<C: Choice> FmiEnum for C {}

/// The item an enumeration variable selects. The layer only stores items of the type; a value
/// outside it can come only from a forged serialized state, and selects `fallback`.
pub fn selected<C: Choice>(v: &Values, var: Scalar, fallback: C) -> C {
    C::from_fmi(v.get_int(var)).unwrap_or(fallback)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{AdaptiveLaw, ChiForm, Law};
    use crate::dynamics::TwoLinkForm;
    use crate::fmi::codec::{StateReader, StateWriter};
    use crate::fmi::host::{Host, ModelHost};
    use crate::fmi::model::{Diagnostics, FmuModel};
    use crate::fmi::v2::xml::model_description;
    use crate::models::{entry, joint_trajectory, sliding_mode_controller, two_link_arm};
    use crate::plant::{DisturbanceKind, IntegratorKind};
    use crate::trajectory::ProfileKind;

    struct NoDiag;
    impl Diagnostics for NoDiag {
        fn warning(&mut self, _: &str) {}
        fn info(&mut self, _: &str) {}
    }

    /// Every item of `C` as the value of `var` of model `M`: its FMI value and its state tag
    /// map back to it, the modelDescription lists it under that value, and an instance set to
    /// it still selects it after its state went through the serialized bytes.
    fn round_trip<M: FmuModel, C: Choice>(var: Scalar, ty: &EnumType) {
        assert_eq!(ty.items, C::ITEMS, "{}", ty.name);
        let xml = model_description(&entry::<M>().info()).unwrap();
        for &c in C::VARIANTS {
            let (name, description) = C::ITEMS[c.ordinal()];
            let value = c.to_fmi();
            assert_eq!(C::from_fmi(value), Some(c));
            assert_eq!(C::from_state_tag(c.state_tag()), Some(c));
            assert_eq!(ty.value_of(name), Some(value));
            let item = format!("<Item name=\"{name}\" value=\"{value}\" description=\"");
            assert!(xml.contains(&item), "{}: no {item}", M::IDENTIFIER);
            assert!(!description.is_empty());

            let mut host = Host::<M>::new();
            host.values_mut().set(var, f64::from(value));
            host.initialize(0.0, &mut NoDiag).unwrap();
            let mut w = StateWriter::new();
            host.save_state(&mut w);
            let bytes = w.into_bytes();
            let mut other = Host::<M>::new();
            let mut r = StateReader::new(&bytes);
            other.load_state(&mut r).unwrap();
            r.finish().unwrap();
            assert_eq!(C::from_fmi(other.values().get_int(var)), Some(c));
        }
        let n = C::VARIANTS.len() as i32;
        for outside in [i32::MIN, -1, 0, n + 1, i32::MAX] {
            assert_eq!(C::from_fmi(outside), None, "{}: {outside}", ty.name);
        }
    }

    #[test]
    fn every_item_round_trips_through_the_fmi_value_the_state_and_the_xml() {
        use joint_trajectory::{JointTrajectory, PROFILE};
        use sliding_mode_controller::{
            ADAPTIVE_LAW, CHI_FORM, CONTROLLER, SlidingModeController, Var as C,
        };
        use two_link_arm::{DISTURBANCE, INTEGRATOR, MODEL_FORM, TwoLinkArm, Var as P};
        round_trip::<SlidingModeController, Law>(C::Controller, &CONTROLLER);
        round_trip::<SlidingModeController, AdaptiveLaw>(C::AdaptiveLaw, &ADAPTIVE_LAW);
        round_trip::<SlidingModeController, ChiForm>(C::ChiForm, &CHI_FORM);
        round_trip::<TwoLinkArm, TwoLinkForm>(P::ModelForm, &MODEL_FORM);
        round_trip::<TwoLinkArm, DisturbanceKind>(P::DisturbanceSel, &DISTURBANCE);
        round_trip::<TwoLinkArm, IntegratorKind>(P::IntegratorSel, &INTEGRATOR);
        round_trip::<JointTrajectory, ProfileKind>(joint_trajectory::Var::Profile, &PROFILE);
    }
}
