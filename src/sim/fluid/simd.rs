//! Which vector instructions the passes use, chosen once, by detection, as a value.
//!
//! Every path does the same IEEE operations in the same order, so each gives the same bits; what
//! changes is how many pairs an instruction holds. [`Lanes::detect`] picks the widest this CPU
//! has unless `MAZEFLOW_SIMD=portable` (or `avx`) caps it, and the passes branch on the value they
//! are handed, once per pass. The tokens [`Avx`] and [`Avx512`] can be made only by detection, so
//! holding one is the proof that calling code built for those instructions is sound.

/// The environment variable that caps the lanes: `portable` (what the browser runs) or `avx`.
pub const SIMD_VAR: &str = "MAZEFLOW_SIMD";

/// Proof that the CPU has AVX: the passes' four-lane loops may be built with its three-operand
/// encodings (the same operations, a tenth fewer instructions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx(());

/// Proof that the CPU has AVX-512F: the PBF search and kernel terms may run sixteen lanes wide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx512(());

/// The vector instructions the passes use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lanes {
    /// Plain four-lane code as the target was built for: what every CPU and the browser run.
    Portable,
    /// The four-lane loops built with AVX's encodings.
    Avx(Avx),
    /// AVX's encodings, and the PBF search and kernel terms sixteen lanes wide.
    Avx512(Avx, Avx512),
}

impl Default for Lanes {
    /// [`Lanes::detect`].
    fn default() -> Self {
        Self::detect()
    }
}

impl Lanes {
    /// The widest this CPU has, capped by [`SIMD_VAR`] (`portable` or `avx`; any other value, or
    /// none, caps nothing).
    pub fn detect() -> Self {
        let best = Self::best();
        match std::env::var(SIMD_VAR).as_deref() {
            Ok("portable") => Self::Portable,
            Ok("avx") => best.capped_at_avx(),
            _ => best,
        }
    }

    /// The widest this CPU has, whatever the environment says.
    pub fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx") {
                return Self::Avx512(Avx(()), Avx512(()));
            }
            if std::arch::is_x86_feature_detected!("avx") {
                return Self::Avx(Avx(()));
            }
        }
        Self::Portable
    }

    /// These lanes with no more than AVX's four.
    pub fn capped_at_avx(self) -> Self {
        match self {
            Self::Avx512(avx, _) => Self::Avx(avx),
            other => other,
        }
    }

    /// AVX's encodings, if these lanes include them.
    #[inline(always)]
    pub fn avx(self) -> Option<Avx> {
        match self {
            Self::Portable => None,
            Self::Avx(avx) | Self::Avx512(avx, _) => Some(avx),
        }
    }

    /// The sixteen-lane paths, if these lanes include them.
    #[inline(always)]
    pub fn avx512(self) -> Option<Avx512> {
        match self {
            Self::Avx512(_, wide) => Some(wide),
            _ => None,
        }
    }

    /// A short name: `portable`, `avx` or `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Portable => "portable",
            Self::Avx(_) => "avx",
            Self::Avx512(..) => "avx512",
        }
    }

    /// Runs `f` built with the widest encodings these lanes allow. Only code inlined into `f` is
    /// built so: closures passed in are `#[inline(always)]`.
    #[inline(always)]
    pub fn run<R>(self, f: impl FnOnce() -> R) -> R {
        match self.avx() {
            Some(avx) => avx.run(f),
            None => f(),
        }
    }
}

impl Avx {
    /// Runs `f` with AVX enabled, so what inlines into it is built for AVX.
    #[inline(always)]
    pub fn run<R>(self, f: impl FnOnce() -> R) -> R {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: an `Avx` is made only after detecting AVX (`Lanes::best`).
            unsafe { with_avx(f) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            f()
        }
    }
}

/// `f()` with AVX enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn with_avx<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_only_narrow_and_portable_has_no_tokens() {
        assert_eq!(Lanes::Portable.avx(), None);
        assert_eq!(Lanes::Portable.avx512(), None);
        let best = Lanes::best();
        assert_eq!(best.capped_at_avx().avx512(), None);
        assert_eq!(best.capped_at_avx().avx(), best.avx());
        assert_eq!(Lanes::Portable.run(|| 3), 3);
        assert_eq!(best.run(|| 4), 4);
    }
}
