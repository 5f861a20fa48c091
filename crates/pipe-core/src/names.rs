//! Names written once: `named_enum!` declares an enum chosen by name (the string value
//! of a Python keyword or a CLI option) together with its names, and derives from that one
//! declaration the list of names (`NAMES`, which the binding exports to Python), the
//! parser, the name of a value (`name`, `Display`) and the "expected …" text of the error
//! for an unknown name ([`choices`]).

/// The choices as an error message lists them, each in `quote`s: `"a"`, `"a" or "b"`,
/// `"a", "b" or "c"`.
pub fn choices(names: &[&str], quote: char) -> String {
    let q = |n: &str| format!("{quote}{n}{quote}");
    match names {
        [] => String::new(),
        [one] => q(one),
        [init @ .., last] => {
            let init: Vec<String> = init.iter().map(|n| q(n)).collect();
            format!("{} or {}", init.join(", "), q(last))
        }
    }
}

/// A choice made by name under an argument name: what `named_enum!` with an argument
/// name gives, so that a binding converts every such argument with one generic function.
pub trait Named: Sized {
    /// The argument name (the Python keyword).
    const ARG: &'static str;
    /// Parses a name (an unknown one is an error naming [`Self::ARG`], the value and the
    /// choices).
    fn parse(s: &str) -> crate::error::Result<Self>;
    /// The choices, as the error of [`Self::parse`] states them.
    fn expected() -> String;
}

/// Declares a fieldless enum with the name of each variant:
///
/// ```text
/// named_enum! {
///     /// docs
///     #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
///     pub enum Formulation("formulation") {
///         /// docs
///         #[default]
///         Paper = "paper",
///         Consistent = "consistent",
///     }
/// }
/// ```
///
/// gives, besides the enum (the `= "…"` are names, not discriminants):
/// - `NAMES`: the names in declaration order (the order Python and the CLI list them);
/// - `name(self)` and `Display`: the name of a value;
/// - `from_name(&str) -> Option<Self>`;
/// - with the argument name in parentheses, `parse(&str) -> Result<Self>`, whose error is
///   an [`crate::error::Error::InvalidParameter`] naming the argument, the value given
///   and the choices (`expected()`: `"paper" or "consistent"`, followed by the optional
///   second literal, `("law", " (a callable in Python)")`).
///
/// The enum must be `Copy`.
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $Enum:ident ($arg:literal $(, $note:literal)?) { $($body:tt)* }
    ) => {
        $crate::names::named_enum! { $(#[$meta])* $vis enum $Enum { $($body)* } }

        impl $Enum {
            /// Parses a name; an unknown one is an error naming the argument, the value
            /// and the choices ([`Self::expected`]).
            pub fn parse(s: &str) -> $crate::error::Result<Self> {
                Self::from_name(s).ok_or_else(|| {
                    $crate::error::Error::invalid($arg, format!("{s:?}"), Self::expected())
                })
            }
            /// The choices, as the error of [`Self::parse`] states them.
            pub fn expected() -> String {
                #[allow(unused_mut)]
                let mut text = $crate::names::choices(&Self::NAMES, '"');
                $(text.push_str($note);)?
                text
            }
        }

        impl $crate::names::Named for $Enum {
            const ARG: &'static str = $arg;
            fn parse(s: &str) -> $crate::error::Result<Self> {
                $Enum::parse(s)
            }
            fn expected() -> String {
                $Enum::expected()
            }
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis enum $Enum:ident {
            $( $(#[$vmeta:meta])* $Variant:ident = $name:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $Enum {
            $( $(#[$vmeta])* $Variant, )+
        }

        impl $Enum {
            /// Accepted names, in the order the Python layer and the CLI list them.
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];
            /// The name of this value, as [`Self::NAMES`] spells it.
            pub fn name(self) -> &'static str {
                match self {
                    $( $Enum::$Variant => $name, )+
                }
            }
            /// The value of a name, if it is one of [`Self::NAMES`].
            pub fn from_name(s: &str) -> Option<Self> {
                match s {
                    $( $name => Some($Enum::$Variant), )+
                    _ => None,
                }
            }
        }

        impl ::core::fmt::Display for $Enum {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
pub(crate) use named_enum;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    named_enum! {
        /// Three choices, the second the default.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        enum Colour("colour", " (or a hex code)") {
            Red = "red",
            #[default]
            DeepGreen = "deep_green",
            Blue = "blue",
        }
    }

    named_enum! {
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        enum Unnamed {
            Only = "only",
        }
    }

    #[test]
    fn each_name_parses_to_the_value_that_bears_it() {
        assert_eq!(Colour::NAMES, ["red", "deep_green", "blue"]);
        for name in Colour::NAMES {
            let c = Colour::parse(name).unwrap();
            assert_eq!(c.name(), name);
            assert_eq!(c.to_string(), name);
            assert_eq!(Colour::from_name(name), Some(c));
        }
        assert_eq!(Colour::default(), Colour::DeepGreen);
        assert_eq!(Unnamed::from_name("only"), Some(Unnamed::Only));
        assert_eq!(Unnamed::NAMES, ["only"]);
        assert_eq!(Unnamed::Only.to_string(), "only");
    }

    #[test]
    fn an_unknown_name_is_an_error_naming_the_argument_the_value_and_the_choices() {
        assert_eq!(Colour::from_name("Red"), None);
        match Colour::parse("mauve") {
            Err(Error::InvalidParameter {
                name,
                value,
                expected,
            }) => {
                assert_eq!(name, "colour");
                assert_eq!(value, "\"mauve\"");
                assert_eq!(
                    expected,
                    "\"red\", \"deep_green\" or \"blue\" (or a hex code)"
                );
            }
            other => panic!("expected InvalidParameter, got {other:?}"),
        }
    }

    #[test]
    fn choices_are_listed_as_a_sentence() {
        assert_eq!(choices(&[], '"'), "");
        assert_eq!(choices(&["a"], '"'), "\"a\"");
        assert_eq!(choices(&["a", "b"], '\''), "'a' or 'b'");
        assert_eq!(choices(&["a", "b", "c"], '"'), "\"a\", \"b\" or \"c\"");
    }
}
