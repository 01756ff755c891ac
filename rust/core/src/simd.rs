//! Run-time choice of the instruction set a hot loop is compiled for.
//!
//! The same Rust code compiled with wider vector instructions gives the
//! same bits: IEEE arithmetic, rounding and floors are exact either way, and
//! Rust never contracts `a * b + c` into a fused multiply-add on its own.
//!
//! Pass an `#[inline(always)]` closure: it must be inlined into each
//! `#[target_feature]` copy below to be compiled for that copy's
//! instructions.

/// `f()` compiled for the target feature `$feature` when the processor has
/// it, else `$otherwise`.
macro_rules! compiled_for {
    ($feature:tt, $f:ident, $otherwise:expr) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = $feature)]
            fn compiled<R>(f: impl FnOnce() -> R) -> R {
                f()
            }
            if std::arch::is_x86_feature_detected!($feature) {
                // SAFETY: the processor has the feature, checked just above.
                return unsafe { compiled($f) };
            }
        }
        $otherwise
    }};
}

/// `f()` compiled for AVX-512F when the processor has it (wider vectors,
/// and 32 registers, so that filter states stay in registers), else for
/// AVX2, else for the baseline.
#[inline(always)]
pub(crate) fn widest<R>(f: impl FnOnce() -> R) -> R {
    compiled_for!("avx512f", f, avx2(f))
}

/// `f()` compiled for AVX2 when the processor has it, else for the
/// baseline.
#[inline(always)]
pub(crate) fn avx2<R>(f: impl FnOnce() -> R) -> R {
    compiled_for!("avx2", f, f())
}
