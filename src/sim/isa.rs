//! The instruction sets the simulation's hot loops are compiled for,
//! chosen at run time: the integration (one long latency chain of scalar
//! right-hand sides, whose stages spill to the stack with 16 registers)
//! and the output pass (a vectorised loop over the samples).
//!
//! Rust never contracts a multiply and an add into a fused one, so every
//! level rounds exactly as the plain build: the results are the same to
//! the bit on every processor (tested for each level the processor has).
//!
//! AVX-512 (with VL, so scalar and 256-bit code get 32 registers too)
//! made the 10 kHz laboratory impact ≈ 9 % faster than AVX2 and the
//! 2 kHz one ≈ 5 %, in paired runs on the two cores of an AMD EPYC.

/// An instruction-set level, widest last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// The build's baseline (SSE2 on x86-64).
    Plain,
    /// AVX2: 256-bit vectors.
    Avx2,
    /// AVX-512 F, VL and DQ: 512-bit vectors and 32 vector registers.
    Avx512,
}

impl Isa {
    /// Every level, narrowest first.
    #[cfg(test)]
    pub(crate) const ALL: [Isa; 3] = [Isa::Plain, Isa::Avx2, Isa::Avx512];

    /// Whether this processor has the level (the standard library caches
    /// the detection: a load and a bit test).
    #[inline]
    pub(crate) fn available(self) -> bool {
        match self {
            Isa::Plain => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                    && std::arch::is_x86_feature_detected!("avx512dq")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// `k.run()` compiled for this level if the processor has it, the
    /// plain build otherwise: the same results to the bit either way.
    #[inline(always)]
    pub(crate) fn run<K: Kernel>(self, k: K) -> K::Output {
        #[cfg(target_arch = "x86_64")]
        if self.available() {
            match self {
                // SAFETY: the processor has the level (checked just above).
                Isa::Avx512 => return unsafe { run_avx512(k) },
                // SAFETY: as above.
                Isa::Avx2 => return unsafe { run_avx2(k) },
                Isa::Plain => {}
            }
        }
        k.run()
    }

    /// The widest level this processor has.
    #[inline]
    pub(crate) fn best() -> Isa {
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|l| l.available())
            .unwrap_or(Isa::Plain)
    }
}

/// Work to compile for each level: [`Isa::run`] calls [`Kernel::run`]
/// from a function built for the level, into which it is inlined (so an
/// implementation is `#[inline(always)]`, and so is everything hot it
/// calls).
pub(crate) trait Kernel {
    /// What the work returns.
    type Output;
    /// Do the work.
    fn run(self) -> Self::Output;
}

/// [`Kernel::run`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2<K: Kernel>(k: K) -> K::Output {
    k.run()
}

/// [`Kernel::run`] compiled for AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq")]
fn run_avx512<K: Kernel>(k: K) -> K::Output {
    k.run()
}
