//! The instruction sets the batched kernels are compiled for, and which of them this
//! CPU has. A [`crate::Model`] carries the one its kernels run on.

/// The instruction sets the kernel is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512 (F, VL, DQ, BW, CD) with FMA (x86-64-v4): eight lanes to a register.
    Avx512,
    /// AVX2 with FMA (x86-64-v3).
    Avx2,
    /// Whatever the target's baseline is (SSE2 on x86-64), no FMA.
    Baseline,
}

impl Isa {
    /// All of them, best first.
    pub const ALL: [Isa; 3] = [Isa::Avx512, Isa::Avx2, Isa::Baseline];

    /// Whether this CPU can run the kernel compiled for `self`.
    pub fn available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => pulp::x86::V4::try_new().is_some(),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => pulp::x86::V3::try_new().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            Isa::Avx512 | Isa::Avx2 => false,
            Isa::Baseline => true,
        }
    }

    /// The widest instruction set this CPU has.
    pub fn best() -> Isa {
        Isa::ALL.into_iter().find(|i| i.available()).unwrap_or(Isa::Baseline)
    }

    /// Whether the kernels compiled for `self` use fused multiply-adds. Those that do
    /// (AVX-512 and AVX2) compute every lane by the same operations in the same order,
    /// so they give the same bits; the baseline's separate multiply and add do not.
    pub fn fused(self) -> bool {
        !matches!(self, Isa::Baseline)
    }
}
