//! A branch-free `sin_cos` for loops over many samples: no call, no
//! data-dependent branch, so the compiler can vectorise a loop that uses
//! it (libm's `sincos` is an opaque call and stops that).
//!
//! Method (the textbook one, e.g. Muller, *Elementary Functions*, ch. 11):
//! `n = round(x · 2/π)` by the `1.5 · 2⁵²` rounding trick, a three-part
//! Cody–Waite reduction `r = x − n π/2` with `π/2` split into two 33-bit
//! parts and a 53-bit tail (the split fdlibm uses; recomputed here from π
//! to 80 digits: `0x1.921fb544p+0`, `0x1.0b4611a6p-34`,
//! `0x1.3198a2e037073p-69`), so `n · part` is exact for `|n| < 2²⁰`;
//! then Taylor polynomials on `|r| ≤ π/4` (to `r¹⁵` for sine, `r¹⁶` for
//! cosine: truncation below 7e-17 relative, exact rational coefficients,
//! nothing to mistype) and the quadrant `n mod 4` applied by swapping and
//! sign bits. Valid for `|x| ≤` [`LIMIT`]; the test bounds its error
//! against libm.

/// Largest `|x|` the reduction is accurate for (`|n| < 2²⁰` with margin).
pub const LIMIT: f64 = 1.0e6;

const P1: f64 = 1.570_796_326_734_125_6; // 0x1.921fb544p+0
const P2: f64 = 6.077_100_506_303_966e-11; // 0x1.0b4611a6p-34
const P3: f64 = 2.022_266_248_795_950_6e-21; // 0x1.3198a2e037073p-69
/// `1.5 · 2⁵²`: adding and subtracting it rounds to the nearest integer,
/// whose low bits it leaves in the sum's mantissa.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// Reciprocal factorials `1/n!`.
const fn inv_fact(n: u32) -> f64 {
    let mut f = 1.0;
    let mut k = 2;
    while k <= n {
        f *= k as f64;
        k += 1;
    }
    1.0 / f
}

/// `(sin x, cos x)` for `|x| ≤` [`LIMIT`] (beyond it the result is
/// inaccurate: callers check the range first).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let k = x * std::f64::consts::FRAC_2_PI + ROUNDER;
    let q = k.to_bits();
    let n = k - ROUNDER;
    let r = ((x - n * P1) - n * P2) - n * P3;
    let r2 = r * r;
    let s = r + r
        * r2
        * (-inv_fact(3)
            + r2 * (inv_fact(5)
                + r2 * (-inv_fact(7)
                    + r2 * (inv_fact(9)
                        + r2 * (-inv_fact(11) + r2 * (inv_fact(13) - r2 * inv_fact(15)))))));
    let c = 1.0 - 0.5 * r2
        + r2 * r2
            * (inv_fact(4)
                + r2 * (-inv_fact(6)
                    + r2 * (inv_fact(8)
                        + r2 * (-inv_fact(10)
                            + r2 * (inv_fact(12) + r2 * (-inv_fact(14) + r2 * inv_fact(16)))))));
    // Quadrant n mod 4 (the low bits of the rounded sum): odd swaps sine
    // and cosine; sin is negated in quadrants 2, 3 and cos in 1, 2.
    let swap = q & 1 != 0;
    let (s, c) = if swap { (c, s) } else { (s, c) };
    let s_sign = (q & 2) << 62;
    let c_sign = ((q + 1) & 2) << 62;
    (
        f64::from_bits(s.to_bits() ^ s_sign),
        f64::from_bits(c.to_bits() ^ c_sign),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Error in units of the last place of libm's value (at least the ulp
    /// of 1/2, so values near zero are judged absolutely).
    fn ulps(got: f64, want: f64) -> f64 {
        let scale = want.abs().max(0.5);
        (got - want).abs() / (scale * f64::EPSILON)
    }

    #[test]
    fn agrees_with_libm_to_two_ulps() {
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            worst = worst.max(ulps(s, ws)).max(ulps(c, wc));
        };
        // Dense near the angles a neck reaches, sparse out to the limit,
        // and the quadrant boundaries.
        for i in -200_000..=200_000 {
            check(i as f64 * 5e-5);
        }
        let mut x = 1.0;
        while x < LIMIT {
            check(x);
            check(-x);
            x *= 1.001;
        }
        for n in -1000..=1000 {
            let b = n as f64 * std::f64::consts::FRAC_PI_4;
            for d in [-1e-12, 0.0, 1e-12] {
                check(b + d);
            }
        }
        for x in [0.0, -0.0, 1e-300, -1e-300, f64::MIN_POSITIVE] {
            check(x);
        }
        eprintln!("worst {worst} ulps");
        assert!(worst <= 2.0, "{worst} ulps");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    /// The quadrant logic, one case each (a wrong sign or a missing swap
    /// is an error of order 1 here).
    #[test]
    fn each_quadrant_has_its_signs() {
        for (x, s, c) in [
            (0.3, 0.3f64.sin(), 0.3f64.cos()),
            (2.0, 2.0f64.sin(), 2.0f64.cos()),
            (3.5, 3.5f64.sin(), 3.5f64.cos()),
            (5.0, 5.0f64.sin(), 5.0f64.cos()),
            (-2.0, (-2.0f64).sin(), (-2.0f64).cos()),
        ] {
            let (gs, gc) = sin_cos(x);
            assert!((gs - s).abs() < 1e-15 && (gc - c).abs() < 1e-15, "{x}");
        }
    }
}
