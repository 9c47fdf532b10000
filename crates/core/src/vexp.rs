//! A vectorisable, bit-reproducible `exp` for the network's sigmoids.
//!
//! [`exp`] and its batch form [`exp_in_place`] compute `e^x` in plain `f64`
//! multiplications and additions (Rust never contracts them into FMA), with
//! no branch and no call, so that LLVM vectorises the batch loop on the
//! portable x86-64 SSE2 target (two lanes; the two table reads per lane are
//! scalar loads) and every platform gets the same bits. Tang's method with a
//! 64-entry table:
//!
//! 1. **Range reduction** `x = (64 m + j) ln 2 / 64 + r`, `0 ≤ j < 64`,
//!    `|r| ≤ ln 2 / 128 (1 + 2⁻⁵²)`: `k = 64 m + j = round(64 x / ln 2)` by
//!    adding and subtracting `1.5 · 2⁵²` (round to nearest, no conversion
//!    instruction; `k` is read from the bits of the sum),
//!    `r = (x − k L_hi) − k L_lo` with the Cody–Waite split of `ln 2 / 64`
//!    (fdlibm's split of `ln 2` over 64: `L_hi` has 32 trailing zero bits, so
//!    `k L_hi` and `x − k L_hi` are exact for every `k` that occurs).
//! 2. **Polynomial** `e^r − 1 ≈ r + r² q(r)`, `q` of degree 3 (Horner), the
//!    Chebyshev near-minimax fit of `(e^r − 1 − r)/r²` on
//!    `[−ln 2/128, ln 2/128]`; with its coefficients rounded to `f64`, the
//!    relative error of `1 + r + r² q(r)` is below `4.4 · 10⁻¹⁸` (0.02 ulp),
//!    evaluated in 50-digit arithmetic.
//! 3. **Table** `2^{j/64} = T_hi[j] + T_lo[j]` (both correctly rounded from
//!    50 digits), `e^{j ln2/64 + r} ≈ T_hi + (T_lo + T_hi (e^r − 1))`: the
//!    last addition is the only rounding of the order of an ulp.
//! 4. **Scaling** by `2^m` as `(p · 2^{m₁}) · 2^{m₂}`, `m₁ = ⌊m/2⌋`,
//!    `m₂ = m − m₁`, both powers built from their exponent bits
//!    ([`f64::from_bits`]): both factors are normal numbers for every `m` of
//!    the clamped input, the first product is exact, and the second rounds
//!    once, so overflow to `+∞` and gradual underflow through the subnormals
//!    to `0` come out of the multiplication itself (a subnormal result is
//!    rounded twice, as in `libm`).
//! 5. **Special values** by selects (compare and blend), not branches: the
//!    input is clamped to `[−746, 710]` (beyond which `e^x` rounds to `0`
//!    resp. overflows), so `+∞ → +∞`, `−∞ → 0`; a NaN fails both comparisons
//!    and propagates to a NaN result (its table index is still in range).
//!    `exp(±0) = 1` exactly (`k = 0`, `r = 0`, `T[0] = 1 + 0`).
//!
//! **Accuracy.** Against `libm::exp` (fdlibm's algorithm, documented below
//! 1 ulp of the exact value), measured by the tests of this module over
//! 10⁶ seeded uniform points each of `[−745, 710]`, `[−64, 64]` and
//! `[−2, 2]`, 2 · 10⁵ of `[−745.13, −708.4]` (subnormal results, in ulps of
//! the subnormal spacing) and the edge cases: **at most 1 ulp apart**
//! (the measured maximum; 9.4–10 % of the normal results differ from
//! `libm`'s, 0.2 % of the subnormal ones). Against the exact value (40-digit
//! `mpmath`, 10⁵ seeded points of each of those ranges,
//! `cargo run --release -p dualctl-core --example vexp_points | python3
//! scripts/vexp_accuracy.py`): max error **0.532 ulp** on `[−64, 64]` and
//! on `[−2, 2]`, 0.75 ulp for subnormal results, 0.6 % of the normal
//! results not correctly rounded; `libm::exp` measured the same way: max
//! 0.82–0.84 ulp, 10 % not correctly rounded (it returns `e` 1 ulp high,
//! this `exp` the correctly rounded `e`). So the differences to `libm` are
//! mostly `libm`'s rounding. `e^x` overflows to `+∞` for
//! `x > 709.782712893384` and is `0` for `x < −745.1332191019412`, as in
//! `libm`, up to the last ulp of the threshold.
//!
//! **The range that occurs.** In the 40-s UT-DUA run of trial 0 of the
//! default Monte Carlo study (demanding trajectory, 800 steps), the
//! arguments were `|δ_ij| ≤ 37.96` (sigma directions) and `|u_i| ≤ 60.35`
//! (centre pre-activations): inside `[−64, 64]`.
//!
//! The UKF's sigma-point pass uses it for its 95 exponentials of the
//! sigma directions and the 5 of the centre, and [`crate::math::sigmoid`]
//! (so the MLP, the EKF and the literal Algorithm III.2) uses the scalar
//! form, so that every network evaluation of dualctl uses the same `exp`.

/// `log₂ e · 64`, for the range reduction.
const INV_LN2_64: f64 = 64.0 * core::f64::consts::LOG2_E;
/// `ln 2 / 64`, high part (fdlibm's `ln2HI / 64`: 32 trailing zero bits).
const LN2_64_HI: f64 = 6.931_471_803_691_238e-1 / 64.0;
/// `ln 2 / 64 − LN2_64_HI` (fdlibm's `ln2LO / 64`).
const LN2_64_LO: f64 = 1.908_214_929_270_587_7e-10 / 64.0;
/// `1.5 · 2⁵²`: adding and subtracting it rounds to the nearest integer
/// (for `|y| < 2⁵¹`), and the bits of `y + SHIFT` are `SHIFT`'s plus that
/// integer.
const SHIFT: f64 = 6_755_399_441_055_744.0;
/// Below this, `e^x` rounds to `0` (it is below half the smallest subnormal).
const X_MIN: f64 = -746.0;
/// Above this, `e^x` overflows to `+∞`.
const X_MAX: f64 = 710.0;
/// Bias that makes `k + 64 BIAS ≥ 0` for every `k` of the clamped input
/// (`k ≥ −68 885`), so that `⌊k / 64⌋` is a logical shift.
const BIAS: i64 = 1100;
/// Coefficients of `q(r)`, highest degree first: `e^r ≈ 1 + r + r² q(r)` on
/// `|r| ≤ ln 2 / 128`.
const Q: [f64; 4] = [
    0.00833333916333604,
    0.041666707476689775,
    0.16666666666664526,
    0.4999999999998501,
];
/// `2^{j/64}` rounded to `f64`.
#[rustfmt::skip]
const T_HI: [f64; 64] = [
    1.0, 1.0108892860517005, 1.0218971486541166, 1.0330248790212284,
    1.0442737824274138, 1.0556451783605572, 1.0671404006768237, 1.0787607977571199,
    1.0905077326652577, 1.102382583307841, 1.1143867425958924, 1.1265216186082418,
    1.1387886347566916, 1.1511892299529827, 1.1637248587775775, 1.1763969916502812,
    1.189207115002721, 1.202156731452703, 1.215247359980469, 1.22848053610687,
    1.241857812073484, 1.255380757024691, 1.2690509571917332, 1.2828700160787783,
    1.2968395546510096, 1.3109612115247644, 1.3252366431597413, 1.339667524053303,
    1.3542555469368927, 1.3690024229745905, 1.383909881963832, 1.3989796725383112,
    core::f64::consts::SQRT_2, 1.42961333839197, 1.4451808069770467, 1.460917794180647,
    1.4768261459394993, 1.4929077282912648, 1.5091644275934228, 1.5255981507445384,
    1.5422108254079407, 1.559004400237837, 1.5759808451078865, 1.593142151342267,
    1.6104903319492543, 1.6280274218573478, 1.645755478153965, 1.6636765803267364,
    1.681792830507429, 1.7001063537185235, 1.718619298122478, 1.7373338352737062,
    1.7562521603732995, 1.7753764925265212, 1.7947090750031072, 1.8142521755003989,
    1.8340080864093424, 1.8539791250833855, 1.8741676341103, 1.8945759815869656,
    1.9152065613971474, 1.9360617934922943, 1.9571441241754002, 1.978456026387951,
];
/// `2^{j/64} − T_HI[j]` rounded to `f64`.
#[rustfmt::skip]
const T_LO: [f64; 64] = [
    0.0, -1.5234778603368577e-17, 5.109225028973444e-17, 7.600838874027088e-18,
    8.551889705537965e-17, 1.759325738772092e-18, -7.899853966841582e-17, -6.656660436056593e-17,
    -3.046782079812471e-17, 5.2660368715706944e-17, 1.0410278456845571e-16, 5.165856758795457e-17,
    8.912812676025408e-17, 3.250710218863827e-17, 3.8292048369240935e-17, 5.554203254218079e-17,
    3.982015231465646e-17, 6.644981499252301e-17, -7.712630692681488e-17, -1.89878163130253e-17,
    4.658027591836937e-17, -6.7113898212968784e-18, 2.667932131342186e-18, 1.713594918243561e-17,
    2.5382502794888315e-17, -7.181536135519454e-17, -2.8587312100388614e-17, 8.927282594831732e-17,
    7.70094837980299e-17, 9.593797919118849e-17, -6.770511658794786e-17, -9.614213209051323e-17,
    -9.667293313452913e-17, -1.2031642489053655e-17, -3.0237581349939873e-17, -5.600377186075216e-17,
    -3.483994556892796e-17, 1.4192920154284036e-17, -1.016455327754295e-16, -1.1024941712342561e-16,
    7.949834809697621e-17, 3.7812070533575275e-17, -1.0136916471278304e-17, -1.0094406542311964e-16,
    2.4707192569797888e-17, -6.712955084707084e-17, -1.0125679913674773e-16, 5.8909926967131e-17,
    8.199010020581497e-17, -8.0237193703977e-18, -1.851380418263111e-17, 3.164389299292957e-17,
    2.960140695448873e-17, 6.429731796556572e-17, 1.8227458427912087e-17, -9.969531538920349e-17,
    3.283107224245627e-17, 9.761887490727594e-17, -6.122763413004143e-17, 3.4034035352165297e-17,
    -1.0619946056195963e-16, 1.0332385960676326e-16, 8.960767791036668e-17, 4.0388753109278167e-17,
];

/// `e^x` (see the [module documentation](self) for the method and its
/// accuracy: within 0.54 ulp of the exact value on `[−64, 64]`, within
/// 1 ulp of `libm::exp` everywhere, `exp(±0) = 1` exactly, `+∞` for
/// `x > 709.78…`, `0` for `x < −745.13…`, NaN for NaN).
#[inline(always)]
#[must_use]
pub fn exp(x: f64) -> f64 {
    // Clamp by selects (a NaN fails both tests and stays NaN).
    let xc = if x < X_MIN { X_MIN } else { x };
    let xc = if xc > X_MAX { X_MAX } else { xc };
    let t = xc * INV_LN2_64 + SHIFT;
    let kf = t - SHIFT;
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let r = (xc - kf * LN2_64_HI) - kf * LN2_64_LO;
    // j = k mod 64, m = ⌊k/64⌋ (a logical shift of the biased k).
    let j = (k & 63) as usize;
    let m = ((k.wrapping_add(64 * BIAS) as u64) >> 6) as i64 - BIAS;
    let mut q = Q[0];
    for &c in &Q[1..] {
        q = q * r + c;
    }
    let em1 = r + (r * r) * q;
    let (th, tl) = (T_HI[j], T_LO[j]);
    let p = th + (tl + th * em1);
    // m₁ = ⌊m/2⌋, m₂ = m − m₁: two normal powers of two.
    let m1 = ((m.wrapping_add(BIAS) as u64) >> 1) as i64 - BIAS / 2;
    let m2 = m.wrapping_sub(m1);
    let s1 = f64::from_bits((m1.wrapping_add(1023) as u64) << 52);
    let s2 = f64::from_bits((m2.wrapping_add(1023) as u64) << 52);
    (p * s1) * s2
}

/// `xs[j] ← e^{xs[j]}` for every `j`, bit-identical to [`exp`] applied to
/// each element; the loop is branch-free and vectorises (two lanes on
/// SSE2).
#[inline(always)]
pub fn exp_in_place(xs: &mut [f64]) {
    for x in xs.iter_mut() {
        *x = exp(*x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Distance in ulps between two finite non-negative doubles (their
    /// bit patterns are ordered like their values).
    fn ulps(a: f64, b: f64) -> u64 {
        assert!(a >= 0.0 && b >= 0.0, "{a} {b}");
        a.to_bits().abs_diff(b.to_bits())
    }

    /// The largest ulp distance to `libm::exp` over `n` uniform points of
    /// `[lo, hi]`, and the number of points that differ at all.
    fn max_ulps_uniform(seed: u64, lo: f64, hi: f64, n: usize) -> (u64, usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut worst, mut differ) = (0, 0);
        let mut batch = [0.0; 64];
        let mut args = [0.0; 64];
        for _ in 0..n / 64 {
            for a in &mut args {
                *a = rng.random_range(lo..=hi);
            }
            batch.copy_from_slice(&args);
            exp_in_place(&mut batch);
            for (&x, &y) in args.iter().zip(&batch) {
                let d = ulps(y, libm::exp(x));
                assert!(
                    d <= 1,
                    "exp({x:e}) = {y:e}, libm {:e}: {d} ulp",
                    libm::exp(x)
                );
                assert_eq!(y.to_bits(), exp(x).to_bits(), "batch != scalar at {x:e}");
                worst = worst.max(d);
                differ += usize::from(d > 0);
            }
        }
        eprintln!("[{lo}, {hi}]: max {worst} ulp, {differ} of {n} differ from libm");
        (worst, differ)
    }

    #[test]
    fn within_one_ulp_of_libm_over_the_whole_range() {
        let (worst, differ) = max_ulps_uniform(19, -745.0, 710.0, 1_000_000);
        assert!(worst <= 1);
        // Most results are libm's own: a polynomial that were off by a
        // constant ulp everywhere would fail here.
        assert!(differ < 150_000, "{differ} of 10^6 differ");
    }

    #[test]
    fn within_one_ulp_of_libm_where_the_sigma_points_are() {
        let (worst, differ) = max_ulps_uniform(20, -64.0, 64.0, 1_000_000);
        assert!(worst <= 1 && differ < 150_000, "{worst} {differ}");

        let (worst, differ) = max_ulps_uniform(21, -2.0, 2.0, 1_000_000);
        assert!(worst <= 1 && differ < 150_000, "{worst} {differ}");
    }

    #[test]
    fn subnormal_results_within_one_ulp() {
        let (worst, _) = max_ulps_uniform(22, -745.13, -708.4, 200_000);
        assert!(worst <= 1);
        let y = exp(-745.0);
        assert!(y > 0.0 && !y.is_normal(), "{y:e}");
        assert!(ulps(y, libm::exp(-745.0)) <= 1);
    }

    #[test]
    fn special_values() {
        assert_eq!(exp(0.0).to_bits(), 1.0f64.to_bits());
        assert_eq!(exp(-0.0).to_bits(), 1.0f64.to_bits());
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(f64::NEG_INFINITY).to_bits(), 0.0f64.to_bits());
        assert!(exp(f64::NAN).is_nan());
        assert!(exp(-f64::NAN).is_nan());
        assert_eq!(exp(709.8), f64::INFINITY);
        assert_eq!(exp(1e300), f64::INFINITY);
        assert_eq!(exp(f64::MAX), f64::INFINITY);
        assert_eq!(exp(-745.2).to_bits(), 0.0f64.to_bits());
        assert_eq!(exp(-1e300).to_bits(), 0.0f64.to_bits());
        assert_eq!(exp(-f64::MAX).to_bits(), 0.0f64.to_bits());
        // The last finite values and the smallest subnormal, as libm.
        for x in [
            709.7,
            709.78,
            709.782712893384,
            -745.1332191019411,
            -745.1,
            -744.44,
        ] {
            let (y, l) = (exp(x), libm::exp(x));
            assert!(y.is_finite() && y > 0.0, "{x}: {y:e}");
            assert!(ulps(y, l) <= 1, "{x}: {y:e} libm {l:e}");
        }
        assert_eq!(exp(709.782712893385), f64::INFINITY);
        assert_eq!(exp(-745.1332191019412 - 1e-13), 0.0);
        assert_eq!(exp(-745.1332191019411), f64::from_bits(1));
        // Tiny arguments: e^x rounds to 1 or its neighbours, as libm.
        for x in [
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            5e-324,
            1e-17,
            -1e-17,
            1e-16,
            -1e-16,
            2e-16,
            -2e-16,
        ] {
            assert_eq!(exp(x).to_bits(), libm::exp(x).to_bits(), "{x:e}");
        }
        // Correctly rounded values (50-digit arithmetic); libm::exp(1) is
        // 1 ulp above e.
        for (x, y) in [
            (1.0, core::f64::consts::E),
            (-1.0, 0.367_879_441_171_442_33),
            (0.5, 1.648_721_270_700_128_2),
            (-0.5, 0.606_530_659_712_633_4),
            (10.0, 22_026.465_794_806_718),
            (-10.0, 4.539_992_976_248_485_4e-5),
        ] {
            assert_eq!(exp(x).to_bits(), y.to_bits(), "{x}");
        }
    }

    #[test]
    fn batch_equals_scalar_on_special_values() {
        let mut xs = [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            709.8,
            -745.2,
            -745.0,
            1e-300,
            3.5,
            -20.25,
        ];
        let args = xs;
        exp_in_place(&mut xs);
        for (&x, &y) in args.iter().zip(&xs) {
            let s = exp(x);
            assert!(
                y.to_bits() == s.to_bits() || (y.is_nan() && s.is_nan()),
                "{x}"
            );
        }
    }
}
