//! Closed sets of named alternatives (a control law, a reference profile, an integrator...):
//! each item has a name and a one-line description, in a fixed order. The pure-Rust modules
//! declare such a selection once with [`choice_enum!`](crate::choice_enum); anything that
//! numbers or names the items (the FMUs' enumeration types, the serialized state, reports)
//! derives them from that one list, so the order is written in one place.

/// A fieldless enum declared with [`choice_enum!`](crate::choice_enum).
pub trait Choice: Copy + Eq + std::fmt::Debug + 'static {
    /// Every item, in order.
    const VARIANTS: &'static [Self];
    /// `(name, description)` of every item, in the same order.
    const ITEMS: &'static [(&'static str, &'static str)];

    /// The item's position in [`VARIANTS`](Self::VARIANTS), from 0.
    fn ordinal(self) -> usize;

    /// The item at position `ordinal`, if there is one.
    fn from_ordinal(ordinal: usize) -> Option<Self> {
        Self::VARIANTS.get(ordinal).copied()
    }
}

/// Declares a fieldless enum whose items carry a name and a description, in the order
/// written, and implements [`Choice`] for it. Besides the enum it gives `ALL` (every item,
/// in order) and the const fns `ordinal()`, `name()` and `description()`.
///
/// ```
/// astsmc_fmu::choice_enum! {
///     /// Which way to go.
///     #[derive(Clone, Copy, Debug, PartialEq, Eq)]
///     pub enum Direction {
///         /// Up.
///         Up => ("up", "towards the sky"),
///         Down => ("down", "towards the ground"),
///     }
/// }
/// assert_eq!(Direction::Down.name(), "down");
/// assert_eq!(Direction::ALL, [Direction::Up, Direction::Down]);
/// assert_eq!(Direction::Down.ordinal(), 1);
/// ```
#[macro_export]
macro_rules! choice_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident => ($item:expr, $desc:expr) ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $( $(#[$vmeta])* $variant ),+
        }

        impl $name {
            /// Every item, in order.
            pub const ALL: [Self; [$(stringify!($variant)),+].len()] = [$(Self::$variant),+];

            /// The item's position in `ALL`, from 0.
            pub const fn ordinal(self) -> usize {
                self as usize
            }

            /// The item's name (as reports and the FMUs' enumerations spell it).
            pub const fn name(self) -> &'static str {
                <Self as $crate::choice::Choice>::ITEMS[self as usize].0
            }

            /// The item's one-line description.
            pub const fn description(self) -> &'static str {
                <Self as $crate::choice::Choice>::ITEMS[self as usize].1
            }
        }

        impl $crate::choice::Choice for $name {
            const VARIANTS: &'static [Self] = &Self::ALL;
            const ITEMS: &'static [(&'static str, &'static str)] = &[$(($item, $desc)),+];

            fn ordinal(self) -> usize {
                self as usize
            }
        }
    };
}
