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

/// Dot product with 16 independent partial sums, so the compiler keeps it in vector registers.
#[inline(always)]
pub(crate) fn dot<const FMA: bool>(a: &[f32], b: &[f32]) -> f32 {
    debug_assert_eq!(a.len(), b.len());
    const LANES: usize = 16;
    let mut acc = [0.0f32; LANES];
    let mut a_chunks = a.chunks_exact(LANES);
    let mut b_chunks = b.chunks_exact(LANES);
    for (ca, cb) in (&mut a_chunks).zip(&mut b_chunks) {
        for k in 0..LANES {
            acc[k] = mul_add::<FMA>(ca[k], cb[k], acc[k]);
        }
    }
    let mut tail = 0.0f32;
    for (x, y) in a_chunks.remainder().iter().zip(b_chunks.remainder()) {
        tail = mul_add::<FMA>(*x, *y, tail);
    }
    let mut half = [0.0f32; LANES / 2];
    for k in 0..LANES / 2 {
        half[k] = acc[k] + acc[k + LANES / 2];
    }
    half.iter().sum::<f32>() + tail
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
    fn dot_and_axpy_match_plain_loops() {
        // 37 elements: two full 16-lane chunks and a 5-element tail.
        let a: Vec<f32> = (0..37).map(|i| i as f32 * 0.5 - 3.0).collect();
        let b: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.25).collect();
        let expected: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot::<false>(&a, &b) - expected).abs() < 1e-3);
        assert!((dot::<true>(&a, &b) - expected).abs() < 1e-3);
        let mut y = b.clone();
        axpy::<false>(&mut y, 2.0, &a);
        for i in 0..37 {
            assert_eq!(y[i], b[i] + 2.0 * a[i]);
        }
    }
}
