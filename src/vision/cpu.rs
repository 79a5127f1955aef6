//! Which build of the hot loops to run: the AVX2+FMA one when the CPU has it, else portable code.
//!
//! The crate is compiled for the baseline x86-64 target (SSE2), so the loops that matter are
//! written once as `#[inline(always)]` generic code and instantiated twice: inside a
//! `#[target_feature(enable = "avx2,fma")]` wrapper and as plain code. `FMA` in those generics
//! says whether `mul_add` is a single instruction (it is a slow libm call otherwise).

/// True when the AVX2+FMA builds may run on this CPU (checked once, then cached by std).
#[inline]
pub(crate) fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `acc + a * b`, fused when the build has FMA.
#[inline(always)]
pub(crate) fn mul_add<const FMA: bool>(a: f32, b: f32, acc: f32) -> f32 {
    if FMA { a.mul_add(b, acc) } else { acc + a * b }
}

/// Adds `a . b` into 8 partial sums; the lengths must be multiples of 8.
#[inline(always)]
pub(crate) fn dot_acc<const FMA: bool>(acc: &mut [f32; 8], a: &[f32], b: &[f32]) {
    debug_assert!(a.len() == b.len() && a.len() % 8 == 0);
    for (ca, cb) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        for k in 0..8 {
            acc[k] = mul_add::<FMA>(ca[k], cb[k], acc[k]);
        }
    }
}

/// [`dot_acc`] for two weight vectors against one shared operand `a`, read once.
#[inline(always)]
pub(crate) fn dot2_acc<const FMA: bool>(
    acc1: &mut [f32; 8],
    acc2: &mut [f32; 8],
    a: &[f32],
    b1: &[f32],
    b2: &[f32],
) {
    debug_assert!(a.len() == b1.len() && a.len() == b2.len() && a.len() % 8 == 0);
    for ((ca, c1), c2) in a
        .chunks_exact(8)
        .zip(b1.chunks_exact(8))
        .zip(b2.chunks_exact(8))
    {
        for k in 0..8 {
            acc1[k] = mul_add::<FMA>(ca[k], c1[k], acc1[k]);
            acc2[k] = mul_add::<FMA>(ca[k], c2[k], acc2[k]);
        }
    }
}

/// Sum of 8 partial sums.
#[inline(always)]
pub(crate) fn reduce(acc: &[f32; 8]) -> f32 {
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
}

/// `y += alpha * x`.
#[inline(always)]
pub(crate) fn axpy<const FMA: bool>(y: &mut [f32], alpha: f32, x: &[f32]) {
    debug_assert_eq!(x.len(), y.len());
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi = mul_add::<FMA>(alpha, *xi, *yi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_accumulators_and_axpy_match_plain_loops() {
        // 37 elements; the dot products use the first 32 (whole 8-lane chunks).
        let a: Vec<f32> = (0..37).map(|i| i as f32 * 0.5 - 3.0).collect();
        let b: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.25).collect();
        let (mut acc1, mut acc2) = ([0.0; 8], [0.0; 8]);
        dot2_acc::<true>(&mut acc1, &mut acc2, &a[..32], &b[..32], &a[..32]);
        let head: f32 = a[..32].iter().zip(&b[..32]).map(|(x, y)| x * y).sum();
        assert!((reduce(&acc1) - head).abs() < 1e-3);
        assert!((reduce(&acc2) - a[..32].iter().map(|x| x * x).sum::<f32>()).abs() < 1e-3);
        let mut acc = [0.0; 8];
        dot_acc::<false>(&mut acc, &a[..32], &b[..32]);
        assert!((reduce(&acc) - head).abs() < 1e-3);
        let mut y = b.clone();
        axpy::<false>(&mut y, 2.0, &a);
        for i in 0..37 {
            assert_eq!(y[i], b[i] + 2.0 * a[i]);
        }
    }
}
