//! One declaration per option: name, type, unit, default and a one-line doc.
//!
//! [`options!`](crate::options!) declares an options struct (public fields,
//! serde with unknown keys rejected, a `Default`) together with its table
//! `FIELDS`; [`specs`] adds the default of each field as the text a user
//! would type, taken from the `Default` itself. The CLI builds its flags from
//! that table ([`clap_args`], [`given_values`]), the TOML file goes through
//! serde, and the Python binding converts each keyword by its declared
//! [`Kind`] into a [`Given`] value that the struct's `set` applies: every
//! edge speaks the same names, types, units and defaults.

use serde::Serialize;
use stewart_core::ParameterError;

/// The type of an option as the edges see it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// a real number
    Float,
    /// a non-negative integer (seeds)
    Int,
    /// free text (a preset or scenario name, checked when the run is built)
    Text,
    /// a rate in Hz or the word `continuous`
    Rate,
    /// on or off (a CLI switch without a value)
    Flag,
    /// one of these names
    Choice(&'static [&'static str]),
}

impl Kind {
    /// How the kind reads in help texts and stubs.
    pub fn tag(self) -> &'static str {
        match self {
            Kind::Float => "float",
            Kind::Int => "int",
            Kind::Text | Kind::Choice(_) => "str",
            Kind::Rate => "float or str",
            Kind::Flag => "bool",
        }
    }
}

/// A value given for an option, before it is checked against its type.
#[derive(Clone, Debug, PartialEq)]
pub enum Given {
    Float(f64),
    Int(u64),
    Text(String),
    Flag(bool),
    /// no value: the `None` of an optional option
    Nothing,
}

impl std::fmt::Display for Given {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Given::Float(v) => write!(f, "{v}"),
            Given::Int(v) => write!(f, "{v}"),
            Given::Text(v) => write!(f, "{v}"),
            Given::Flag(v) => write!(f, "{v}"),
            Given::Nothing => write!(f, "none"),
        }
    }
}

/// A Rust type an option can have: its [`Kind`] and the conversion of a
/// [`Given`] value (the error is the reason, without the field's name).
pub trait OptionType: Sized {
    const KIND: Kind;
    const OPTIONAL: bool = false;
    fn from_given(given: Given) -> Result<Self, String>;
    /// The value as a user would type it (`none` for no value).
    fn text(&self) -> String;
    /// The value as the edges give it.
    fn given(&self) -> Given;
}

impl Given {
    /// What kind of value this is, for messages (the value itself is quoted,
    /// cut when long, by [`ParameterError`]).
    pub fn kind(&self) -> &'static str {
        match self {
            Given::Float(_) => "a number",
            Given::Int(_) => "an integer",
            Given::Text(_) => "text",
            Given::Flag(_) => "a bool",
            Given::Nothing => "none",
        }
    }
}

/// The reason of a value of the wrong type.
pub fn expected(what: &str, given: &Given) -> String {
    format!("expected {what}, got {}", given.kind())
}

impl OptionType for f64 {
    const KIND: Kind = Kind::Float;
    fn from_given(given: Given) -> Result<Self, String> {
        match given {
            Given::Float(v) => Ok(v),
            Given::Int(v) => Ok(v as f64),
            g => Err(expected("a number", &g)),
        }
    }
    fn text(&self) -> String {
        format!("{self:?}")
    }
    fn given(&self) -> Given {
        Given::Float(*self)
    }
}

impl OptionType for u64 {
    const KIND: Kind = Kind::Int;
    fn from_given(given: Given) -> Result<Self, String> {
        match given {
            Given::Int(v) => Ok(v),
            g => Err(expected("an integer >= 0", &g)),
        }
    }
    fn text(&self) -> String {
        self.to_string()
    }
    fn given(&self) -> Given {
        Given::Int(*self)
    }
}

impl OptionType for bool {
    const KIND: Kind = Kind::Flag;
    fn from_given(given: Given) -> Result<Self, String> {
        match given {
            Given::Flag(v) => Ok(v),
            g => Err(expected("true or false", &g)),
        }
    }
    fn text(&self) -> String {
        self.to_string()
    }
    fn given(&self) -> Given {
        Given::Flag(*self)
    }
}

impl OptionType for String {
    const KIND: Kind = Kind::Text;
    fn from_given(given: Given) -> Result<Self, String> {
        match given {
            Given::Text(v) => Ok(v),
            g => Err(expected("text", &g)),
        }
    }
    fn text(&self) -> String {
        self.clone()
    }
    fn given(&self) -> Given {
        Given::Text(self.clone())
    }
}

impl<T: OptionType> OptionType for Option<T> {
    const KIND: Kind = T::KIND;
    const OPTIONAL: bool = true;
    fn from_given(given: Given) -> Result<Self, String> {
        match given {
            Given::Nothing => Ok(None),
            g => T::from_given(g).map(Some),
        }
    }
    fn text(&self) -> String {
        self.as_ref().map_or_else(|| "none".into(), T::text)
    }
    fn given(&self) -> Given {
        self.as_ref().map_or(Given::Nothing, T::given)
    }
}

/// A controller rate as the edges give it: `"1000"` or `"continuous"`; a
/// number is written as its text, so the TOML key and the JSON value stay text.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct RateText(pub String);

/// Text, or a number as the flag takes it (`control_rate = 500` in TOML, as
/// `--control-rate 500`), kept as its text.
impl<'de> serde::Deserialize<'de> for RateText {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Rate;
        impl serde::de::Visitor<'_> for Rate {
            type Value = RateText;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a rate in Hz or \"continuous\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RateText, E> {
                Ok(RateText(v.to_string()))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<RateText, E> {
                Ok(RateText(v.to_string()))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<RateText, E> {
                Ok(RateText(v.to_string()))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<RateText, E> {
                Ok(RateText(format!("{v}")))
            }
        }
        d.deserialize_any(Rate)
    }
}

impl From<&str> for RateText {
    fn from(s: &str) -> Self {
        Self(s.to_string())
    }
}

impl OptionType for RateText {
    const KIND: Kind = Kind::Rate;
    fn from_given(given: Given) -> Result<Self, String> {
        match given {
            Given::Text(v) => Ok(Self(v)),
            Given::Float(v) => Ok(Self(format!("{v}"))),
            Given::Int(v) => Ok(Self(format!("{v}"))),
            g => Err(expected("a rate in Hz or \"continuous\"", &g)),
        }
    }
    fn text(&self) -> String {
        self.0.clone()
    }
    fn given(&self) -> Given {
        Given::Text(self.0.clone())
    }
}

/// Declare an enum of option values named as the user types them
/// (`oejf`, `model-based`), with serde names, [`OptionType`] and `name()`.
#[macro_export]
macro_rules! names {
    ($(#[$meta:meta])* pub enum $name:ident { $($(#[doc = $doc:literal])* $variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
        pub enum $name {
            $($(#[doc = $doc])* #[serde(rename = $text)] $variant,)+
        }

        // by hand, so that a wrong value in a file names the accepted ones
        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let text = String::deserialize(d)?;
                Self::from_name(&text).ok_or_else(|| {
                    serde::de::Error::custom(format!("expected one of {}, got {text:?}", Self::NAMES.join(", ")))
                })
            }
        }

        impl $name {
            /// Every name, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];

            /// The name as the user types it.
            pub fn name(self) -> &'static str {
                match self { $(Self::$variant => $text,)+ }
            }

            /// The value of a name.
            pub fn from_name(s: &str) -> Option<Self> {
                match s { $($text => Some(Self::$variant),)+ _ => None }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl $crate::options::OptionType for $name {
            const KIND: $crate::options::Kind = $crate::options::Kind::Choice(Self::NAMES);
            fn from_given(given: $crate::options::Given) -> Result<Self, String> {
                match given {
                    $crate::options::Given::Text(s) => Self::from_name(&s)
                        .ok_or_else(|| format!("expected one of {}", Self::NAMES.join(", "))),
                    g => Err($crate::options::expected(&format!("one of {}", Self::NAMES.join(", ")), &g)),
                }
            }
            fn text(&self) -> String {
                self.name().to_string()
            }
            fn given(&self) -> $crate::options::Given {
                $crate::options::Given::Text(self.name().to_string())
            }
        }
    };
}

/// One option of a table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Field {
    /// TOML key and Python keyword; the CLI flag is this with dashes
    pub name: &'static str,
    pub kind: Kind,
    /// whether `None` (no value) is allowed
    pub optional: bool,
    /// SI unit, or `-` for a plain number, or empty for names
    pub unit: &'static str,
    /// one line
    pub doc: &'static str,
}

/// A field with its default as the text a user would type (`none` for no value).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OptionSpec {
    pub field: Field,
    pub default: String,
}

impl OptionSpec {
    /// The CLI flag, `--` and the name with dashes.
    pub fn flag(&self) -> String {
        format!("--{}", self.field.name.replace('_', "-"))
    }

    /// `doc [unit] (default …)`, the help line of every edge.
    pub fn help(&self) -> String {
        let f = &self.field;
        let unit = if f.unit.is_empty() || f.unit == "-" { String::new() } else { format!(" [{}]", f.unit) };
        let choices = match f.kind {
            Kind::Choice(names) => format!(": {}", names.join(", ")),
            _ => String::new(),
        };
        format!("{}{choices}{unit} (default {})", f.doc, self.default)
    }
}

/// An options struct with its table.
pub trait Options: Default + Serialize {
    const FIELDS: &'static [Field];
    /// The value of each field as a user would type it, in table order.
    fn texts(&self) -> Vec<String>;
    /// The value of each field as the edges give it, in table order.
    fn values(&self) -> Vec<Given>;
    /// Set one option by name from a given value; unknown names and values
    /// of the wrong type are errors naming the option.
    fn set(&mut self, name: &str, given: Given) -> Result<(), ParameterError>;
}

/// The table of an options struct with each default as text, from its `Default`.
pub fn specs<T: Options>() -> Vec<OptionSpec> {
    T::FIELDS.iter().zip(T::default().texts()).map(|(f, default)| OptionSpec { field: *f, default }).collect()
}

/// The error of an unknown option name.
pub fn unknown<T: Options>(name: &str) -> ParameterError {
    let names: Vec<&str> = T::FIELDS.iter().map(|f| f.name).collect();
    ParameterError::new("option", name, format!("unknown option; expected one of {}", names.join(", ")))
}

/// Declare an options struct: each field with its type, default expression,
/// unit and one-line doc (the `///` line). Generates the struct (serde,
/// unknown keys rejected, missing keys defaulted), its `Default` and its
/// [`Options`] implementation.
#[macro_export]
macro_rules! options {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(
                #[doc = $doc:literal]
                $field:ident : $ty:ty = $default:expr, unit $unit:literal;
            )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            $(#[doc = $doc] #[doc = concat!("\n\nunit: `", $unit, "`")] pub $field: $ty,)+
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $default,)+ }
            }
        }

        impl $crate::options::Options for $name {
            const FIELDS: &'static [$crate::options::Field] = &[$(
                $crate::options::Field {
                    name: stringify!($field),
                    kind: <$ty as $crate::options::OptionType>::KIND,
                    optional: <$ty as $crate::options::OptionType>::OPTIONAL,
                    unit: $unit,
                    doc: $doc.trim_ascii(),
                },
            )+];

            fn texts(&self) -> Vec<String> {
                vec![$($crate::options::OptionType::text(&self.$field)),+]
            }

            fn values(&self) -> Vec<$crate::options::Given> {
                vec![$($crate::options::OptionType::given(&self.$field)),+]
            }

            fn set(&mut self, name: &str, given: $crate::options::Given) -> Result<(), stewart_core::ParameterError> {
                match name {
                    $(stringify!($field) => {
                        let shown = given.to_string();
                        self.$field = <$ty as $crate::options::OptionType>::from_given(given)
                            .map_err(|reason| stewart_core::ParameterError::new(name, shown, reason))?;
                    })+
                    _ => return Err($crate::options::unknown::<Self>(name)),
                }
                Ok(())
            }
        }
    };
}

/// The clap arguments of a table: `--name-with-dashes`, typed by its kind
/// (a bad number is a usage error), help with the unit and the real default.
pub fn clap_args(specs: &[OptionSpec]) -> Vec<clap::Arg> {
    use clap::builder::PossibleValuesParser;
    use clap::{Arg, ArgAction, value_parser};
    specs
        .iter()
        .map(|s| {
            let f = &s.field;
            let arg = Arg::new(f.name).long(f.name.replace('_', "-")).help(s.help());
            match f.kind {
                Kind::Float => arg.value_parser(value_parser!(f64)).value_name("FLOAT").allow_negative_numbers(true),
                // a negative value is the option's to refuse, by its own rule, not clap's "unexpected argument"
                Kind::Int => arg.value_parser(value_parser!(u64)).value_name("INT").allow_negative_numbers(true),
                // text may be a list starting with a minus (a pose "-0.1,0,1.26")
                Kind::Text => arg.value_name("NAME").allow_hyphen_values(true),
                Kind::Rate => arg.value_name("HZ|continuous").allow_negative_numbers(true),
                Kind::Flag => arg.action(ArgAction::SetTrue),
                Kind::Choice(names) => arg
                    .value_parser(PossibleValuesParser::new(names.iter().copied()))
                    .value_name("NAME")
                    .hide_possible_values(true),
            }
        })
        .collect()
}

/// The values given on a command line for a table's flags, in table order.
pub fn given_values(specs: &[OptionSpec], m: &clap::ArgMatches) -> Vec<(&'static str, Given)> {
    let mut out = Vec::new();
    for s in specs {
        let name = s.field.name;
        let given = match s.field.kind {
            Kind::Float => m.get_one::<f64>(name).copied().map(Given::Float),
            Kind::Int => m.get_one::<u64>(name).copied().map(Given::Int),
            Kind::Flag => m.get_flag(name).then_some(Given::Flag(true)),
            Kind::Text | Kind::Rate | Kind::Choice(_) => m.get_one::<String>(name).cloned().map(Given::Text),
        };
        if let Some(g) = given {
            out.push((name, g));
        }
    }
    out
}

/// Apply given values to an options struct, in order.
pub fn apply<T: Options>(options: &mut T, given: Vec<(&str, Given)>) -> Result<(), ParameterError> {
    for (name, g) in given {
        options.set(name, g)?;
    }
    Ok(())
}

/// The flags of a table as a clap argument group: flatten it into a
/// derived `clap::Args` struct (`#[command(flatten)]`).
pub struct Flags<T> {
    /// the values given, in table order
    pub given: Vec<(&'static str, Given)>,
    table: std::marker::PhantomData<T>,
}

impl<T> Clone for Flags<T> {
    fn clone(&self) -> Self {
        Self { given: self.given.clone(), table: std::marker::PhantomData }
    }
}

impl<T> std::fmt::Debug for Flags<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Flags").field("given", &self.given).finish()
    }
}

impl<T: Options> Flags<T> {
    /// Apply the given flags on top of `options`.
    pub fn apply_to(&self, options: &mut T) -> Result<(), ParameterError> {
        apply(options, self.given.iter().map(|(n, g)| (*n, g.clone())).collect())
    }
}

impl<T: Options> clap::FromArgMatches for Flags<T> {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        Ok(Self { given: given_values(&specs::<T>(), m), table: std::marker::PhantomData })
    }

    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        self.given.extend(given_values(&specs::<T>(), m));
        Ok(())
    }
}

impl<T: Options> clap::Args for Flags<T> {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        cmd.args(clap_args(&specs::<T>()))
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RunConfig;

    /// Each default, typed as its flag, parses back to the `Default`.
    #[test]
    fn run_flags_with_the_default_texts_give_the_defaults() {
        let specs = specs::<RunConfig>();
        let mut argv = vec!["t".to_string()];
        for s in specs.iter().filter(|s| s.default != "none") {
            argv.push(s.flag());
            argv.push(s.default.clone());
        }
        let m = clap::Command::new("t").args(clap_args(&specs)).try_get_matches_from(&argv).unwrap();
        let given = given_values(&specs, &m);
        assert_eq!(given.len(), specs.iter().filter(|s| s.default != "none").count());
        let mut c = RunConfig { duration: 1.0, scheme: crate::config::SchemeName::Js, ..RunConfig::default() };
        apply(&mut c, given).unwrap();
        assert_eq!(c, RunConfig::default());
    }

    /// The table names the serde keys (TOML keys, Python keywords), each once.
    #[test]
    fn run_table_and_serde_keys_are_one_set() {
        let keys: Vec<String> = match serde_json::to_value(RunConfig::default()).unwrap() {
            serde_json::Value::Object(m) => m.keys().cloned().collect(),
            _ => unreachable!(),
        };
        let mut names: Vec<String> = RunConfig::FIELDS.iter().map(|f| f.name.to_string()).collect();
        names.sort();
        let before = names.len();
        names.dedup();
        assert_eq!(names.len(), before, "a name declared twice");
        assert_eq!(names, keys);
    }

    /// Each default, written as a TOML value, reads back to the `Default`.
    #[test]
    fn run_toml_keys_with_the_default_texts_give_the_defaults() {
        for s in specs::<RunConfig>().iter().filter(|s| s.default != "none") {
            let value = match s.field.kind {
                Kind::Float | Kind::Int | Kind::Flag => s.default.clone(),
                _ => format!("{:?}", s.default),
            };
            let c: RunConfig = toml::from_str(&format!("{} = {value}", s.field.name)).unwrap();
            assert_eq!(c, RunConfig::default(), "{}", s.field.name);
        }
        // an optional one: absent is its default, a value sets it
        let c: RunConfig = toml::from_str("pid_kp = 2.5").unwrap();
        assert_eq!(c.pid_kp, Some(2.5));
    }

    #[test]
    fn wrong_types_and_unknown_names_are_errors_naming_the_option() {
        let mut c = RunConfig::default();
        let e = c.set("duration", Given::Text("fast".into())).unwrap_err();
        assert_eq!((e.field.as_str(), e.value.as_str()), ("duration", "fast"));
        let e = c.set("scheme", Given::Text("nope".into())).unwrap_err();
        assert_eq!(e.reason, "expected one of oejf, js, os");
        let e = c.set("duraton", Given::Float(1.0)).unwrap_err();
        assert!(e.reason.starts_with("unknown option; expected one of preset, theta_s_deg"), "{e}");
        c.set("mismatch_seed", Given::Int(3)).unwrap();
        c.set("control_rate", Given::Int(500)).unwrap();
        assert_eq!((c.mismatch_seed, c.control_rate.0.as_str()), (Some(3), "500"));
        c.set("mismatch_seed", Given::Nothing).unwrap();
        assert_eq!(c.mismatch_seed, None);
        assert!(c.set("duration", Given::Nothing).is_err());
    }
}
