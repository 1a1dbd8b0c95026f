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

/// A bit stream for compact codes (share codes pack settings into one): bits appended most
/// significant first, and small numbers as Elias gamma codes.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Bits {
    bytes: Vec<u8>,
    /// Bits written.
    len: usize,
}

impl Bits {
    /// Appends the low `n` (at most 64) bits of `v`.
    pub fn put(&mut self, v: u64, n: u32) {
        for k in (0..n.min(64)).rev() {
            if self.len.is_multiple_of(8) {
                self.bytes.push(0);
            }
            if (v >> k) & 1 == 1 {
                let last = self.bytes.len() - 1;
                self.bytes[last] |= 0x80 >> (self.len % 8);
            }
            self.len += 1;
        }
    }

    /// Appends `v` ≥ 1 as an Elias gamma code: ⌊log₂ v⌋ zeros, then v's bits.
    pub fn gamma(&mut self, v: u64) {
        let v = v.max(1);
        let n = 63 - v.leading_zeros();
        self.put(0, n);
        self.put(v, n + 1);
    }

    /// Appends `v` ≥ 0 as the gamma code of v + 1.
    pub fn count(&mut self, v: u64) {
        match v.checked_add(1) {
            Some(w) => self.gamma(w),
            // u64::MAX + 1 does not fit: 64 zeros then the 65-bit value.
            None => {
                self.put(0, 64);
                self.put(1, 1);
                self.put(0, 64);
            }
        }
    }

    /// The bytes, the last one padded with zeros.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
}

/// Reads what [`Bits`] wrote; every read fails cleanly (`None`) past the end or on a code no
/// writer makes.
#[derive(Clone, Debug)]
pub struct BitReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> BitReader<'a> {
    /// A reader from the first bit of `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    /// The next `n` (at most 64) bits.
    pub fn take(&mut self, n: u32) -> Option<u64> {
        let mut v = 0u64;
        for _ in 0..n.min(64) {
            let byte = *self.bytes.get(self.at / 8)?;
            v = (v << 1) | u64::from((byte >> (7 - self.at % 8)) & 1);
            self.at += 1;
        }
        Some(v)
    }

    /// An Elias gamma code (a value ≥ 1); `None` for a run of more than 63 zeros.
    pub fn gamma(&mut self) -> Option<u64> {
        let mut zeros = 0;
        while self.take(1)? == 0 {
            zeros += 1;
            if zeros > 63 {
                return None;
            }
        }
        let rest = self.take(zeros)?;
        Some((1u64 << zeros) | rest)
    }

    /// What [`Bits::count`] wrote (values up to u64::MAX − 1).
    pub fn count(&mut self) -> Option<u64> {
        Some(self.gamma()? - 1)
    }

    /// Bits read so far.
    pub fn position(&self) -> usize {
        self.at
    }
}

/// A value that packs into a [`Bits`] stream and reads back to the same bits.
pub trait Packed: Sized {
    /// Appends the value.
    fn pack(&self, out: &mut Bits);
    /// Reads a value back; `None` when the stream does not hold one.
    fn unpack(input: &mut BitReader) -> Option<Self>;
}

impl Packed for f32 {
    fn pack(&self, out: &mut Bits) {
        out.put(u64::from(self.to_bits()), 32);
    }

    fn unpack(input: &mut BitReader) -> Option<Self> {
        Some(f32::from_bits(input.take(32)? as u32))
    }
}

impl Packed for Vec2 {
    fn pack(&self, out: &mut Bits) {
        self.x.pack(out);
        self.y.pack(out);
    }

    fn unpack(input: &mut BitReader) -> Option<Self> {
        Some(Vec2::new(f32::unpack(input)?, f32::unpack(input)?))
    }
}

impl Packed for bool {
    fn pack(&self, out: &mut Bits) {
        out.put(u64::from(*self), 1);
    }

    fn unpack(input: &mut BitReader) -> Option<Self> {
        Some(input.take(1)? == 1)
    }
}

/// Unsigned integers pack as gamma codes, so small ones are short.
macro_rules! packed_integer {
    ($($t:ty),*) => {$(
        impl Packed for $t {
            fn pack(&self, out: &mut Bits) {
                out.count(*self as u64);
            }

            fn unpack(input: &mut BitReader) -> Option<Self> {
                <$t>::try_from(input.count()?).ok()
            }
        }
    )*};
}

packed_integer!(u32, u64, usize);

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

        impl $crate::sim::settings::Packed for $t {
            fn pack(&self, out: &mut $crate::sim::settings::Bits) {
                let all = <$t as $crate::sim::settings::Choice>::ALL;
                out.count(all.iter().position(|c| c == self).unwrap_or(0) as u64);
            }

            fn unpack(input: &mut $crate::sim::settings::BitReader) -> Option<Self> {
                let all = <$t as $crate::sim::settings::Choice>::ALL;
                all.get(usize::try_from(input.count()?).ok()?).copied()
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

            /// Appends the fields it sets as (their index in the declaration, their value): the
            /// index, not the name, so a field must never move once codes carry it.
            pub fn pack(&self, out: &mut $crate::sim::settings::Bits) {
                use $crate::sim::settings::Packed;
                let mut k = 0u64;
                let mut set = 0u64;
                $( set += u64::from(self.$field.is_some()); )*
                out.count(set);
                $(
                    if let Some(v) = &self.$field {
                        out.count(k);
                        v.pack(out);
                    }
                    k += 1;
                )*
                let _ = k;
            }

            /// Reads back what [`Self::pack`] wrote: fields in increasing index order, each at
            /// most once, each index one this build knows (the message names what is wrong).
            pub fn unpack(input: &mut $crate::sim::settings::BitReader) -> Result<Self, String> {
                use $crate::sim::settings::Packed;
                let short = || format!("the {} settings end too soon", $section);
                let n = input.count().ok_or_else(short)?;
                let mut patch = Self::NONE;
                let mut last: Option<u64> = None;
                for _ in 0..n {
                    let index = input.count().ok_or_else(short)?;
                    if last.is_some_and(|l| index <= l) {
                        return Err(format!("the {} settings are out of order", $section));
                    }
                    last = Some(index);
                    let mut k = 0u64;
                    let mut known = false;
                    $(
                        if k == index {
                            patch.$field = Some(<$ty>::unpack(input).ok_or_else(short)?);
                            known = true;
                        }
                        k += 1;
                    )*
                    let _ = k;
                    if !known {
                        return Err(format!("setting {index} of {} is not one this mazeflow knows (a newer one made it)", $section));
                    }
                }
                Ok(patch)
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
