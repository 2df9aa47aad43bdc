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

    /// The widest level this processor has.
    #[inline]
    pub(crate) fn best() -> Isa {
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|l| l.available())
            .unwrap_or(Isa::Plain)
    }
}
