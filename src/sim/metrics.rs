//! Kinematic injury metrics of sagittal head motion (MODEL.md §7).

use super::isa::{Isa, Kernel};

/// Standard gravity, m/s², for accelerations in g (ISO 80000-3).
pub const G0: f64 = 9.80665;

/// BrIC critical sagittal angular velocity (Takhounts et al. 2013,
/// `ω_ycr`), rad/s.
pub const BRIC_OMEGA_CRIT: f64 = 56.45;

/// DAMAGE oscillator stiffness (Gabler, Crandall & Panzer 2018), s⁻².
pub const DAMAGE_K: f64 = 23493.0;
/// DAMAGE oscillator damping, s⁻¹: `5.9148e-3 · k`.
pub const DAMAGE_C: f64 = 5.9148e-3 * DAMAGE_K;
/// DAMAGE scale factor `β`.
pub const DAMAGE_BETA: f64 = 2.9903;

/// Rowson & Duma (2013) combined-probability coefficients
/// `β₀, β₁ (1/g), β₂ (s²/rad), β₃`.
pub const CP_COEFFS: [f64; 4] = [-10.2, 0.0433, 0.000873, -9.2e-7];

/// A peak of a signal: the value with the largest magnitude and its time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Peak {
    /// Signed value at the peak (units of the signal).
    pub value: f64,
    /// Time of the peak, s.
    pub time: f64,
}

/// HIC with the window that attains it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Hic {
    /// HIC value (dimensionless, accelerations in g, time in s).
    pub value: f64,
    /// Window start, s.
    pub t1: f64,
    /// Window end, s.
    pub t2: f64,
}

/// Injury metrics; each present when its inputs are.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// Largest |angular velocity|, rad/s.
    pub peak_angular_velocity: Option<Peak>,
    /// Largest |angular acceleration|, rad/s².
    pub peak_angular_acceleration: Option<Peak>,
    /// Largest resultant linear acceleration, m/s².
    pub peak_linear_acceleration: Option<Peak>,
    /// HIC over windows up to 15 ms.
    pub hic15: Option<Hic>,
    /// HIC over windows up to 36 ms.
    pub hic36: Option<Hic>,
    /// Sagittal BrIC, `|ω|max / 56.45 rad/s`.
    pub bric: Option<f64>,
    /// Sagittal DAMAGE.
    pub damage: Option<f64>,
    /// Rowson–Duma combined concussion probability, 0–1.
    pub concussion_probability: Option<f64>,
}

/// Sample with the largest magnitude (first on ties); `None` if empty.
pub fn peak(t: &[f64], v: &[f64]) -> Option<Peak> {
    let mut best: Option<usize> = None;
    for (i, x) in v.iter().enumerate() {
        if best.is_none_or(|b| x.abs() > v[b].abs()) {
            best = Some(i);
        }
    }
    best.map(|i| Peak {
        value: v[i],
        time: t[i],
    })
}

/// HIC (MODEL.md §7): the maximum over sample pairs `t₁ < t₂` with
/// `t₂ − t₁ ≤ window` of `(t₂−t₁)·[∫a dt / (t₂−t₁)]^2.5`, `a` the resultant
/// acceleration in g, the integral by the trapezoid rule on the samples.
/// Exact over all sample pairs (O(n · samples per window)). `None` when
/// no two samples lie within `window` of each other (fewer than two
/// samples, or samples sparser than the window): HIC cannot be computed
/// from them, and 0 would read as "no injury".
pub fn hic(t: &[f64], a_g: &[f64], window: f64) -> Option<Hic> {
    hic_on(Isa::best(), t, a_g, window)
}

/// [`hic`] with its scan compiled for `isa` (the same result on each).
fn hic_on(isa: Isa, t: &[f64], a_g: &[f64], window: f64) -> Option<Hic> {
    let n = t.len().min(a_g.len());
    if n < 2 {
        return None;
    }
    let mut s = vec![0.0; n];
    for i in 1..n {
        s[i] = s[i - 1] + 0.5 * (a_g[i] + a_g[i - 1]) * (t[i] - t[i - 1]);
    }
    let limit = window * (1.0 + 1e-12);
    // end[i]: first sample beyond the window starting at i.
    let mut end = vec![0usize; n];
    let mut e = 0;
    for (i, slot) in end.iter_mut().enumerate() {
        e = e.max(i + 1);
        while e < n && t[e] - t[i] <= limit {
            e += 1;
        }
        *slot = e;
    }
    if end.iter().enumerate().all(|(i, &e)| e <= i + 1) {
        return None;
    }
    // amax[i]: max of a over [i, end[i]) (at least 0), smax[i]: max of the
    // integral s there. For any end j of a window from i, with
    // `ds = s_j − s_i ≤ dt · amax`, the candidate `ds^2.5 / dt^1.5` is at
    // most `span · amax^2.5` and at most `ds · amax^1.5 ≤ (smax − s_i) ·
    // amax^1.5`; the smaller bound lets most starts be skipped exactly (no
    // candidate is dropped that could exceed the best).
    let mut amax = sliding_max(a_g, &end);
    for v in &mut amax {
        *v = v.max(0.0);
    }
    let smax = sliding_max(&s, &end);
    // A record with no positive integral has HIC 0; its window is then the
    // record's first instant (not t = 0, which may lie outside it).
    let mut best = Hic {
        value: 0.0,
        t1: t[0],
        t2: t[0],
    };
    let scan = |i: usize, best: &mut Hic| {
        isa.run(Scan {
            s: &s,
            t: &t[..n],
            i,
            end: end[i],
            best,
        })
    };
    // Seed with the starts whose window holds the largest sample (they are
    // scanned once: the pass below skips them).
    let peak = (0..n).fold(0, |b, k| if a_g[k] > a_g[b] { k } else { b });
    let mut seeded = peak + 1;
    for i in (0..=peak).rev().take_while(|&i| end[i] > peak) {
        scan(i, &mut best);
        seeded = i;
    }
    for i in (0..seeded).chain(peak + 1..n) {
        let span = t[end[i] - 1] - t[i];
        let a15 = amax[i] * amax[i].sqrt();
        let bound = (span * amax[i] * a15).min((smax[i] - s[i]).max(0.0) * a15);
        if bound > best.value {
            scan(i, &mut best);
        }
    }
    Some(best)
}

/// The windows of [`hic`] from sample `i` to each end `j < end`, the best
/// so far updated in place.
struct Scan<'a, 'b> {
    s: &'a [f64],
    t: &'a [f64],
    i: usize,
    end: usize,
    best: &'b mut Hic,
}

/// Ends judged at once by [`Scan`]'s filter.
const LANES: usize = 8;

impl Kernel for Scan<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Scan { s, t, i, end, best } = self;
        let (si, ti) = (s[i], t[i]);
        // `ds^2.5 / dt^1.5 ≤ best` ⟸ `ds > 0` and `ds⁵ ≤ b2 dt³` with
        // `b2 = best² (1 − 1e-9)`: a filter of multiplications only, with a
        // slack far above its rounding. Ends it cannot rule out are judged
        // on their exact value, in order, so the result is the same as
        // judging every end (the first largest window).
        let cannot_win = |ds: f64, dt: f64, b2: f64| {
            let (ds2, dt2) = (ds * ds, dt * dt);
            (ds > 0.0) & (ds2 * ds2 * ds <= b2 * dt2 * dt)
        };
        let judge = |j: usize, best: &mut Hic| {
            let ds = s[j] - si;
            let dt = t[j] - ti;
            let b2 = best.value * best.value * (1.0 - 1e-9);
            if b2.is_finite() && cannot_win(ds, dt, b2) {
                return;
            }
            let ds = ds.max(0.0);
            let v = ds * ds * ds.sqrt() / (dt * dt.sqrt());
            if v > best.value {
                *best = Hic {
                    value: v,
                    t1: ti,
                    t2: t[j],
                };
            }
        };
        let mut j = i + 1;
        // Blocks of `LANES` ends first ruled out together, with no branch
        // (so in vectors: most blocks of a smooth pulse go at once), then
        // the rest one by one.
        while j + LANES <= end {
            let b2 = best.value * best.value * (1.0 - 1e-9);
            let (sb, tb) = (&s[j..j + LANES], &t[j..j + LANES]);
            let all_out = b2.is_finite()
                & sb.iter().zip(tb).fold(true, |out, (&sj, &tj)| {
                    out & cannot_win(sj - si, tj - ti, b2)
                });
            if !all_out {
                for k in j..j + LANES {
                    judge(k, best);
                }
            }
            j += LANES;
        }
        for k in j..end {
            judge(k, best);
        }
    }
}

/// `out[i] = max v[i .. end[i]]` for non-decreasing `end` with
/// `end[i] > i` (a monotone deque: O(n)).
fn sliding_max(v: &[f64], end: &[usize]) -> Vec<f64> {
    let mut out = vec![0.0; end.len()];
    // The queue is `q[head..]`: pushed at the back, popped at both ends
    // (a `VecDeque` here was a sixth of the metrics' instructions).
    let mut q: Vec<usize> = Vec::with_capacity(v.len());
    let mut head = 0;
    let mut pushed = 0;
    for (i, slot) in out.iter_mut().enumerate() {
        while pushed < end[i] {
            while q.len() > head && v[q[q.len() - 1]] <= v[pushed] {
                q.pop();
            }
            q.push(pushed);
            pushed += 1;
        }
        while head < q.len() && q[head] < i {
            head += 1;
        }
        *slot = q.get(head).map_or(f64::NEG_INFINITY, |&f| v[f]);
    }
    out
}

/// DAMAGE along one axis: `δ̈ + c δ̇ + k δ = α(t)` from rest, integrated by
/// Newmark-β (average acceleration, γ = ½, β = ¼, unconditionally stable)
/// on the samples with α linear between them; `DAMAGE = 2.9903·max|δ|`.
pub fn damage(t: &[f64], alpha: &[f64]) -> Option<f64> {
    let n = t.len().min(alpha.len());
    if n < 2 {
        return None;
    }
    let (k, c) = (DAMAGE_K, DAMAGE_C);
    let (gamma, beta) = (0.5, 0.25);
    let (mut d, mut v) = (0.0, 0.0);
    let mut a = alpha[0];
    let mut max: f64 = 0.0;
    for i in 1..n {
        let dt = t[i] - t[i - 1];
        let pred_v = v + dt * (1.0 - gamma) * a;
        let pred_d = d + dt * v + dt * dt * (0.5 - beta) * a;
        let a_new =
            (alpha[i] - c * pred_v - k * pred_d) / (1.0 + c * gamma * dt + k * beta * dt * dt);
        v = pred_v + dt * gamma * a_new;
        d = pred_d + dt * dt * beta * a_new;
        a = a_new;
        max = max.max(d.abs());
    }
    Some(DAMAGE_BETA * max)
}

/// Rowson & Duma (2013) combined probability from peak linear
/// acceleration `a_g` (g) and peak angular acceleration `alpha` (rad/s²).
pub fn concussion_probability(a_g: f64, alpha: f64) -> f64 {
    let [b0, b1, b2, b3] = CP_COEFFS;
    1.0 / (1.0 + (-(b0 + b1 * a_g + b2 * alpha + b3 * a_g * alpha)).exp())
}

/// All metrics whose inputs are given: `omega` (rad/s), `alpha`
/// (rad/s²), `lin` (resultant linear acceleration, m/s²) at times `t` (s).
pub fn kinematic_metrics(
    t: &[f64],
    omega: Option<&[f64]>,
    alpha: Option<&[f64]>,
    lin: Option<&[f64]>,
) -> Metrics {
    let mut m = Metrics::default();
    if let Some(w) = omega {
        m.peak_angular_velocity = peak(t, w);
        m.bric = m
            .peak_angular_velocity
            .map(|p| p.value.abs() / BRIC_OMEGA_CRIT);
    }
    if let Some(a) = alpha {
        m.peak_angular_acceleration = peak(t, a);
        m.damage = damage(t, a);
    }
    if let Some(l) = lin {
        m.peak_linear_acceleration = peak(t, l).map(|p| Peak {
            value: p.value.abs(),
            time: p.time,
        });
        let g: Vec<f64> = l.iter().map(|x| x.abs() / G0).collect();
        m.hic15 = hic(t, &g, 0.015);
        m.hic36 = hic(t, &g, 0.036);
    }
    if let (Some(pa), Some(pl)) = (m.peak_angular_acceleration, m.peak_linear_acceleration) {
        m.concussion_probability = Some(concussion_probability(pl.value / G0, pa.value.abs()));
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples sparser than the window hold no window to integrate over:
    /// no HIC, not a HIC of 0. One pair exactly at the window's width is
    /// a window.
    #[test]
    fn hic_needs_two_samples_within_the_window() {
        let a = [0.0, 80.0, 80.0, 0.0];
        let sparse = [0.0, 0.02, 0.04, 0.06];
        assert_eq!(hic(&sparse, &a, 0.015), None);
        assert!(hic(&sparse, &a, 0.036).is_some_and(|h| h.value > 0.0));
        let at_width = [0.0, 0.015, 0.03, 0.045];
        let h = hic(&at_width, &a, 0.015).unwrap();
        // The trapezoid over [0.015, 0.03] at 80 g: 0.015 · 80^2.5.
        assert!((h.value - 0.015 * 80f64.powf(2.5)).abs() < 1e-9 * h.value);
        assert_eq!((h.t1, h.t2), (0.015, 0.03));
        assert_eq!(hic(&[0.0], &[80.0], 0.015), None);
        // No acceleration: HIC 0, at the record's first instant.
        let late = [1.0, 1.001, 1.002];
        let h = hic(&late, &[0.0; 3], 0.015).unwrap();
        assert_eq!((h.value, h.t1, h.t2), (0.0, 1.0, 1.0));
    }

    /// A rectangular pulse of `A` g lasting `D ≤ window`: HIC = D·A^2.5.
    #[test]
    fn hic_of_a_rectangular_pulse_is_closed_form() {
        let dt = 1e-4;
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * dt).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|&x| if (0.05..0.06).contains(&x) { 80.0 } else { 0.0 })
            .collect();
        let h = hic(&t, &a, 0.015).unwrap();
        // The trapezoid ramps at the pulse edges (one sample each) make the
        // sampled pulse a trapezoid: compare with its exact maximum.
        let expected = 0.01 * 80f64.powf(2.5);
        assert!(
            (h.value - expected).abs() / expected < 0.02,
            "{} vs {expected}",
            h.value
        );
    }

    /// Against brute force on a smooth half-sine pulse: the same maximum
    /// from an independent O(n²) search with `powf`.
    #[test]
    fn hic_matches_brute_force_on_a_half_sine() {
        let dt = 2e-4;
        let t: Vec<f64> = (0..600).map(|i| i as f64 * dt).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|&x| {
                if x < 0.03 {
                    120.0 * (std::f64::consts::PI * x / 0.03).sin()
                } else {
                    0.0
                }
            })
            .collect();
        for w in [0.015, 0.036] {
            let h = hic(&t, &a, w).unwrap();
            let mut best: f64 = 0.0;
            for i in 0..t.len() {
                for j in i + 1..t.len() {
                    let d = t[j] - t[i];
                    if d > w + 1e-12 {
                        continue;
                    }
                    let integral: f64 = (i..j).map(|k| 0.5 * (a[k] + a[k + 1]) * dt).sum();
                    best = best.max(d * (integral / d).powf(2.5));
                }
            }
            assert!(
                (h.value - best).abs() <= 1e-9 * best,
                "{} vs {best}",
                h.value
            );
        }
    }

    /// The blocked, filtered scan finds the very window (value, start and
    /// end to the bit) of judging every window's exact value, on each
    /// instruction set the processor has, on rough signals.
    #[test]
    fn hic_blocks_and_filters_change_nothing() {
        for seed in 1..=6u64 {
            let mut rng = crate::testkit::Xorshift::new(seed);
            let mut u = || rng.uniform();
            let t: Vec<f64> = (0..700).map(|i| i as f64 * 1e-4 + 3e-5 * u()).collect();
            let a: Vec<f64> = t
                .iter()
                .map(|&x| 120.0 * (-((x - 0.03) / 0.01f64).powi(2)).exp() + 20.0 * (u() - 0.3))
                .collect();
            let mut s = vec![0.0; t.len()];
            for i in 1..t.len() {
                s[i] = s[i - 1] + 0.5 * (a[i] + a[i - 1]) * (t[i] - t[i - 1]);
            }
            for w in [0.015, 0.036] {
                let mut want = Hic::default();
                for i in 0..t.len() {
                    for j in i + 1..t.len() {
                        let dt = t[j] - t[i];
                        if dt > w * (1.0 + 1e-12) {
                            break;
                        }
                        let ds = (s[j] - s[i]).max(0.0);
                        let v = ds * ds * ds.sqrt() / (dt * dt.sqrt());
                        if v > want.value {
                            want = Hic {
                                value: v,
                                t1: t[i],
                                t2: t[j],
                            };
                        }
                    }
                }
                assert!(want.value > 0.0);
                for isa in Isa::ALL.into_iter().filter(|l| l.available()) {
                    assert_eq!(hic_on(isa, &t, &a, w), Some(want), "{isa:?} seed {seed}");
                }
            }
        }
    }

    /// The pruned search against brute force on rough signals (two pulses,
    /// noise, negative samples, uneven sampling), where a bound that is
    /// not a true bound would skip the best start.
    #[test]
    fn hic_pruning_loses_nothing_on_rough_signals() {
        for seed in 1..=12u64 {
            let mut rng = crate::testkit::Xorshift::new(seed);
            let mut u = || rng.uniform();
            let mut t = vec![0.0];
            for _ in 1..400 {
                let last = *t.last().unwrap();
                t.push(last + 1e-4 * (0.5 + u()));
            }
            let a: Vec<f64> = t
                .iter()
                .map(|&s| {
                    let bump = |c: f64, w: f64, h: f64| h * (-((s - c) / w).powi(2)).exp();
                    bump(0.01, 0.003, 90.0)
                        + bump(0.025, 0.001, 60.0 + 40.0 * u())
                        + 30.0 * (u() - 0.4)
                })
                .collect();
            for w in [0.015, 0.036] {
                let h = hic(&t, &a, w).unwrap();
                let mut best: f64 = 0.0;
                for i in 0..t.len() {
                    let mut integral = 0.0;
                    for j in i + 1..t.len() {
                        integral += 0.5 * (a[j - 1] + a[j]) * (t[j] - t[j - 1]);
                        let d = t[j] - t[i];
                        if d > w * (1.0 + 1e-12) {
                            break;
                        }
                        if integral > 0.0 {
                            best = best.max(d * (integral / d).powf(2.5));
                        }
                    }
                }
                assert!(
                    (h.value - best).abs() <= 1e-9 * best,
                    "seed {seed}, window {w}: {} vs {best}",
                    h.value
                );
            }
        }
    }

    #[test]
    fn bric_and_probability() {
        let t = [0.0, 0.001, 0.002];
        let m = kinematic_metrics(
            &t,
            Some(&[0.0, -56.45, 10.0]),
            Some(&[0.0, 5000.0, 0.0]),
            Some(&[0.0, 981.0, 0.0]),
        );
        assert!((m.bric.unwrap() - 1.0).abs() < 1e-15);
        let cp = m.concussion_probability.unwrap();
        let x = -10.2 + 0.0433 * (981.0 / G0) + 0.000873 * 5000.0 - 9.2e-7 * (981.0 / G0) * 5000.0;
        assert!((cp - 1.0 / (1.0 + (-x).exp())).abs() < 1e-15);
        assert!(kinematic_metrics(&t, None, None, None).damage.is_none());
    }
}
