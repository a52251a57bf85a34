//! Names of the library's option enums, as command lines and files spell them.
//!
//! Every option enum ([`ShadingPath`](crate::method::settings::ShadingPath),
//! [`LodMode`](crate::gpu::layout::LodMode), [`Fade`](crate::method::style::Fade),
//! [`Modulate`](crate::method::style::Modulate), [`Preset`](crate::method::style::Preset),
//! [`BaselineKind`](crate::passes::baseline::BaselineKind)) implements [`Named`]: a list of
//! its values and a kebab-case name for each, which `Display` writes and `FromStr`
//! reads. A front end lists, prints and parses them through it; the library itself
//! depends on no command-line parser.

use crate::util::error::{Error, Result};

/// An enum of options with one kebab-case name per value.
pub trait Named: Copy + 'static {
    /// What the values choose, for error messages ("shading path").
    const WHAT: &'static str;
    /// Every value, in declaration order.
    const ALL: &'static [Self];
    /// The value's name.
    fn name(self) -> &'static str;
}

/// The value of `T` named `name`; the error lists the names there are.
pub fn parse<T: Named>(name: &str) -> Result<T> {
    T::ALL
        .iter()
        .copied()
        .find(|v| v.name() == name)
        .ok_or_else(|| {
            let names: Vec<&str> = T::ALL.iter().map(|v| v.name()).collect();
            Error::invalid(
                T::WHAT,
                format!("`{name}` is not one of: {}", names.join(", ")),
            )
        })
}

/// Implements [`Named`], `Display` and `FromStr` for an enum:
/// `named!(Fade, "fading", { Simultaneous => "simultaneous", ... })`. The `name`
/// match is exhaustive, so a new variant cannot be left without a name.
macro_rules! named {
    ($ty:ident, $what:literal, { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $crate::util::names::Named for $ty {
            const WHAT: &'static str = $what;
            const ALL: &'static [Self] = &[$($ty::$variant),+];
            fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str($crate::util::names::Named::name(*self))
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::util::error::Error;
            fn from_str(s: &str) -> $crate::util::error::Result<Self> {
                $crate::util::names::parse(s)
            }
        }
    };
}
pub(crate) use named;
