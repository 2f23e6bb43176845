//! How each version declares its calls: one line a function, its variant and its C name.

/// Declares a face's calls, one line each: the enum, `ALL` in the order given, and `name()`,
/// the C name for log messages. Each face's `machine` module then gives the states each call
/// is allowed in.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi_calls {
    ($(#[$doc:meta])* $call:ident { $($variant:ident = $name:literal,)* }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $call {
            $($variant,)*
        }

        impl $call {
            /// Every call, in the order declared.
            pub const ALL: [$call; [$($name),*].len()] = [$($call::$variant,)*];

            /// The C name, for log messages.
            pub fn name(self) -> &'static str {
                match self {
                    $($call::$variant => $name,)*
                }
            }
        }
    };
}

pub(crate) use __fmi_calls as calls;
