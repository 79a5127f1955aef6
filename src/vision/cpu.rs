//! Which build of the hot loops to run: the AVX2+FMA one when the CPU has it, else portable code.
//!
//! The crate is compiled for the baseline x86-64 target (SSE2), so the loops that matter are
//! written once as `#[inline(always)]` code generic over an [`Isa`] and instantiated twice: for
//! [`Portable`] as plain code, and for [`Avx2Fma`] inside a `#[target_feature(enable =
//! "avx2,fma")]` wrapper. `Isa::FMA` says whether `mul_add` is a single instruction (it is a slow
//! libm call otherwise).
//!
//! A value of [`Avx2Fma`] is the proof that the CPU has both features: it is zero-sized and its
//! only constructor, [`Avx2Fma::detect`], asks the CPU at run time. Every kernel that needs the
//! features takes one by value, so code that could run them on a CPU without the features does
//! not compile; the `unsafe` blocks that enter `#[target_feature]` code cite the token they hold.
//! The kernels themselves live in `x86_64` submodules next to the portable code they speed up.

/// An instruction set that the generic kernels are instantiated for.
pub(crate) trait Isa: Copy {
    /// `mul_add` is a single instruction in this build.
    const FMA: bool;

    /// The proof that AVX2 and FMA may run, when this is the build that uses them.
    #[cfg(target_arch = "x86_64")]
    fn avx2_fma(self) -> Option<Avx2Fma>;
}

/// Baseline code: no intrinsics, no fused multiply-add.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Portable;

impl Isa for Portable {
    const FMA: bool = false;

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2_fma(self) -> Option<Avx2Fma> {
        None
    }
}

/// Proof that this CPU executes AVX2 and FMA instructions. The private field makes
/// [`Avx2Fma::detect`] the only way to get one.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Avx2Fma(());

#[cfg(target_arch = "x86_64")]
impl Avx2Fma {
    /// The token, when the CPU has AVX2 and FMA (checked at run time, then cached by std).
    #[inline]
    pub(crate) fn detect() -> Option<Self> {
        let supported =
            std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        supported.then_some(Self(()))
    }
}

#[cfg(target_arch = "x86_64")]
impl Isa for Avx2Fma {
    const FMA: bool = true;

    #[inline(always)]
    fn avx2_fma(self) -> Option<Avx2Fma> {
        Some(self)
    }
}

/// Fused arithmetic without intrinsics, for tests of the `FMA` paths on any CPU.
#[cfg(test)]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fused;

#[cfg(test)]
impl Isa for Fused {
    const FMA: bool = true;

    #[cfg(target_arch = "x86_64")]
    fn avx2_fma(self) -> Option<Avx2Fma> {
        None
    }
}

/// `acc + a * b`, fused when the build has FMA.
#[inline(always)]
pub(crate) fn mul_add<I: Isa>(a: f32, b: f32, acc: f32) -> f32 {
    if I::FMA {
        a.mul_add(b, acc)
    } else {
        acc + a * b
    }
}

/// Adds `a . b` into 8 partial sums; the lengths must be multiples of 8.
#[inline(always)]
pub(crate) fn dot_acc<I: Isa>(acc: &mut [f32; 8], a: &[f32], b: &[f32]) {
    debug_assert!(a.len() == b.len() && a.len() % 8 == 0);
    for (ca, cb) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        for k in 0..8 {
            acc[k] = mul_add::<I>(ca[k], cb[k], acc[k]);
        }
    }
}

/// [`dot_acc`] for two weight vectors against one shared operand `a`, read once.
#[inline(always)]
pub(crate) fn dot2_acc<I: Isa>(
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
            acc1[k] = mul_add::<I>(ca[k], c1[k], acc1[k]);
            acc2[k] = mul_add::<I>(ca[k], c2[k], acc2[k]);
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
pub(crate) fn axpy<I: Isa>(y: &mut [f32], alpha: f32, x: &[f32]) {
    debug_assert_eq!(x.len(), y.len());
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi = mul_add::<I>(alpha, *xi, *yi);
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
        dot2_acc::<Fused>(&mut acc1, &mut acc2, &a[..32], &b[..32], &a[..32]);
        let head: f32 = a[..32].iter().zip(&b[..32]).map(|(x, y)| x * y).sum();
        assert!((reduce(&acc1) - head).abs() < 1e-3);
        assert!((reduce(&acc2) - a[..32].iter().map(|x| x * x).sum::<f32>()).abs() < 1e-3);
        let mut acc = [0.0; 8];
        dot_acc::<Portable>(&mut acc, &a[..32], &b[..32]);
        assert!((reduce(&acc) - head).abs() < 1e-3);
        let mut y = b.clone();
        axpy::<Portable>(&mut y, 2.0, &a);
        for i in 0..37 {
            assert_eq!(y[i], b[i] + 2.0 * a[i]);
        }
    }
}
