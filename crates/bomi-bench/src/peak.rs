//! The machine's peak rate of double-precision multiply-adds, measured: independent
//! chains of fused multiply-adds on registers, no memory traffic. It bounds what any
//! kernel can do on these cores, so `bench/compare_sklearn.py` divides a fit's
//! multiply-adds by it to get the fit's arithmetic floor.

/// Independent 4-wide accumulators: more than an FMA's latency × throughput on current
/// x86 cores (5 × 1 on Zen 1, 4 × 2 on Skylake), so no chain waits on itself.
const CHAINS: usize = 12;

/// Multiply-adds one call of [`multiply_adds`] performs per iteration.
pub const PER_ITERATION: usize = CHAINS * 4;

/// Runs `iterations` × [`PER_ITERATION`] multiply-adds and returns a value that depends on
/// all of them (so that none is optimised away). Fused on x86-64 with AVX2 and FMA,
/// separate multiplies and adds elsewhere; the second element says which.
pub fn multiply_adds(iterations: usize) -> (f64, bool) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the processor has AVX2 and FMA (checked just above).
        return (unsafe { fused(iterations) }, true);
    }
    (portable(iterations), false)
}

/// The chains as plain arrays: `acc = acc · m + a` lane by lane.
fn portable(iterations: usize) -> f64 {
    let (m, a) = (
        std::hint::black_box(0.999_999_9),
        std::hint::black_box(1e-9),
    );
    let mut acc = [[1.0f64; 4]; CHAINS];
    for _ in 0..iterations {
        for chain in &mut acc {
            for v in chain.iter_mut() {
                *v = *v * m + a;
            }
        }
    }
    acc.iter().flatten().sum()
}

/// The chains in AVX registers with `_mm256_fmadd_pd`.
///
/// # Safety
/// AVX2 and FMA must be available.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fused(iterations: usize) -> f64 {
    use std::arch::x86_64::*;
    let m = _mm256_set1_pd(std::hint::black_box(0.999_999_9));
    let a = _mm256_set1_pd(std::hint::black_box(1e-9));
    let mut acc = [_mm256_set1_pd(1.0); CHAINS];
    for _ in 0..iterations {
        for reg in &mut acc {
            *reg = _mm256_fmadd_pd(*reg, m, a);
        }
    }
    let mut lanes = [0.0f64; 4];
    let mut total = 0.0;
    for reg in acc {
        // SAFETY: `lanes` holds 4 doubles.
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), reg) };
        total += lanes.iter().sum::<f64>();
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both paths compute the same chains: x ← 0.9999999 x + 1e-9 from 1, n times, in
    /// every lane, whose closed form is m^n + a (1 − m^n) / (1 − m).
    #[test]
    fn chains_follow_their_closed_form() {
        let (m, a, n) = (0.999_999_9f64, 1e-9, 1000);
        let one = m.powi(n) + a * (1.0 - m.powi(n)) / (1.0 - m);
        let want = one * PER_ITERATION as f64;
        let (fast, _) = multiply_adds(n as usize);
        for got in [fast, portable(n as usize)] {
            assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        }
    }
}
