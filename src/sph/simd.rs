//! Which instruction set the inner loops use, chosen at run time.
//!
//! The library is built for the baseline of its target (x86-64 with SSE2,
//! aarch64 with NEON), where the compiler vectorises the loops over arrays
//! four lanes wide. On an x86-64 CPU with AVX2 the loops that have a path of
//! their own ([`Isa::Avx2`]) run eight lanes wide. Every path gives the same
//! result to the bit: none uses fused multiply-adds, whose rounding differs.
//!
//! AVX-512 has no path: its intrinsics need Rust 1.89, above the crate's
//! minimum, and no machine the project is measured on has it.

use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction set a loop has a path for.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// The target's baseline, vectorised by the compiler.
    Baseline = 1,
    /// x86-64 AVX2: eight f32 lanes, the hits compressed by a table.
    Avx2 = 2,
}

impl Isa {
    /// Every path, the baseline first.
    pub const ALL: [Isa; 2] = [Isa::Baseline, Isa::Avx2];

    /// Whether the running CPU can take this path.
    pub fn available(self) -> bool {
        match self {
            Isa::Baseline => true,
            Isa::Avx2 => avx2_detected(),
        }
    }

    /// The widest path the running CPU can take.
    pub fn best() -> Isa {
        if Isa::Avx2.available() {
            Isa::Avx2
        } else {
            Isa::Baseline
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn avx2_detected() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("popcnt")
}

#[cfg(not(target_arch = "x86_64"))]
fn avx2_detected() -> bool {
    false
}

/// The path in use: 0 until the first call of [`active`] chooses the best.
static ACTIVE: AtomicU8 = AtomicU8::new(0);

/// The path the loops take: [`Isa::best`] unless [`set_active`] chose
/// another.
#[inline]
pub fn active() -> Isa {
    match ACTIVE.load(Ordering::Relaxed) {
        1 => Isa::Baseline,
        2 => Isa::Avx2,
        _ => {
            let best = Isa::best();
            ACTIVE.store(best as u8, Ordering::Relaxed);
            best
        }
    }
}

/// Makes every loop of the process take `isa` from its next call (for
/// measuring one path against another; results do not change). Returns
/// `false`, and changes nothing, where the CPU cannot take it.
pub fn set_active(isa: Isa) -> bool {
    if !isa.available() {
        return false;
    }
    ACTIVE.store(isa as u8, Ordering::Relaxed);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unless told otherwise the loops take the widest path the CPU has:
    /// AVX2 wherever the CPU reports it.
    #[test]
    fn the_loops_take_the_widest_path_the_cpu_has() {
        assert_eq!(active(), Isa::best());
        assert!(Isa::Baseline.available());
        #[cfg(target_arch = "x86_64")]
        assert_eq!(
            Isa::Avx2.available(),
            std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("popcnt")
        );
        assert_eq!(Isa::best() == Isa::Avx2, Isa::Avx2.available());
    }
}
