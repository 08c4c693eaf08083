//! Runs a hot loop compiled for AVX2 where the CPU has it, and as it is elsewhere.
//!
//! The crate is built for the baseline x86-64 (SSE2), so that the binary runs on any x86-64
//! machine; the band LU's kernels are compiled for AVX2 and chosen at run time
//! ([`super::band`]). The film's other heavy per-cell passes (residual, Jacobian, gap, state
//! derivatives, load linearization, friction) are defined through [`avx2_method`]:
//! the same code with wider vectors and the same results to the bit (Rust never fuses a
//! multiply and an add on its own, and the loops keep their order of summation). Over issue
//! 3's cycle 8.45e9 → 8.03e9 instructions (−5 %, cachegrind, BENCHMARKS.md session 35). The
//! load, the outputs' loads, the relaxation and the residual scale stay as they are: compiled
//! for AVX2 they took more instructions (a callee no longer inlined, wider loop set-up). The
//! flows were dispatched too until they came to skip every face away from the feed (session
//! 35), which left nothing worth widening.
//! This module knows nothing of films.

/// Defines method `$name` that runs `$body` (an `#[inline(always)]` method of the same
/// arguments) compiled with AVX2 enabled when this CPU has it (through `$avx`, a method of
/// its own, checked once and then a load of a cached flag), and as it is otherwise.
macro_rules! avx2_method {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident $(<$(const $c:ident : $cty:ty),*>)? / $avx:ident => $body:ident
            (&self $(, $arg:ident : $ty:ty)* $(,)?) $(-> $ret:ty)?
    ) => {
        $(#[$meta])*
        $vis fn $name $(<$(const $c: $cty),*>)? (&self $(, $arg: $ty)*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked just above).
                return unsafe { self.$avx $(::<$($c),*>)? ($($arg),*) };
            }
            self.$body $(::<$($c),*>)? ($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn $avx $(<$(const $c: $cty),*>)? (&self $(, $arg: $ty)*) $(-> $ret)? {
            self.$body $(::<$($c),*>)? ($($arg),*)
        }
    };
}
pub(crate) use avx2_method;

#[cfg(test)]
mod tests {
    struct Squares(Vec<f64>);
    impl Squares {
        super::avx2_method! {
            fn sum / sum_avx2 => sum_body(&self, scale: f64) -> f64
        }
        #[inline(always)]
        fn sum_body(&self, scale: f64) -> f64 {
            self.0.iter().map(|v| scale * v * v).sum()
        }
    }

    /// The dispatched method returns its body's value, with or without AVX2.
    #[test]
    fn the_method_returns_its_body_s_value() {
        let s = Squares((0..37).map(|i| i as f64 * 0.1).collect());
        assert_eq!(s.sum(2.0), s.sum_body(2.0));
        assert_eq!(
            s.sum(2.0),
            (0..37).map(|i| 2.0 * (i as f64 * 0.1).powi(2)).sum::<f64>()
        );
    }
}
