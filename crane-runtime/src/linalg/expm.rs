//! The matrix exponential by scaling and squaring with a diagonal Pade approximant.
//!
//! Small arguments (`||A||_1 <= 0.3`, the filter's `A Ts`) take the degree-12 Taylor
//! polynomial by Paterson-Stockmeyer (five products, no solve), whose truncation error is
//! below half the unit roundoff there. Larger ones:
//! Higham, "The scaling and squaring method for the matrix exponential revisited", SIAM J.
//! Matrix Anal. Appl. 26 (2005): pick the smallest degree m in {3, 5, 7, 9, 13} whose
//! bound theta_m covers ||A||_1, else scale A by 2^-s so that ||A 2^-s||_1 <= theta_13, form
//! r_m = (V - U)^-1 (V + U) (U odd, V even part of the numerator) and square s times. The
//! backward error is below the unit roundoff. Used for the filter's transition matrix
//! Phi = exp(A Ts), where ||A Ts|| is usually well below 1, so a degree 5-9 approximant with
//! no squaring is the common case. The Pade denominator is solved by LU with partial pivoting
//! (the operations of the shared [`Lu`](super::Lu), in fixed-length loops).

use super::kernels::{abs_max, all_finite, mul, mul_to};
use super::lu::pivot_row;
use core::fmt;
use nalgebra::SMatrix;

/// Why `expm` failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExpmError {
    /// An entry of the argument is NaN or infinite.
    NonFinite,
    /// The Pade denominator was singular (cannot happen for finite input within theta_m).
    SingularDenominator,
}

impl fmt::Display for ExpmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExpmError::NonFinite => f.write_str(
                "the matrix exponential is not defined here: the matrix or the result contains NaN or infinity",
            ),
            ExpmError::SingularDenominator => f.write_str(
                "the matrix exponential failed: the Pade denominator is singular",
            ),
        }
    }
}

impl core::error::Error for ExpmError {}

/// Higham's theta_m for m = 3, 5, 7, 9, 13 (double precision).
const THETA: [(usize, f64); 5] = [
    (3, 1.495_585_217_958_292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504_178_996_162_932e-1),
    (9, 2.097_847_961_257_068e0),
    (13, 5.371_920_351_148_152e0),
];

/// Coefficients c_j of the [m/m] Pade numerator of exp, c_0 = 1 (denominator: (-1)^j c_j).
fn pade_coefficients(m: usize, c: &mut [f64; 14]) {
    c[0] = 1.0;
    for j in 0..m {
        c[j + 1] = c[j] * (m - j) as f64 / (((2 * m - j) * (j + 1)) as f64);
    }
}

fn norm1<const N: usize>(a: &SMatrix<f64, N, N>) -> f64 {
    // On the contiguous columns (nalgebra's column iterators cost several times the sums).
    a.as_slice()
        .chunks_exact(N.max(1))
        .map(|col| col.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Largest `||A||_1` of the Taylor branch: the remainder of the degree-12 Taylor polynomial
/// is below `||A||^13 / 13! e^||A|| <= 3.5e-17`, relative to `||exp(A)|| >= e^-||A||` below
/// `5e-17`, under half the unit roundoff (the same bound as Higham's Pade degrees).
const TAYLOR_NORM: f64 = 0.3;

/// `1 / k!` for `k <= 12`, by the recurrence `c_k = c_(k-1) / k` (at compile time: the same
/// divisions, the same bits as at run time).
const TAYLOR: [f64; 13] = {
    let mut c = [1.0f64; 13];
    let mut k = 1;
    while k < 13 {
        c[k] = c[k - 1] / k as f64;
        k += 1;
    }
    c
};

/// `1 / (k + 1)!` for `k < 16`, as [`TAYLOR`].
const PHI1: [f64; 16] = {
    let mut d = [1.0f64; 16];
    let mut k = 1;
    while k < 16 {
        d[k] = d[k - 1] / (k + 1) as f64;
        k += 1;
    }
    d
};

/// `sum_{k <= 12} a^k / k!` by Paterson-Stockmeyer: `A^2, A^3, A^4` and two Horner steps in
/// `A^4`, five products instead of the Pade branch's three products and a solve with `N`
/// right-hand sides.
fn taylor12<const N: usize>(a: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let mut t = Taylor12::zeros();
    taylor12_with_powers(a, &mut t);
    t.exp
}

/// The degree-12 Taylor polynomial of [`taylor12`] and the powers it formed.
#[derive(Clone)]
struct Taylor12<const N: usize> {
    exp: SMatrix<f64, N, N>,
    a2: SMatrix<f64, N, N>,
    a3: SMatrix<f64, N, N>,
    a4: SMatrix<f64, N, N>,
}

impl<const N: usize> Taylor12<N> {
    fn zeros() -> Self {
        let z = SMatrix::<f64, N, N>::zeros();
        Self {
            exp: z,
            a2: z,
            a3: z,
            a4: z,
        }
    }
}

/// `B_i = c_4i I + c_4i+1 A + c_4i+2 A^2 + c_4i+3 A^3` of [`taylor12_with_powers`].
#[inline(always)]
fn taylor_block<const N: usize>(
    i: usize,
    a: &SMatrix<f64, N, N>,
    a2: &SMatrix<f64, N, N>,
    a3: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    let c = &TAYLOR;
    let mut b = SMatrix::<f64, N, N>::zeros();
    let terms = b.as_mut_slice().iter_mut().zip(a.as_slice());
    for ((o, x1), (x2, x3)) in terms.zip(a2.as_slice().iter().zip(a3.as_slice())) {
        *o = c[4 * i + 1] * x1 + c[4 * i + 2] * x2 + c[4 * i + 3] * x3;
    }
    for d in 0..N {
        b[(d, d)] += c[4 * i];
    }
    b
}

/// `m += b` entry by entry.
#[inline(always)]
fn add_assign<const N: usize>(m: &mut SMatrix<f64, N, N>, b: &SMatrix<f64, N, N>) {
    for (o, v) in m.as_mut_slice().iter_mut().zip(b.as_slice()) {
        *o += v;
    }
}

/// [`taylor12`] into `out`, keeping `A^2, A^3, A^4` there.
fn taylor12_with_powers<const N: usize>(a: &SMatrix<f64, N, N>, out: &mut Taylor12<N>) {
    #[cfg(target_arch = "x86_64")]
    if super::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present.
        return unsafe { taylor12_with_powers_avx2(a, out) };
    }
    taylor12_steps(a, out)
}

/// [`taylor12_steps`] compiled for AVX2: its entrywise loops run 4 wide. Rust never fuses a
/// multiplication and an addition, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn taylor12_with_powers_avx2<const N: usize>(a: &SMatrix<f64, N, N>, out: &mut Taylor12<N>) {
    taylor12_steps(a, out)
}

/// The body of [`taylor12_with_powers`].
#[inline(always)]
fn taylor12_steps<const N: usize>(a: &SMatrix<f64, N, N>, out: &mut Taylor12<N>) {
    let Taylor12 { exp, a2, a3, a4 } = out;
    mul_to(a, a, a2);
    mul_to(a2, a, a3);
    mul_to(a2, a2, a4);
    // B_2 also + c_12 A^4.
    let mut b2 = taylor_block(2, a, a2, a3);
    for (o, x4) in b2.as_mut_slice().iter_mut().zip(a4.as_slice()) {
        *o += TAYLOR[12] * x4;
    }
    let mut t = mul(a4, &b2);
    add_assign(&mut t, &taylor_block(1, a, a2, a3));
    mul_to(a4, &t, exp);
    add_assign(exp, &taylor_block(0, a, a2, a3));
}

/// `exp(A)` and `phi_1(A) B` of [`expm_and_phi1_times`], written in place by it (with the
/// powers of `A` it formed on the way): the caller's storage, kept between calls, so nothing
/// is zeroed or copied out per call.
#[derive(Clone)]
pub(crate) struct ExpAndPhi1<const N: usize, const M: usize> {
    /// `exp(A)` and `A^2, A^3, A^4`.
    powers: Taylor12<N>,
    /// `phi_1(A) B = sum_k A^k B / (k+1)!`.
    pub(crate) phi1_b: SMatrix<f64, N, M>,
}

impl<const N: usize, const M: usize> ExpAndPhi1<N, M> {
    /// Zeroed storage.
    pub(crate) fn zeros() -> Self {
        Self {
            powers: Taylor12::zeros(),
            phi1_b: SMatrix::zeros(),
        }
    }

    /// `exp(A)`.
    pub(crate) fn exp(&self) -> &SMatrix<f64, N, N> {
        &self.powers.exp
    }
}

impl<const N: usize, const M: usize> core::fmt::Debug for ExpAndPhi1<N, M> {
    /// Scratch space: its contents are the last call's intermediate values.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ExpAndPhi1").finish_non_exhaustive()
    }
}

/// `exp(a)` and `phi_1(a) b = sum_k a^k b / (k+1)!` together into `out` (the zero-order-hold
/// input integral over a period is `T phi_1(A T) B`), if `||a||_1 <= 0.3`, the Taylor branch
/// of [`expm`]; `Ok(false)` (and `out` unspecified) otherwise. Every entry of `out` is written
/// before it is read, so what an earlier call left there does not matter. The series on `b`
/// reuses the exponential's `A^2, A^3, A^4`: `P_m = a^m b` for `m < 4`, then Horner in `a^4`
/// on the `N x M` blocks
/// `C_j = sum_m P_m / (4j + m + 1)!`, to degree 15 (remainder below `||a||^16 / 17!`, `1e-22`
/// at this norm): six `N x N` by `N x M` products instead of a Horner step per term.
pub(crate) fn expm_and_phi1_times<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    out: &mut ExpAndPhi1<N, M>,
) -> Result<bool, ExpmError> {
    #[cfg(target_arch = "x86_64")]
    if super::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present.
        return unsafe { expm_and_phi1_times_avx2(a, b, out) };
    }
    expm_and_phi1_steps(a, b, out)
}

/// [`expm_and_phi1_steps`] compiled for AVX2 (entrywise loops 4 wide, the same bits: Rust
/// never fuses a multiplication and an addition).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn expm_and_phi1_times_avx2<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    out: &mut ExpAndPhi1<N, M>,
) -> Result<bool, ExpmError> {
    expm_and_phi1_steps(a, b, out)
}

/// The body of [`expm_and_phi1_times`].
#[inline(always)]
fn expm_and_phi1_steps<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    out: &mut ExpAndPhi1<N, M>,
) -> Result<bool, ExpmError> {
    if !(all_finite(a.as_slice()) && all_finite(b.as_slice())) {
        return Err(ExpmError::NonFinite);
    }
    if !(norm1(a) <= TAYLOR_NORM) {
        return Ok(false);
    }
    taylor12_with_powers(a, &mut out.powers);
    let Taylor12 { exp, a2, a3, a4 } = &out.powers;
    let d = &PHI1;
    let p = [*b, mul(a, b), mul(a2, b), mul(a3, b)];
    let mut g = phi1_block(d, &p, 3);
    for j in (0..3).rev() {
        let mut next = mul(a4, &g);
        for (o, v) in next
            .as_mut_slice()
            .iter_mut()
            .zip(phi1_block(d, &p, j).as_slice())
        {
            *o += v;
        }
        g = next;
    }
    if all_finite(exp.as_slice()) && all_finite(g.as_slice()) {
        out.phi1_b = g;
        Ok(true)
    } else {
        Err(ExpmError::NonFinite)
    }
}

/// `C_j = sum_m P_m / (4j + m + 1)!` of [`expm_and_phi1_times`] (`d` the reciprocals, `p` the
/// `P_m = a^m b`). A function, not a closure, so that it is inlined into the AVX2 copy.
#[inline(always)]
fn phi1_block<const N: usize, const M: usize>(
    d: &[f64; 16],
    p: &[SMatrix<f64, N, M>; 4],
    j: usize,
) -> SMatrix<f64, N, M> {
    let mut c = SMatrix::<f64, N, M>::zeros();
    for (m, pm) in p.iter().enumerate() {
        let dk = d[4 * j + m];
        for (o, v) in c.as_mut_slice().iter_mut().zip(pm.as_slice()) {
            *o += dk * v;
        }
    }
    c
}

/// `exp(a)`, allocation-free.
pub fn expm<const N: usize>(a: &SMatrix<f64, N, N>) -> Result<SMatrix<f64, N, N>, ExpmError> {
    if !all_finite(a.as_slice()) {
        return Err(ExpmError::NonFinite);
    }
    let norm = norm1(a);
    if norm <= TAYLOR_NORM {
        let r = taylor12(a);
        return if all_finite(r.as_slice()) {
            Ok(r)
        } else {
            Err(ExpmError::NonFinite)
        };
    }
    let (m, s) = match THETA.iter().find(|(_, th)| norm <= *th) {
        Some((m, _)) => (*m, 0i32),
        None => (13, ceil_log2(norm / THETA[4].1)),
    };
    let scaled = a * crane_math::powi(2.0, -s);
    let mut c = [0.0; 14];
    pade_coefficients(m, &mut c);
    // Even powers A^0, A^2, ..., A^(m-1) (m odd); U = A * sum c_{2k+1} A^{2k}, V = sum c_{2k} A^{2k}.
    // Each sum adds `power * c_j` entrywise, in the order of the powers.
    let a2 = mul(&scaled, &scaled);
    let mut power = SMatrix::<f64, N, N>::identity();
    let mut u_inner = SMatrix::<f64, N, N>::zeros();
    let mut v = SMatrix::<f64, N, N>::zeros();
    let mut next = SMatrix::<f64, N, N>::zeros();
    let mut k = 0;
    while 2 * k < m {
        let (ce, co) = (c[2 * k], c[2 * k + 1]);
        let terms = v.as_mut_slice().iter_mut().zip(u_inner.as_mut_slice());
        for ((ve, ue), pw) in terms.zip(power.as_slice()) {
            *ve += pw * ce;
            *ue += pw * co;
        }
        k += 1;
        if 2 * k < m {
            mul_to(&power, &a2, &mut next);
            power = next;
        }
    }
    let u = mul(&scaled, &u_inner);
    let mut den = v;
    let mut r = v;
    for ((d, n), uv) in den
        .as_mut_slice()
        .iter_mut()
        .zip(r.as_mut_slice())
        .zip(u.as_slice())
    {
        *d -= uv;
        *n += uv;
    }
    solve_pade(den, &mut r)?;
    for _ in 0..s {
        mul_to(&r, &r, &mut next);
        r = next;
    }
    if all_finite(r.as_slice()) {
        Ok(r)
    } else {
        Err(ExpmError::NonFinite)
    }
}

/// Overwrites `b` with `den^-1 b`: LU with partial pivoting, the operations of [`Lu`]'s
/// (`Lu::new(den, 0.0)`, then `solve_in_place`) in the same order, for finite `den` and `b`.
///
/// The updates run over whole columns of constant length `N`, with the multipliers of the
/// rows a step leaves alone set to zero (`x - 0 * y = x` for finite `y`): fixed-length loops
/// that vectorize, instead of the triangular ones of the generic kernel, whose short
/// variable-length loops cost several times the arithmetic at these sizes.
///
/// [`Lu`]: super::Lu
fn solve_pade<const N: usize>(
    mut a: SMatrix<f64, N, N>,
    b: &mut SMatrix<f64, N, N>,
) -> Result<(), ExpmError> {
    let scale = abs_max(&a);
    if !scale.is_finite() || scale == 0.0 {
        return Err(ExpmError::SingularDenominator);
    }
    let mut perm = [0usize; N];
    for k in 0..N {
        let p = pivot_row(&a.as_slice()[k * N..(k + 1) * N], k, 0.0)
            .ok_or(ExpmError::SingularDenominator)?;
        perm[k] = p;
        if p != k {
            a.swap_rows(k, p);
        }
        let inv = 1.0 / a[(k, k)];
        let mut l = [0.0f64; N];
        for i in k + 1..N {
            a[(i, k)] *= inv;
            l[i] = a[(i, k)];
        }
        for j in k + 1..N {
            let ukj = a[(k, j)];
            let col = &mut a.as_mut_slice()[j * N..(j + 1) * N];
            for i in 0..N {
                col[i] -= l[i] * ukj;
            }
        }
    }
    for k in 0..N {
        if perm[k] != k {
            b.swap_rows(k, perm[k]);
        }
    }
    for k in 0..N {
        let mut l = [0.0f64; N];
        for i in k + 1..N {
            l[i] = a[(i, k)];
        }
        for col in b.as_mut_slice().chunks_exact_mut(N) {
            let bk = col[k];
            for i in 0..N {
                col[i] -= l[i] * bk;
            }
        }
    }
    for k in (0..N).rev() {
        let inv = 1.0 / a[(k, k)];
        let mut u = [0.0f64; N];
        for i in 0..k {
            u[i] = a[(i, k)];
        }
        for col in b.as_mut_slice().chunks_exact_mut(N) {
            let bk = col[k] * inv;
            col[k] = bk;
            for i in 0..N {
                col[i] -= u[i] * bk;
            }
        }
    }
    Ok(())
}

/// `max(0, ceil(log2 r))` without `f64::ceil` (not in `core`).
fn ceil_log2(r: f64) -> i32 {
    let l = crane_math::log2(r);
    if !(l > 0.0) {
        return 0;
    }
    // `as` truncates (towards zero, saturating), which is the floor for l > 0.
    let s = l as i32;
    if (s as f64) < l {
        s.saturating_add(1)
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    fn taylor<const N: usize>(a: &SMatrix<f64, N, N>, terms: usize) -> SMatrix<f64, N, N> {
        let mut sum = SMatrix::<f64, N, N>::identity();
        let mut term = SMatrix::<f64, N, N>::identity();
        for k in 1..terms {
            term = term * a / k as f64;
            sum += term;
        }
        sum
    }

    #[test]
    fn pade_solve_gives_the_shared_lus_bits() {
        let mut seed = 3u64;
        for _ in 0..50 {
            let den = SMatrix::<f64, 8, 8>::from_fn(|_, _| crate::linalg::test_uniform(&mut seed));
            let b = SMatrix::<f64, 8, 8>::from_fn(|_, _| crate::linalg::test_uniform(&mut seed));
            let mut x = b;
            solve_pade(den, &mut x).unwrap();
            let mut y = b;
            crate::linalg::Lu::new(&den, 0.0)
                .unwrap()
                .solve_in_place(&mut y);
            assert_eq!(x, y);
        }
    }

    #[test]
    fn pade_coefficients_match_higham_table() {
        let mut c = [0.0; 14];
        pade_coefficients(13, &mut c);
        let b13 = 64764752532480000.0;
        assert!((c[1] * b13 - 32382376266240000.0).abs() < 1.0);
        assert!((c[12] * b13 - 182.0).abs() < 1e-9);
        assert!((c[13] * b13 - 1.0).abs() < 1e-12);
        pade_coefficients(5, &mut c);
        assert!((c[2] * 30240.0 - 3360.0).abs() < 1e-9);
    }

    #[test]
    fn rotation_generator_gives_rotation() {
        for &w in &[0.01, 0.3, 2.0, 7.0, 40.0] {
            let a = Matrix2::new(0.0, w, -w, 0.0);
            let e = expm(&a).unwrap();
            let r = Matrix2::new(w.cos(), w.sin(), -w.sin(), w.cos());
            assert!(
                (e - r).norm() < 1e-13 * (1.0 + w),
                "w={w}: {}",
                (e - r).norm()
            );
        }
    }

    #[test]
    fn matches_long_taylor_series_for_every_degree() {
        // Norms spanning the Taylor branch (0.01, 0.2), every Pade degree and the squaring
        // branch.
        let base = SMatrix::<f64, 4, 4>::from_fn(|i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 2.0 + 0.1 * i as f64
        });
        let bn = norm1(&base);
        for &target in &[0.01, 0.2, 0.9, 2.0, 5.0, 12.0] {
            let a = base * (target / bn);
            let e = expm(&a).unwrap();
            // Taylor on a/2^4 then squaring is accurate for these norms.
            let mut t = taylor(&(a / 16.0), 40);
            for _ in 0..4 {
                t = t * t;
            }
            let rel = (e - t).norm() / t.norm();
            assert!(rel < 1e-13, "norm {target}: rel {rel}");
        }
    }

    #[test]
    fn exp_of_a_times_exp_of_minus_a_is_identity() {
        let a = SMatrix::<f64, 8, 8>::from_fn(|i, j| ((i + 2 * j) as f64 * 0.37).sin());
        let e = expm(&a).unwrap();
        let f = expm(&(-a)).unwrap();
        let id = SMatrix::<f64, 8, 8>::identity();
        assert!((e * f - id).norm() < 1e-11);
    }

    #[test]
    fn ceil_log2_matches_the_float_ceiling() {
        for r in [0.3, 1.0, 1.5, 2.0, 2.000001, 7.9, 8.0, 1e6, 3.3e12] {
            assert_eq!(ceil_log2(r), r.log2().ceil().max(0.0) as i32, "{r}");
        }
    }

    #[test]
    fn exponential_and_input_integral_share_their_powers() {
        let mut seed = 37u64;
        // One storage for every call, as the filter keeps it: each call overwrites the last.
        let mut both = ExpAndPhi1::zeros();
        for _ in 0..50 {
            let g = SMatrix::<f64, 8, 8>::from_fn(|_, _| crate::linalg::test_uniform(&mut seed));
            let a = g * (0.29 / norm1(&g));
            let b = SMatrix::<f64, 8, 2>::from_fn(|_, _| crate::linalg::test_uniform(&mut seed));
            assert!(
                expm_and_phi1_times(&a, &b, &mut both).unwrap(),
                "the Taylor branch"
            );
            // The exponential is the one `expm` gives, to the bit.
            assert_eq!(*both.exp(), expm(&a).unwrap());
            // phi_1(A) B = int_0^1 exp(A s) ds B, against the series of `expm_integral_times`.
            let reference = crate::linalg::expm_integral_times(&a, &b, 1.0).unwrap();
            assert!((both.phi1_b - reference).norm() <= 1e-15 * reference.norm());
        }
        let big = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0);
        let mut small = ExpAndPhi1::zeros();
        assert!(!expm_and_phi1_times(&big, &SMatrix::<f64, 2, 1>::zeros(), &mut small).unwrap());
        let nan = SMatrix::<f64, 2, 1>::new(f64::NAN, 0.0);
        assert!(expm_and_phi1_times(&(big * 0.1), &nan, &mut small).is_err());
    }

    #[test]
    fn nan_is_a_typed_error() {
        let mut a = Matrix2::<f64>::zeros();
        a[(0, 1)] = f64::NAN;
        assert_eq!(expm(&a), Err(ExpmError::NonFinite));
    }
}
