//! Type aliases and scalar helpers.
//!
//! Every transcendental function goes through [`libm`](https://docs.rs/libm), a pure-Rust port of
//! musl's libm, so a run is bit-for-bit identical on every platform and with
//! or without the `std` feature.

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector3};

/// A pair of wheel quantities `[right, left]ᵀ` (speeds in rad/s or torques in N m).
pub type Wheels = Vector2<f64>;
/// A pose `p = [x, y, φ]ᵀ` (m, m, rad).
pub type Pose = Vector3<f64>;
/// The MLP input `x = [ν_r, ν_l, 1]ᵀ` (Definition III.1).
pub type NetInput = Vector3<f64>;
/// A 2 × 2 matrix (`M̄`, `G`, `Ĝ`, gains).
pub type Mat2 = Matrix2<f64>;
/// A 2-vector.
pub type Vec2 = Vector2<f64>;
/// The parameter vector `z` of length `N`.
pub type ParamVec<const N: usize> = SVector<f64, N>;
/// The parameter covariance `P` (`N × N`).
pub type ParamCov<const N: usize> = SMatrix<f64, N, N>;
/// A `2 × N` Jacobian with respect to `z`.
pub type Jacobian<const N: usize> = SMatrix<f64, 2, N>;

/// π.
pub const PI: f64 = core::f64::consts::PI;

/// Wraps an angle to `(−π, π]`.
///
/// Non-finite input is returned unchanged (NaN stays NaN), so callers can
/// detect it.
#[must_use]
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    if a > -PI && a <= PI {
        return a;
    }
    let two_pi = 2.0 * PI;
    let mut w = a - two_pi * libm::floor((a + PI) / two_pi);
    // w is now in [−π, π) up to rounding; move the closed end to +π.
    if w <= -PI {
        w += two_pi;
    }
    if w > PI {
        w -= two_pi;
    }
    w
}

/// The logistic sigmoid `1 / (1 + e^{−u})` of Definition III.2, with the
/// exponential of [`crate::vexp`] (the one `exp` of every network
/// evaluation: the MLP, the EKF, the UKF's sigma points).
#[inline]
#[must_use]
pub fn sigmoid(u: f64) -> f64 {
    1.0 / (1.0 + crate::vexp::exp(-u))
}

/// `sin` from libm.
#[inline]
#[must_use]
pub fn sin(a: f64) -> f64 {
    libm::sin(a)
}

/// `cos` from libm.
#[inline]
#[must_use]
pub fn cos(a: f64) -> f64 {
    libm::cos(a)
}

/// `atan2` from libm.
#[inline]
#[must_use]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// The correctly rounded square root (IEEE 754 requires `sqrt` to be
/// correctly rounded, so this is the same value on every platform, with or
/// without `std`, and equal to `libm::sqrt` for every input: tested).
///
/// With the `std` feature this is `f64::sqrt`, which the compiler emits in
/// the instruction set of the build (`sqrtsd`, or `vsqrtsd` in a
/// `-C target-cpu=native` build); without it, `libm::sqrt`. `libm::sqrt` on
/// x86-64 is an inline legacy-SSE `sqrtsd` that the compiler cannot
/// re-encode: in an AVX build every call pays an SSE/AVX transition, which
/// made the UKF's Cholesky factorisation 4–5× slower in a
/// `target-cpu=native` build (measured, issue 19; `docs/perf/roofline.md`).
#[inline]
#[must_use]
pub fn sqrt(a: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        a.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(a)
    }
}

/// Whether every entry of a matrix or vector is finite.
///
/// Over the contiguous storage as a slice (nalgebra's matrix iterator tests
/// for the end of a column at every entry: 700 instructions a step for the
/// EKF's gain alone).
#[must_use]
#[inline]
pub fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.as_slice().iter().all(|v| v.is_finite())
}

/// Solves the symmetric 2 × 2 system `H τ = b` for the exact minimiser of
/// `τᵀ H τ − 2 bᵀ τ`.
///
/// When `H` is positive definite this is `H⁻¹ b`. When it is singular or
/// numerically so (its smaller eigenvalue below `1e-12 ·` the larger), the
/// quadratic has a line or plane of minimisers and the one of minimum norm is
/// returned, `H⁺ b`, with the pseudo-inverse built from the eigenvalues above
/// that threshold. Returns `None` for non-finite input. The second value
/// tells whether the pseudo-inverse branch was taken.
#[must_use]
pub fn solve_sym2(h: &Mat2, b: &Vec2) -> Option<(Vec2, bool)> {
    if !all_finite(h) || !all_finite(b) {
        return None;
    }
    // Symmetrise (H is symmetric in exact arithmetic).
    let a = h[(0, 0)];
    let d = h[(1, 1)];
    let c = 0.5 * (h[(0, 1)] + h[(1, 0)]);
    let half_tr = 0.5 * (a + d);
    let disc = libm::hypot(0.5 * (a - d), c);
    let l1 = half_tr + disc; // larger eigenvalue
    let l2 = half_tr - disc; // smaller eigenvalue
    let scale = l1.abs().max(l2.abs());
    if scale == 0.0 {
        return Some((Vec2::zeros(), true));
    }
    let det = a * d - c * c;
    if l2 > 1e-12 * scale && l1 > 0.0 {
        let x = Vec2::new((d * b[0] - c * b[1]) / det, (a * b[1] - c * b[0]) / det);
        if all_finite(&x) {
            return Some((x, false));
        }
    }
    // Pseudo-inverse through the eigen-decomposition of the symmetric H.
    let mut x = Vec2::zeros();
    for lambda in [l1, l2] {
        if lambda > 1e-12 * scale {
            // Eigenvector of [[a, c], [c, d]] for eigenvalue `lambda`.
            let (vx, vy) = if (a - lambda).abs() + c.abs() > (d - lambda).abs() + c.abs() {
                (c, lambda - a)
            } else {
                (lambda - d, c)
            };
            let n = libm::hypot(vx, vy);
            let v = if n > 0.0 {
                Vec2::new(vx / n, vy / n)
            } else {
                Vec2::new(1.0, 0.0)
            };
            x += v * (v.dot(b) / lambda);
        }
    }
    Some((x, true))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sqrt` is `libm::sqrt` bit for bit: special values, subnormals, and
    /// 10⁶ arbitrary bit patterns (every exponent and sign).
    #[test]
    fn sqrt_is_libm_sqrt_bit_for_bit() {
        let special = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 3.0,
            f64::from_bits(1),
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            2.0,
            1e-300,
        ];
        let mut s = 0x9e37_79b9_7f4a_7c15_u64;
        let patterns = (0..1_000_000).map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            f64::from_bits(s)
        });
        for x in special.into_iter().chain(patterns) {
            let (a, b) = (sqrt(x), libm::sqrt(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "sqrt({x:e}): {a:e} vs {b:e}"
            );
        }
        assert!(sqrt(f64::NAN).is_nan());
    }
    use proptest::prelude::*;

    #[test]
    fn wrap_edges() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(2.0 * PI + 0.1) - 0.1).abs() < 1e-12);
        assert!((wrap_angle(-2.0 * PI - 0.1) + 0.1).abs() < 1e-12);
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    proptest! {
        #[test]
        fn wrap_range_and_congruence(a in -1e4f64..1e4) {
            let w = wrap_angle(a);
            prop_assert!(w > -PI && w <= PI);
            let k = (a - w) / (2.0 * PI);
            prop_assert!((k - libm::round(k)).abs() < 1e-9);
        }

        #[test]
        fn solve_sym2_is_minimiser(a in 0.01f64..10.0, d in 0.01f64..10.0, s in -0.99f64..0.99,
                                   b0 in -5.0f64..5.0, b1 in -5.0f64..5.0) {
            let c = s * sqrt(a * d);
            let h = Mat2::new(a, c, c, d);
            let b = Vec2::new(b0, b1);
            let (x, _) = solve_sym2(&h, &b).unwrap();
            let r = h * x - b;
            prop_assert!(r.norm() < 1e-9 * (1.0 + b.norm()) * (1.0 + h.norm()) / (1.0 - s * s));
        }
    }

    #[test]
    fn solve_sym2_singular_min_norm() {
        // H = v vᵀ with v = [1, 1]: minimisers of τᵀHτ − 2bᵀτ satisfy H τ = b's
        // projection; min-norm solution is v (vᵀb) / |v|⁴.
        let h = Mat2::new(1.0, 1.0, 1.0, 1.0);
        let b = Vec2::new(2.0, 0.0);
        let (x, pinv) = solve_sym2(&h, &b).unwrap();
        assert!(pinv);
        assert!((x - Vec2::new(0.5, 0.5)).norm() < 1e-12);
        let (z, _) = solve_sym2(&Mat2::zeros(), &b).unwrap();
        assert_eq!(z, Vec2::zeros());
        assert!(solve_sym2(&Mat2::identity(), &Vec2::new(f64::NAN, 0.0)).is_none());
    }
}

/// The lower Cholesky factor `L` of a symmetric positive-definite `A`
/// (`A = L Lᵀ`), written into `l` (its strict upper triangle is zeroed).
///
/// Reads only the lower triangle of `a`; about `N³/6` multiply-adds, no
/// allocation. Returns `false` (and leaves `l` unspecified) if a pivot is not
/// strictly positive and finite, i.e. `A` is not numerically positive
/// definite.
///
/// Left-looking and blocked over rows: column `k` is formed as
/// `l_ik = (a_ik − l_i0 l_k0 − l_i1 l_k1 − … − l_i,k−1 l_k,k−1) / l_kk` with
/// the subtractions in that order for every entry, on blocks of up to 8 rows
/// held in registers while the earlier columns stream past (the columns are
/// contiguous in nalgebra's column-major storage). Every entry sees exactly
/// the operations, in the same order, of the textbook right-looking
/// algorithm (subtract `l_ij l_kj` for `j = 0, 1, …`, skipping `l_kj = 0`,
/// then scale by `1 / l_kk`), so the factor is bit-identical to it (tested
/// against that algorithm); only the memory traffic differs. The skip is
/// not taken here (a branch per term cost 12 % of the factorisation):
/// subtracting the product `l_ij · 0 = ±0` of finite entries leaves a sum
/// unchanged, so only the sign of an exact zero could differ (a `−0` sum
/// less a `−0` product is `+0`), and a zero entry of the factor enters
/// every later sum as a zero either way (the test includes exact zeros).
#[inline(always)]
pub fn cholesky_lower<const N: usize>(a: &SMatrix<f64, N, N>, l: &mut SMatrix<f64, N, N>) -> bool {
    // Copy `A` in one pass and zero the strict upper triangle (column-major:
    // element (i, j) at j * N + i); only the lower triangle is read below.
    l.copy_from(a);
    let s = l.as_mut_slice();
    for j in 1..N {
        s[j * N..j * N + j].fill(0.0);
    }
    let mut row_k = [0.0; N];
    for k in 0..N {
        let (done, rest) = s.split_at_mut(k * N);
        let col_k = &mut rest[..N];
        // Row k of the finished columns, l_kj for j < k.
        for (j, r) in row_k.iter_mut().enumerate().take(k) {
            *r = done[j * N + k];
        }
        let row = &row_k[..k];
        let mut i = k;
        // Rows i.. in blocks of 16 (as many as fit), then one each of 8, 4,
        // 2 and 1 row where they fit: every row once, in order.
        macro_rules! block {
            ($b:literal) => {
                if i + $b <= N {
                    subtract_block::<$b, N>(done, row, col_k, i);
                    i += $b;
                }
            };
        }
        while i + 16 <= N {
            block!(16);
        }
        block!(8);
        block!(4);
        block!(2);
        if i < N {
            subtract_block::<1, N>(done, row, col_k, i);
        }
        let pivot = col_k[k];
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        let d = sqrt(pivot);
        col_k[k] = d;
        let inv = 1.0 / d;
        for v in &mut col_k[k + 1..] {
            *v *= inv;
        }
    }
    true
}

/// `col_k[i..i + B] −= Σ_j done[j][i..i + B] · row[j]`, one `j` after the
/// other, with the `B` entries in registers; only the block is stored back.
#[inline(always)]
fn subtract_block<const B: usize, const N: usize>(
    done: &[f64],
    row: &[f64],
    col_k: &mut [f64],
    i: usize,
) {
    let mut acc = [0.0; B];
    acc.copy_from_slice(&col_k[i..i + B]);
    for (col, &lkj) in done.chunks_exact(N).zip(row) {
        let c = &col[i..i + B];
        for r in 0..B {
            acc[r] -= c[r] * lkj;
        }
    }
    col_k[i..i + B].copy_from_slice(&acc);
}

#[cfg(test)]
mod cholesky_tests {
    use super::*;
    use proptest::prelude::*;

    /// The textbook right-looking algorithm (the previous implementation):
    /// for each column `j`, scale it by `1 / l_jj`, then subtract
    /// `l_ij l_kj` from every trailing entry `(i, k)`, `i ≥ k > j`.
    fn right_looking<const N: usize>(a: &SMatrix<f64, N, N>, l: &mut SMatrix<f64, N, N>) -> bool {
        *l = a.lower_triangle();
        for j in 0..N {
            let pivot = l[(j, j)];
            if !(pivot > 0.0 && pivot.is_finite()) {
                return false;
            }
            let d = sqrt(pivot);
            l[(j, j)] = d;
            let inv = 1.0 / d;
            for i in j + 1..N {
                l[(i, j)] *= inv;
            }
            for k in j + 1..N {
                let lkj = l[(k, j)];
                if lkj == 0.0 {
                    continue;
                }
                for i in k..N {
                    l[(i, k)] -= l[(i, j)] * lkj;
                }
            }
        }
        true
    }

    fn bits<const N: usize>(m: &SMatrix<f64, N, N>) -> Vec<u64> {
        m.iter().map(|v| v.to_bits()).collect()
    }

    proptest! {
        /// Bit for bit the right-looking algorithm, at the filter's size
        /// (every block size occurs) and with exact zeros in the factor.
        #[test]
        fn bit_identical_to_right_looking(v in proptest::collection::vec(-1.0f64..1.0, 27 * 27),
                                          eps in 1e-6f64..1.0, zero_from in 0usize..27) {
            let mut b = SMatrix::<f64, 27, 27>::from_column_slice(&v);
            // A block of exact zeros below the diagonal of B's lower part.
            for j in 0..zero_from.min(5) {
                for i in zero_from..27 {
                    b[(i, j)] = 0.0;
                }
            }
            let b = b.lower_triangle();
            let a = b * b.transpose() + SMatrix::<f64, 27, 27>::identity() * eps;
            let (mut fast, mut slow) = (SMatrix::<f64, 27, 27>::zeros(), SMatrix::<f64, 27, 27>::zeros());
            prop_assert!(cholesky_lower(&a, &mut fast));
            prop_assert!(right_looking(&a, &mut slow));
            prop_assert_eq!(bits(&fast), bits(&slow));
        }
    }

    proptest! {
        /// Agrees with nalgebra's Cholesky and reconstructs A.
        #[test]
        fn matches_nalgebra(v in proptest::collection::vec(-1.0f64..1.0, 49), eps in 1e-3f64..1.0) {
            let b = SMatrix::<f64, 7, 7>::from_column_slice(&v);
            let a = b * b.transpose() + SMatrix::<f64, 7, 7>::identity() * eps;
            let mut l = SMatrix::<f64, 7, 7>::zeros();
            prop_assert!(cholesky_lower(&a, &mut l));
            let reference = nalgebra::Cholesky::new(a).unwrap().unpack();
            prop_assert!((l - reference).norm() < 1e-12 * reference.norm());
            prop_assert!((l * l.transpose() - a).norm() < 1e-12 * a.norm());
            for i in 0..7 { for j in i + 1..7 { prop_assert_eq!(l[(i, j)], 0.0); } }
        }
    }

    #[test]
    fn rejects_indefinite_and_nan() {
        let mut l = SMatrix::<f64, 2, 2>::zeros();
        assert!(!cholesky_lower(
            &SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0),
            &mut l
        ));
        assert!(!cholesky_lower(
            &SMatrix::<f64, 2, 2>::new(f64::NAN, 0.0, 0.0, 1.0),
            &mut l
        ));
        assert!(cholesky_lower(
            &SMatrix::<f64, 2, 2>::new(4.0, 2.0, 2.0, 2.0),
            &mut l
        ));
        assert_eq!(l, SMatrix::<f64, 2, 2>::new(2.0, 0.0, 1.0, 1.0));
    }
}
