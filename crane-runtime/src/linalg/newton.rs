//! Riccati residual and the Newton / chord correction step.
//!
//! For `F(P) = A'P + PA + Q - PSP`, `F(P + X) = F(P) + Ac'X + X Ac - XSX` with
//! `Ac = A - SP`, so the Newton correction solves the Lyapunov equation
//! `Ac'X + X Ac = -F(P)` (Kleinman's iteration). The chord variant keeps the Schur form of an
//! earlier `Ac0` (the previous solve's closed loop) and converges linearly at a rate of about
//! `||Ac - Ac0|| / sep(Ac0', -Ac0)`, which is tiny between consecutive linearizations and
//! saves the Schur decomposition per step.

#[cfg(feature = "alloc")]
use super::kernels::mul_into;
#[cfg(feature = "alloc")]
use super::kernels::norms_squared3;
use super::kernels::{mul, norm, tr_mul};
use super::lyapunov::{solve_lyapunov_schur, SingularLyapunov};
#[cfg(feature = "alloc")]
use core::mem::MaybeUninit;
use nalgebra::SMatrix;

/// `F(P) = A'P + PA + Q - PSP` and the relative residual
/// `||F(P)|| / (||A'P|| + ||PA|| + ||Q|| + ||PSP||)` (Frobenius).
pub fn care_residual<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
    out: &mut SMatrix<f64, N, N>,
) -> f64 {
    let sp = mul(s, p);
    let ap = tr_mul(a, p);
    let psp = mul(p, &sp);
    // out = ap + ap' + q - psp, entry by entry on the contiguous storage.
    let apt = ap.transpose();
    let terms = ap.as_slice().iter().zip(apt.as_slice()).zip(q.as_slice());
    for ((o, ((x, xt), qv)), y) in out.as_mut_slice().iter_mut().zip(terms).zip(psp.as_slice()) {
        *o = x + xt + qv - y;
    }
    let den = 2.0 * norm(&ap) + norm(q) + norm(&psp);
    let num = norm(out);
    if den > 0.0 {
        num / den
    } else if num == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// [`care_residual`] given `sp = S P` (which also gives the closed loop `A - SP` of `P`) and
/// `q_norm = ||Q||_F`, for
/// an exactly symmetric `P` (the warm chord iterates): `A'P` is formed as `(PA)'`, and `F(P)`
/// from its lower triangle, mirrored.
#[cfg(feature = "alloc")]
pub(crate) fn care_residual_with_sp<const N: usize>(
    a: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
    sp: &SMatrix<f64, N, N>,
    q_norm: f64,
    out: &mut SMatrix<f64, N, N>,
) -> f64 {
    let (mut pa, mut psp) = (MaybeUninit::uninit(), MaybeUninit::uninit());
    let pa = mul_into(p, a, &mut pa);
    let psp = mul_into(p, sp, &mut psp);
    #[cfg(target_arch = "x86_64")]
    if N.is_multiple_of(4) && super::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present; all four matrices are `N x N`.
        unsafe {
            super::kernels::x86::care_residual_assemble::<N>(
                pa.as_slice(),
                q.as_slice(),
                psp.as_slice(),
                out.as_mut_slice(),
            )
        };
        // SAFETY: as above; `N^2` is a multiple of 4.
        let (ap2, psp2, num2) = unsafe {
            super::kernels::x86::norms_squared3::<N>(pa.as_slice(), psp.as_slice(), out.as_slice())
        };
        return relative_from_norms(ap2, psp2, num2, q_norm);
    }
    assemble_residual(pa, q, psp, out);
    relative_residual(pa, psp, out, q_norm)
}

/// `F` from `PA` and `PSP`: its lower triangle `(A'P)_ij + (A'P)_ji + Q_ij - (PSP)_ij` with
/// `A'P = (PA)'`, mirrored.
#[cfg(feature = "alloc")]
#[inline(always)]
fn assemble_residual<const N: usize>(
    pa: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    psp: &SMatrix<f64, N, N>,
    out: &mut SMatrix<f64, N, N>,
) {
    for j in 0..N {
        for i in j..N {
            let v = pa[(j, i)] + pa[(i, j)] + q[(i, j)] - psp[(i, j)];
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
}

/// `||F|| / (2 ||PA|| + ||Q|| + ||PSP||)` of [`care_residual_with_sp`].
#[cfg(feature = "alloc")]
#[inline(always)]
fn relative_residual<const N: usize>(
    pa: &SMatrix<f64, N, N>,
    psp: &SMatrix<f64, N, N>,
    out: &SMatrix<f64, N, N>,
    q_norm: f64,
) -> f64 {
    let (ap2, psp2, num2) = norms_squared3(pa, psp, out);
    relative_from_norms(ap2, psp2, num2, q_norm)
}

/// The relative residual from the squared norms of `PA`, `PSP` and `F`.
#[cfg(feature = "alloc")]
#[inline(always)]
fn relative_from_norms(ap2: f64, psp2: f64, num2: f64, q_norm: f64) -> f64 {
    let den = 2.0 * crane_math::sqrt(ap2) + q_norm + crane_math::sqrt(psp2);
    let num = crane_math::sqrt(num2);
    if den > 0.0 {
        num / den
    } else if num == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// One Newton (fresh `z, t`) or chord (stale `z, t`) step: `P += X` with
/// `Ac0'X + X Ac0 = -residual`, where `Ac0 = z t z'`. Returns `||X||_F`.
pub fn correction_step<const N: usize>(
    z: &SMatrix<f64, N, N>,
    t: &SMatrix<f64, N, N>,
    residual: &SMatrix<f64, N, N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<f64, SingularLyapunov> {
    let mut x = -residual;
    solve_lyapunov_schur(z, t, &mut x)?;
    for j in 0..N {
        for i in 0..N {
            p[(i, j)] += 0.5 * (x[(i, j)] + x[(j, i)]);
        }
    }
    Ok(x.norm())
}

#[cfg(all(test, feature = "alloc", target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::linalg::test_uniform as uniform;

    fn assembled_both_ways<const N: usize>(seed: &mut u64) {
        // Nothing symmetric: every entry read from the lower triangle must be the right one.
        let pa = SMatrix::<f64, N, N>::from_fn(|_, _| uniform(seed));
        let q = SMatrix::<f64, N, N>::from_fn(|_, _| uniform(seed));
        let psp = SMatrix::<f64, N, N>::from_fn(|_, _| uniform(seed));
        let mut portable = SMatrix::<f64, N, N>::zeros();
        assemble_residual(&pa, &q, &psp, &mut portable);
        let mut fused = SMatrix::<f64, N, N>::from_element(f64::NAN);
        // SAFETY: checked just before; the matrices are `N x N`.
        unsafe {
            super::super::kernels::x86::care_residual_assemble::<N>(
                pa.as_slice(),
                q.as_slice(),
                psp.as_slice(),
                fused.as_mut_slice(),
            )
        };
        crate::linalg::assert_same_bits(portable.as_slice(), fused.as_slice());
        assert_eq!(fused, fused.transpose());
        let portable_norms = super::super::kernels::norms_squared3(&pa, &psp, &portable);
        // SAFETY: as above; `N^2` is a multiple of 4.
        let fused_norms = unsafe {
            super::super::kernels::x86::norms_squared3::<N>(
                pa.as_slice(),
                psp.as_slice(),
                fused.as_slice(),
            )
        };
        assert_eq!(portable_norms, fused_norms);
    }

    #[test]
    fn the_vector_residual_assembly_gives_the_portable_bits() {
        if !super::super::kernels::simd_in_use() {
            return;
        }
        let mut seed = 23u64;
        for _ in 0..10 {
            assembled_both_ways::<4>(&mut seed);
            assembled_both_ways::<8>(&mut seed);
            assembled_both_ways::<12>(&mut seed);
        }
    }
}
