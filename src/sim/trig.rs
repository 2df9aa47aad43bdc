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
//! cosine, by Estrin's scheme: truncation below 7e-17 relative, exact rational coefficients,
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

/// The sine polynomial's coefficients in `z = r²`: `sin r = r + r z ps(z)`,
/// `ps = −1/3! + z/5! − … − z⁶/15!`.
const SIN: [f64; 7] = [
    -inv_fact(3),
    inv_fact(5),
    -inv_fact(7),
    inv_fact(9),
    -inv_fact(11),
    inv_fact(13),
    -inv_fact(15),
];
/// The cosine's: `cos r = 1 − z/2 + z² pc(z)`, `pc = 1/4! − z/6! + … +
/// z⁶/16!`.
const COS: [f64; 7] = [
    inv_fact(4),
    -inv_fact(6),
    inv_fact(8),
    -inv_fact(10),
    inv_fact(12),
    -inv_fact(14),
    inv_fact(16),
];

/// `a₀ + a₁ z + … + a₆ z⁶` by Estrin's scheme, given `z² = z2` and
/// `z⁴ = z4`: written once for a scalar ([`kernel`]) and for four lanes
/// ([`kernel_pair`]), so both do the same operations in the same order.
#[inline(always)]
fn estrin<T>(z: T, z2: T, z4: T, a: [T; 7]) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    let p01 = a[0] + z * a[1];
    let p23 = a[2] + z * a[3];
    let p45 = a[4] + z * a[5];
    (p01 + z2 * p23) + z4 * (p45 + z2 * a[6])
}

/// Four `f64` lanes, element-wise `+` and `×` (which the compiler issues
/// as vector instructions).
#[derive(Clone, Copy)]
struct Lanes([f64; 4]);

impl std::ops::Add for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn add(self, o: Lanes) -> Lanes {
        Lanes(std::array::from_fn(|i| self.0[i] + o.0[i]))
    }
}

impl std::ops::Mul for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, o: Lanes) -> Lanes {
        Lanes(std::array::from_fn(|i| self.0[i] * o.0[i]))
    }
}

/// `(sin r, cos r)` for `|r| ≤ π/4`: the Taylor polynomials in `z = r²`
/// by Estrin's scheme (powers `z², z⁴` alongside pairs of coefficients),
/// three multiply-add levels deep where Horner's rule is six: a
/// right-hand side evaluation waits on this, and the integrator chains
/// them.
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = estrin(z, z2, z4, SIN);
    let pc = estrin(z, z2, z4, COS);
    (r + r * z * ps, 1.0 - 0.5 * z + z2 * pc)
}

/// [`kernel`] of two angles at once, `((sin a, cos a), (sin b, cos b))`
/// for `|a|, |b| ≤ π/4`: the four polynomials side by side in one 4-lane
/// array, so the compiler issues each multiply and add once for all four
/// (vector instructions) instead of four times; every lane does
/// [`kernel`]'s operations in its order, so the values are its to the bit
/// (tested).
#[inline(always)]
fn kernel_pair(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
    // Lanes: sin a, cos a, sin b, cos b.
    let co: [Lanes; 7] = std::array::from_fn(|k| Lanes([SIN[k], COS[k], SIN[k], COS[k]]));
    let (za, zb) = (a * a, b * b);
    let z = Lanes([za, za, zb, zb]);
    let z2 = z * z;
    let z4 = z2 * z2;
    let poly = estrin(z, z2, z4, co);
    // sin: r + (r z) ps; cos: (1 − z/2) + z² pc.
    let m = Lanes([a * za, z2.0[1], b * zb, z2.0[3]]) * poly;
    let v = (Lanes([a, 1.0 - 0.5 * za, b, 1.0 - 0.5 * zb]) + m).0;
    ((v[0], v[1]), (v[2], v[3]))
}

/// `(sin a, cos a), (sin b, cos b)` by [`sin_cos_any`], both at once
/// through [`kernel_pair`] when both are within `±π/4` (as a neck's two
/// angles mostly are): the same values.
#[inline(always)]
pub fn sin_cos_any_pair(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
    let q = std::f64::consts::FRAC_PI_4;
    // (`&`, not `&&`: one predicted branch; NaN fails both tests.)
    if (a.abs() <= q) & (b.abs() <= q) {
        kernel_pair(a, b)
    } else {
        (sin_cos_any(a), sin_cos_any(b))
    }
}

/// `(sin x, cos x)` for `|x| ≤ π/4` only: the polynomials without the
/// reduction, [`sin_cos`]'s values there (its reduction is exact, `n = 0`,
/// `r = x`; tested), for a loop whose angles are all known to be so small.
#[inline(always)]
pub fn sin_cos_small(x: f64) -> (f64, f64) {
    kernel(x)
}

/// `(sin x, cos x)` for `|x| ≤` [`LIMIT`] (beyond it the result is
/// inaccurate: callers check the range first).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let k = x * std::f64::consts::FRAC_2_PI + ROUNDER;
    let q = k.to_bits();
    let n = k - ROUNDER;
    let r = ((x - n * P1) - n * P2) - n * P3;
    let (s, c) = kernel(r);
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

/// [`sin_cos`] where it is accurate, libm's beyond [`LIMIT`] (and for
/// NaN): for scalar code such as the integrator's right-hand side, where
/// the inlined polynomial overlaps with the work around it and libm's
/// `sincos` is an opaque call (about a sixth of a 10 kHz lab impact's
/// time went to libm's `sincos` and `sin`).
///
/// Within `±π/4` (where a neck's angles mostly stay) it goes straight to
/// the polynomials: the same values as [`sin_cos`]'s (its reduction is
/// exact there, `n = 0`, `r = x`), without the reduction's latency, which
/// a predicted branch takes off the chain.
#[inline(always)]
pub fn sin_cos_any(x: f64) -> (f64, f64) {
    if x.abs() <= std::f64::consts::FRAC_PI_4 {
        kernel(x)
    } else if x.abs() <= LIMIT {
        sin_cos(x)
    } else {
        x.sin_cos()
    }
}

/// `ln 2` split for a Cody–Waite reduction: a 32-bit head (so `n · LN2_HI`
/// is exact for `|n| < 2²¹`) and the rest.
const LN2_HI: f64 = 0.693_147_180_369_123_8; // 0x1.62e42feep-1
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10; // ln 2 − LN2_HI

/// `eˣ` with the same bits on every processor (libm picks an FMA variant
/// of `exp` at load time on some): `n = round(x / ln 2)`, `r = x − n ln 2`
/// by Cody–Waite (`|r| ≤ ln 2 / 2`), the Taylor polynomial to `r¹⁴`
/// (truncation below 2e-19 relative) by Horner's rule, times `2ⁿ` from
/// the exponent bits. No fused multiply-add is formed. Within two ulps
/// of libm (tested); 0 below −745.2, ∞ above 709.79, NaN for NaN.
pub fn exp(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    if x > 709.79 {
        return f64::INFINITY;
    }
    if x < -745.2 {
        return 0.0;
    }
    let n = (x * std::f64::consts::LOG2_E).round();
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = inv_fact(14);
    for k in (0..14).rev() {
        p = p * r + inv_fact(k);
    }
    let n = n as i64;
    let scale = |e: i64| f64::from_bits(((e + 1023) as u64) << 52);
    if n < -1020 {
        // 2ⁿ is subnormal: scale in two steps (the result is then below
        // 2.2e-308, where this rounding hardly matters).
        p * scale(n + 600) * scale(-600)
    } else if n > 1023 {
        p * scale(n - 1) * 2.0
    } else {
        p * scale(n)
    }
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

    #[test]
    fn exp_agrees_with_libm_to_two_ulps() {
        let mut worst: f64 = 0.0;
        let mut x = -745.0;
        while x < 709.7 {
            let (got, want) = (exp(x), x.exp());
            // Relative, in ulps of the value (subnormals: absolute).
            let e = (got - want).abs() / (want.abs().max(f64::MIN_POSITIVE) * f64::EPSILON);
            worst = worst.max(e);
            x += 0.0137;
        }
        for i in -100_000..=0 {
            let x = i as f64 * 1e-5;
            let e = (exp(x) - x.exp()).abs() / (x.exp() * f64::EPSILON);
            worst = worst.max(e);
        }
        eprintln!("exp: worst {worst} ulps");
        assert!(worst <= 2.0, "{worst} ulps");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
    }

    /// The shortcut within ±π/4 changes no value; beyond the limit (and
    /// for NaN) it is libm's.
    #[test]
    fn the_scalar_entry_is_the_same_function() {
        let q = std::f64::consts::FRAC_PI_4;
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        for i in -100_000..=100_000 {
            let x = i as f64 * 2e-5;
            assert_eq!(bits(sin_cos_any(x)), bits(sin_cos(x)), "{x}");
            if x.abs() <= q {
                assert_eq!(bits(sin_cos_small(x)), bits(sin_cos(x)), "{x}");
            }
        }
        for x in [q, -q, q.next_down(), -0.0, 0.0] {
            assert_eq!(bits(sin_cos_small(x)), bits(sin_cos(x)), "{x}");
        }
        for x in [q, -q, q.next_up(), q.next_down(), -0.0, 0.0, LIMIT, -LIMIT] {
            assert_eq!(bits(sin_cos_any(x)), bits(sin_cos(x)), "{x}");
        }
        for x in [LIMIT.next_up(), -3e6, 1e300] {
            assert_eq!(bits(sin_cos_any(x)), bits(x.sin_cos()), "{x}");
        }
        assert!(sin_cos_any(f64::NAN).0.is_nan() && sin_cos_any(f64::NAN).1.is_nan());
    }

    /// Two angles at once are each angle alone, to the bit, inside and
    /// outside `±π/4` (either or both), at the edges and for NaN.
    #[test]
    fn the_pair_is_each_angle_alone() {
        let q = std::f64::consts::FRAC_PI_4;
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        let mut xs: Vec<f64> = (-3000..=3000).map(|i| i as f64 * 3.3e-4).collect();
        xs.extend([
            q,
            -q,
            q.next_up(),
            q.next_down(),
            0.0,
            -0.0,
            1e-300,
            2.0,
            -7.5,
            3e6,
        ]);
        for (i, &a) in xs.iter().enumerate() {
            let b = xs[(i * 7919 + 13) % xs.len()];
            let (pa, pb) = sin_cos_any_pair(a, b);
            assert_eq!(bits(pa), bits(sin_cos_any(a)), "{a}");
            assert_eq!(bits(pb), bits(sin_cos_any(b)), "{b}");
        }
        let (n, m) = sin_cos_any_pair(f64::NAN, 0.1);
        assert!(n.0.is_nan() && n.1.is_nan() && bits(m) == bits(sin_cos_any(0.1)));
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
