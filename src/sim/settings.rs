//! Settings declared once with their bounds. A field's unit, range and default are written in one
//! place ([`settings!`]), and the same bounds check a scene file or a flag (`check`), bring a value
//! set from the panel or a script into range (`clamp`), and give the panel its slider ranges
//! (`BOUNDS`), so what validation accepts the clamp leaves unchanged.

use glam::Vec2;
use std::fmt::Display;
use std::ops::RangeInclusive;

/// A value a setting can hold, with what bounds it.
pub trait Setting: Copy + PartialEq + Display {
    /// What bounds it: a range, or the list of allowed values.
    type Bounds;
    /// Whether the value is allowed (NaN never is).
    fn within(self, bounds: &Self::Bounds) -> bool;
    /// The value brought into bounds: an allowed value comes back unchanged, and a value with no
    /// nearest allowed one (NaN) becomes `fallback`.
    fn clamp_to(self, bounds: &Self::Bounds, fallback: Self) -> Self;
    /// The bounds in words, for messages: "within 0..=1".
    fn describe(bounds: &Self::Bounds) -> String;
    /// Whether two values are the same to the bit (so a NaN equals itself and 0 differs from
    /// −0): what a patch of the differences must reproduce exactly.
    fn same(&self, other: &Self) -> bool;
}

impl Setting for f32 {
    type Bounds = RangeInclusive<f32>;

    fn within(self, bounds: &Self::Bounds) -> bool {
        bounds.contains(&self)
    }

    fn clamp_to(self, bounds: &Self::Bounds, fallback: Self) -> Self {
        if self.is_nan() { fallback } else { self.clamp(*bounds.start(), *bounds.end()) }
    }

    fn describe(bounds: &Self::Bounds) -> String {
        format!("within {}..={}", bounds.start(), bounds.end())
    }

    fn same(&self, other: &Self) -> bool {
        self.to_bits() == other.to_bits()
    }
}

/// Integer settings: always in range after a clamp.
macro_rules! integer_setting {
    ($($t:ty),*) => {$(
        impl Setting for $t {
            type Bounds = RangeInclusive<$t>;

            fn within(self, bounds: &Self::Bounds) -> bool {
                bounds.contains(&self)
            }

            fn clamp_to(self, bounds: &Self::Bounds, _fallback: Self) -> Self {
                self.clamp(*bounds.start(), *bounds.end())
            }

            fn describe(bounds: &Self::Bounds) -> String {
                format!("within {}..={}", bounds.start(), bounds.end())
            }

            fn same(&self, other: &Self) -> bool {
                self == other
            }
        }
    )*};
}

integer_setting!(u32, u64, usize);

/// A vector bounded in length (the bounds are the length's).
impl Setting for Vec2 {
    type Bounds = RangeInclusive<f32>;

    fn within(self, bounds: &Self::Bounds) -> bool {
        // Squared lengths on both sides, so the check and the clamp agree to the last bit.
        let l2 = self.length_squared();
        self.is_finite() && l2 >= bounds.start() * bounds.start() && l2 <= bounds.end() * bounds.end()
    }

    fn clamp_to(self, bounds: &Self::Bounds, fallback: Self) -> Self {
        if !self.is_finite() {
            return fallback;
        }
        if self.within(bounds) {
            return self;
        }
        // Rounding can leave a rescaled vector a hair outside; step it in until it is not.
        let mut v = self.clamp_length(*bounds.start(), *bounds.end());
        while !v.within(bounds) && v != Vec2::ZERO {
            v *= if v.length_squared() > bounds.end() * bounds.end() { 1.0 - f32::EPSILON } else { 1.0 + f32::EPSILON };
        }
        v
    }

    fn describe(bounds: &Self::Bounds) -> String {
        format!("a finite vector of length {}..={}", bounds.start(), bounds.end())
    }

    fn same(&self, other: &Self) -> bool {
        self.x.same(&other.x) && self.y.same(&other.y)
    }
}

/// The bounds of a setting any value of its type may take: a choice's variants, a switch.
pub const ANY: () = ();

/// Implements [`Setting`] for a type every value of which is allowed, described as `$what`.
macro_rules! any_value_setting {
    ($t:ty, $what:expr) => {
        impl $crate::sim::settings::Setting for $t {
            type Bounds = ();

            fn within(self, _: &()) -> bool {
                true
            }

            fn clamp_to(self, _: &(), _fallback: Self) -> Self {
                self
            }

            fn describe(_: &()) -> String {
                $what
            }

            fn same(&self, other: &Self) -> bool {
                self == other
            }
        }
    };
}

any_value_setting!(bool, "true or false".into());

/// A choice among named values: every variant is allowed.
pub trait Choice: Copy + PartialEq + 'static {
    /// Every variant, in the order menus list them.
    const ALL: &'static [Self];
    /// The name scene files and the command line use.
    fn name(self) -> &'static str;
}

/// Implements [`Setting`] and `Display` for a [`Choice`] enum.
macro_rules! choice_setting {
    ($t:ty) => {
        $crate::sim::settings::any_value_setting!($t, {
            let names: Vec<&str> = <$t as $crate::sim::settings::Choice>::ALL
                .iter()
                .map(|c| $crate::sim::settings::Choice::name(*c))
                .collect();
            format!("one of {}", names.join(", "))
        });

        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str($crate::sim::settings::Choice::name(*self))
            }
        }
    };
}

pub(crate) use {any_value_setting, choice_setting};

/// Declares a settings struct: each field with its doc, type, default and bounds. Generates:
/// - the struct, each field's doc ending with its bounds and default, and `Default`;
/// - a bounds struct of the same field names with the const `BOUNDS`;
/// - `FIELDS`, the field names in order, and `values`, each field's value as text in that
///   order (for CSV columns and labels);
/// - a patch struct of the same fields as `Option`s: some fields' values, which `apply` sets
///   and nothing else (a preset is one), and `diff`, what differs between two settings;
/// - `check_bounds` / `clamp_bounds`, which name a bad field as `section.field`.
macro_rules! settings {
    (
        $(#[$meta:meta])*
        pub struct $name:ident / $bounds_name:ident / $patch_name:ident, section $section:literal {
            $(
                $(#[doc = $doc:literal])*
                pub $field:ident: $ty:ty = $default:expr, bounds $bounds:expr;
            )*
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $(
                $(#[doc = $doc])*
                #[doc = ""]
                #[doc = concat!("Bounds: `", stringify!($bounds), "`. Default: `", stringify!($default), "`.")]
                pub $field: $ty,
            )*
        }

        #[doc = concat!("The bounds of every field of [`", stringify!($name), "`], one per field.")]
        #[derive(Clone, Debug, PartialEq)]
        pub struct $bounds_name {
            $(
                #[doc = concat!("Bounds of `", stringify!($field), "`.")]
                pub $field: <$ty as $crate::sim::settings::Setting>::Bounds,
            )*
        }

        #[doc = concat!("Some fields of [`", stringify!($name), "`]: the ones that are `Some` are set by ")]
        #[doc = "[`Self::apply`], and nothing else is."]
        #[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $patch_name {
            $(
                #[doc = concat!("`", stringify!($field), "`, if set.")]
                #[serde(skip_serializing_if = "Option::is_none")]
                pub $field: Option<$ty>,
            )*
        }

        impl $patch_name {
            /// Sets nothing.
            pub const NONE: Self = Self { $($field: None,)* };

            /// Sets the fields this patch holds; the others keep their values.
            pub fn apply(&self, to: &mut $name) {
                $(
                    if let Some(v) = self.$field {
                        to.$field = v;
                    }
                )*
            }

            /// The fields of `new` that differ from `base`, bit for bit.
            pub fn diff(base: &$name, new: &$name) -> Self {
                use $crate::sim::settings::Setting;
                Self { $($field: (!new.$field.same(&base.$field)).then_some(new.$field),)* }
            }

            /// The names of the fields it sets, in declaration order.
            pub fn fields(&self) -> Vec<&'static str> {
                let mut names = Vec::new();
                $(
                    if self.$field.is_some() {
                        names.push(stringify!($field));
                    }
                )*
                names
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $default,)* }
            }
        }

        impl $name {
            /// Every field's bounds: what a scene file may set, what the clamp brings a value into
            /// and the range the panel offers.
            pub const BOUNDS: $bounds_name = $bounds_name { $($field: $bounds,)* };

            /// The field names, in declaration order (as scene files name them).
            pub const FIELDS: &'static [&'static str] = &[$(stringify!($field),)*];

            /// Every field's value as text, in the order of [`Self::FIELDS`].
            pub fn values(&self) -> Vec<String> {
                vec![$(self.$field.to_string(),)*]
            }

            /// The first field out of its bounds, named as a scene file names it.
            fn check_bounds(&self) -> Result<(), String> {
                use $crate::sim::settings::Setting;
                $(
                    if !self.$field.within(&Self::BOUNDS.$field) {
                        return Err(format!(
                            "{}.{} must be {}, got {}",
                            $section,
                            stringify!($field),
                            <$ty as Setting>::describe(&Self::BOUNDS.$field),
                            self.$field
                        ));
                    }
                )*
                Ok(())
            }

            /// Every field brought into its bounds (an allowed value unchanged, NaN to the default).
            fn clamp_bounds(&self) -> Self {
                use $crate::sim::settings::Setting;
                let d = Self::default();
                Self { $($field: self.$field.clamp_to(&Self::BOUNDS.$field, d.$field),)* }
            }
        }
    };
}

pub(crate) use settings;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allowed_values_survive_the_clamp_and_clamped_values_are_allowed() {
        let r = 0.5f32..=2.0;
        for v in [0.5f32, 1.0, 2.0, -0.0, 0.0, 0.49, 2.01, f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            let c = v.clamp_to(&r, 1.0);
            assert!(c.within(&r), "{v} → {c}");
            if v.within(&r) {
                assert_eq!(c.to_bits(), v.to_bits(), "{v} must come back unchanged");
            }
        }
        assert_eq!(f32::NAN.clamp_to(&r, 1.5), 1.5);
        let g = 0.0f32..=1000.0;
        for v in [
            Vec2::new(0.0, -9.81),
            Vec2::new(600.0, -800.0),
            Vec2::new(600.0, -800.0001),
            Vec2::new(1e12, -1e12),
            Vec2::new(f32::NAN, 0.0),
            Vec2::splat(f32::INFINITY),
            Vec2::ZERO,
        ] {
            let c = v.clamp_to(&g, Vec2::Y);
            assert!(c.within(&g), "{v} → {c}");
            if v.within(&g) {
                assert_eq!(c, v);
            }
        }
        assert_eq!(7u32.clamp_to(&(1..=5), 3), 5);
        assert_eq!(u32::MAX.clamp_to(&(1..=5), 3), 5);
    }

    #[test]
    fn messages_name_the_bounds() {
        assert_eq!(f32::describe(&(0.0..=1.0)), "within 0..=1");
        assert_eq!(u32::describe(&(2..=200)), "within 2..=200");
        assert!(Vec2::describe(&(0.0..=1000.0)).contains("length 0..=1000"));
    }
}
