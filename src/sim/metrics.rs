//! Kinematic injury metrics of sagittal head motion (MODEL.md §7).

use super::isa::{Isa, Kernel};

/// Standard gravity, m/s², for accelerations in g (ISO 80000-3).
pub const G0: f64 = 9.80665;

/// BrIC critical sagittal angular velocity (Takhounts et al. 2013,
/// `ω_ycr`), rad/s.
pub const BRIC_OMEGA_CRIT: f64 = 56.45;

/// DAMAGE oscillator stiffness (Gabler, Crandall & Panzer, Ann. Biomed.
/// Eng. 47:1971–1981, 2019; online 2018), s⁻².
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

/// Sample with the largest magnitude (first on ties); `None` if empty or
/// if a sample is not finite (there is then no largest).
pub fn peak(t: &[f64], v: &[f64]) -> Option<Peak> {
    if !v.iter().all(|x| x.is_finite()) {
        return None;
    }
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
/// Exact over all sample pairs: bounds rule out most starts, and block
/// hulls ([`Hulls`]) most ends of a rough record's, but a record can
/// defeat both (a sawtooth of 32-sample teeth) and make it judge every
/// one of the [`hic_pairs`] pairs, 0.4–1 ns each on one core (a quiet
/// machine and a loaded one: [`MAX_HIC_PAIRS`]); a request
/// is held to [`MAX_HIC_PAIRS`]. `None` when no two samples lie within
/// `window` of each other (fewer than two samples, or samples sparser
/// than the window): HIC cannot be computed from them, and 0 would read
/// as "no injury"; `None` too when a sample is not finite. On exact ties
/// between windows (a flat plateau) the value is the same whichever is
/// reported; the window is the one the scan's order meets first.
pub fn hic(t: &[f64], a_g: &[f64], window: f64) -> Option<Hic> {
    hic_on(Isa::best(), Hulling::Worthwhile, t, a_g, window)
}

/// [`hic`] over each of `windows`, the record checked, scaled and
/// integrated once for all of them (HIC15 and HIC36: `[0.015, 0.036]`);
/// each result is [`hic`]'s for its window.
pub fn hics<const N: usize>(t: &[f64], a_g: &[f64], windows: [f64; N]) -> [Option<Hic>; N] {
    never_stopped(hics_until(t, a_g, windows, &|| false))
}

/// A computation ended early because its `stop` held (the request that
/// asked for it was abandoned).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stopped;

/// The result of a computation whose `stop` never holds.
pub(crate) fn never_stopped<T>(r: Result<T, Stopped>) -> T {
    r.unwrap_or_else(|Stopped| unreachable!("stopped by a stop that never holds"))
}

/// [`hics`], ending early with [`Stopped`] once `stop()` holds: it is
/// asked before the first start is scanned and every [`STOP_POLL_STARTS`]
/// starts after (a worst-case search, [`MAX_HIC_PAIRS`] pairs of it,
/// takes about a second; one poll interval, a few milliseconds).
pub fn hics_until<const N: usize>(
    t: &[f64],
    a_g: &[f64],
    windows: [f64; N],
    stop: &dyn Fn() -> bool,
) -> Result<[Option<Hic>; N], Stopped> {
    hics_on(Hulling::Worthwhile, t, a_g, windows, stop)
}

/// [`hics`] without the block hulls ([`Hulls`]): the same result, for
/// the `metrics` benchmark's comparison only.
#[doc(hidden)]
pub fn hics_without_hulls<const N: usize>(
    t: &[f64],
    a_g: &[f64],
    windows: [f64; N],
) -> [Option<Hic>; N] {
    never_stopped(hics_on(Hulling::Never, t, a_g, windows, &|| false))
}

/// [`hics_until`] with the hulls used as `hulling` says.
fn hics_on<const N: usize>(
    hulling: Hulling,
    t: &[f64],
    a_g: &[f64],
    windows: [f64; N],
    stop: &dyn Fn() -> bool,
) -> Result<[Option<Hic>; N], Stopped> {
    let mut out = [None; N];
    if let Some(record) = HicRecord::new(t, a_g, hulling) {
        for (o, w) in out.iter_mut().zip(windows) {
            *o = record.search(Isa::best(), w, stop)?;
        }
    }
    Ok(out)
}

/// Starts of HIC's search between two polls of its `stop`
/// ([`hics_until`]). A start judges at most the samples of one window:
/// at [`MAX_HIC_PAIRS`], at most ≈ 77 000 (a record wholly inside 36 ms),
/// so 64 starts are at most ≈ 5·10⁶ pairs, a few milliseconds.
pub const STOP_POLL_STARTS: usize = 64;

/// The most pairs of samples within HIC36's 36 ms window of each other
/// ([`hic_pairs`]) a request may have HIC judge. HIC15 and HIC36 together
/// judge at most 1.42 times as many (HIC15's windows hold 15/36 of
/// HIC36's pairs). On 1 000 000 samples at 83 kHz, just inside this bound
/// (4.23·10⁹ pairs of both), `cargo bench --bench metrics` measured, in
/// this machine's slowest hour yet (2026-12-24, paired runs): a spike
/// train 0.79–1.10 s, and a sawtooth of 32-sample teeth, the worst record
/// found (none was built to defeat the bound below), 1.17–1.18 s. Before
/// the block bound over ends (`END_BLOCK`), which rules most of their
/// ends out at once, the same records took 4.6–5.2 s and 18.3–18.4 s
/// (4.3 ns a pair: the sawtooth had every end filtered), in the same
/// runs; on a quiet machine 0.57 s and 1.65 s (2026-12-21; the new search
/// has no quiet figure yet). A block the bound cannot rule out is
/// filtered as before, after one more test, so no record costs more than
/// that search plus one test per 32 ends: inside the 60 s
/// `--request-timeout-s` either way. A laboratory record fits with room:
/// 1 000 000 samples (the default `--max-samples`) at up to 83 kHz, 10 s
/// at NHTSA's 10 kHz many times over.
pub const MAX_HIC_PAIRS: u64 = 3_000_000_000;

/// The pairs of samples `t₁ < t₂` with `t₂ − t₁ ≤ window` that [`hic`]
/// may judge (O(n), no allocation).
pub fn hic_pairs(t: &[f64], window: f64) -> u64 {
    hic_pairs_of(t.len(), |i| t[i], window)
}

/// [`hic_pairs`] of the `n` increasing times `time(0) … time(n − 1)`
/// (a simulation's samples before they exist).
pub fn hic_pairs_of(n: usize, time: impl Fn(usize) -> f64, window: f64) -> u64 {
    let mut pairs = 0u64;
    window_ends(n, time, window, |i, end| pairs += (end - i - 1) as u64);
    pairs
}

/// `each(i, end)` for every sample `i`, `end` the first sample beyond the
/// window starting at `i` (`> i`; non-decreasing).
fn window_ends(
    n: usize,
    time: impl Fn(usize) -> f64,
    window: f64,
    mut each: impl FnMut(usize, usize),
) {
    let limit = window * (1.0 + 1e-12);
    let mut e = 0;
    for i in 0..n {
        e = e.max(i + 1);
        let ti = time(i);
        while e < n && time(e) - ti <= limit {
            e += 1;
        }
        each(i, e);
    }
}

/// Whether [`hic_on`] prunes with [`Hulls`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hulling {
    Never,
    /// Where a sample of them says they pay ([`Hulls::worthwhile`]).
    Worthwhile,
    /// Wherever they may (tests: every record exercises them).
    Always,
}

/// [`hic`] with its scan compiled for `isa` (the same result on each), and
/// the block hulls used or not (the same result either way).
fn hic_on(isa: Isa, hulls: Hulling, t: &[f64], a_g: &[f64], window: f64) -> Option<Hic> {
    never_stopped(
        HicRecord::new(t, a_g, hulls).map_or(Ok(None), |r| r.search(isa, window, &|| false)),
    )
}

/// A record prepared once for HIC's search over any window: checked,
/// scaled and integrated (HIC15 and HIC36 share it).
struct HicRecord<'a> {
    t: &'a [f64],
    a_g: &'a [f64],
    /// The search runs on `a · 4^-m` (`c = 4^-m`), see [`HicRecord::new`].
    m: i32,
    c: f64,
    /// The trapezoid integral of the scaled `a` from `t[0]`.
    s: Vec<f64>,
    /// Times strictly increasing (the public `hic` checks no order).
    increasing: bool,
    /// `s` non-decreasing: times increasing and no sample negative (the
    /// service's magnitudes), so the largest `s` over a window is its
    /// last (adding a non-negative number never lowers a float).
    monotone: bool,
    /// The first largest sample.
    peak: usize,
    hulling: Hulling,
    /// The block hulls of `(t, s)`, built at the first window wide
    /// enough to use them ([`Hulls::worthwhile`]'s answer kept either way).
    hulls: std::cell::OnceCell<Option<Hulls>>,
}

impl<'a> HicRecord<'a> {
    /// `None` with fewer than two samples or one not finite.
    fn new(t: &'a [f64], a_g: &'a [f64], hulling: Hulling) -> Option<Self> {
        let n = t.len().min(a_g.len());
        let (t, a_g) = (&t[..n], &a_g[..n]);
        if n < 2 || !a_g.iter().chain(t).all(|x| x.is_finite()) {
            return None;
        }
        // HIC is homogeneous: `a` times `c` scales every candidate by
        // `c^2.5`. The search runs on `a` scaled by a power of four that
        // brings its largest positive sample into [1, 4) (but its largest
        // magnitude no higher than 4^100, so the integral stays finite),
        // so the filter's fifth powers of the integral stay in range
        // (unscaled, they underflowed for accelerations ≈ 1e-62 g·s:
        // windows were then misjudged, and below ≈ 2e-65 all ruled out,
        // HIC 0). A power of four scales each candidate by an exact power
        // of two, `2^(5m)`, so while every value stays a normal number the
        // window and value are those of the unscaled search to the bit.
        let (positive, magnitude, least) = a_g
            .iter()
            .fold((0.0f64, 0.0f64, f64::INFINITY), |(p, m, l), x| {
                (p.max(*x), m.max(x.abs()), l.min(*x))
            });
        let m = four_power(positive).max(four_power(magnitude) - 100);
        let c = scale2(1.0, -2 * m);
        let mut s = vec![0.0; n];
        for i in 1..n {
            s[i] = s[i - 1] + 0.5 * (c * a_g[i] + c * a_g[i - 1]) * (t[i] - t[i - 1]);
        }
        let increasing = t.windows(2).all(|w| w[1] > w[0]);
        // The first largest sample (its windows seed the search).
        let peak = (0..n).fold(0, |b, k| if a_g[k] > a_g[b] { k } else { b });
        Some(HicRecord {
            t,
            a_g,
            m,
            c,
            s,
            increasing,
            monotone: increasing && least >= 0.0,
            peak,
            hulling,
            hulls: std::cell::OnceCell::new(),
        })
    }

    /// HIC over windows up to `window`; `None` when no two samples lie
    /// within it. [`Stopped`] once `stop()` holds (polled every
    /// [`STOP_POLL_STARTS`] starts).
    fn search(
        &self,
        isa: Isa,
        window: f64,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<Hic>, Stopped> {
        self.search_with(isa, window, self.hulling, stop)
    }

    /// [`HicRecord::search`] with the hulls used as `hulling` says
    /// (`Never`, or the record's own).
    fn search_with(
        &self,
        isa: Isa,
        window: f64,
        hulling: Hulling,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<Hic>, Stopped> {
        let HicRecord { t, a_g, c, .. } = *self;
        let s = &self.s[..];
        let n = t.len();
        // end[i]: first sample beyond the window starting at i; with the
        // widest window's count of samples.
        let mut end = vec![0usize; n];
        let mut widest = 0;
        window_ends(
            n,
            |i| t[i],
            window,
            |i, e| {
                end[i] = e;
                widest = widest.max(e - i);
            },
        );
        if widest < 2 {
            return Ok(None);
        }
        // amax[i]: max of a over [i, end[i]) (at least 0, scaled below),
        // smax[i]: max of the integral s there (its last value where `s`
        // is monotone). For any end j of a window from i, with
        // `ds = s_j − s_i ≤ dt · amax`, the candidate `ds^2.5 / dt^1.5` is
        // at most `span · amax^2.5` and at most `ds · amax^1.5 ≤ (smax −
        // s_i) · amax^1.5`; the smaller bound lets most starts be skipped
        // exactly (no candidate is dropped that could exceed the best).
        let amax = sliding_max(a_g, &end);
        let smax = (!self.monotone).then(|| sliding_max(s, &end));
        // A record with no positive integral has HIC 0; its window is then
        // the record's first instant (not t = 0, which may lie outside it).
        let mut best = Hic {
            value: 0.0,
            t1: t[0],
            t2: t[0],
        };
        // Hulls only where a window spans four blocks or more (at 2 kHz,
        // HIC36's 73 samples, they cost more than they save). The hulls'
        // drop test holds for increasing times only (found by review: a
        // lost maximum).
        let hulls = (hulling != Hulling::Never && self.increasing && widest >= 4 * HULL_BLOCK)
            .then(|| {
                self.hulls
                    .get_or_init(|| Hulls::worthwhile(s, t, self.hulling == Hulling::Always))
                    .as_ref()
            })
            .flatten();
        // The ends of the window from `i`: the blocks wholly inside it by
        // their hulls' vertices, the ends outside those blocks one by one.
        let monotone = self.monotone;
        let scan = |i: usize, best: &mut Hic| {
            let (si, ti) = (s[i], t[i]);
            let run = |s: &[f64], t: &[f64], best: &mut Hic| {
                isa.run(Scan {
                    si,
                    ti,
                    s,
                    t,
                    best,
                    monotone,
                })
            };
            let Some(hulls) = hulls else {
                run(&s[i + 1..end[i]], &t[i + 1..end[i]], best);
                return;
            };
            let (first, last) = (i / HULL_BLOCK + 1, end[i] / HULL_BLOCK);
            let (a, b) = (first * HULL_BLOCK, last * HULL_BLOCK);
            // The hulls where they save three quarters of the ends (a
            // smooth record's concave stretches keep every point: three
            // scans there cost more than one).
            let vertices = hulls.start[first.min(last)]..hulls.start[last];
            // (Only evaluated for `first < last`, where `a ≤ b ≤ end[i]`.)
            let pruned = || (a - i - 1) + vertices.len() + (end[i] - b);
            if first >= last || 4 * pruned() > end[i] - i - 1 {
                run(&s[i + 1..end[i]], &t[i + 1..end[i]], best);
                return;
            }
            run(&s[i + 1..a], &t[i + 1..a], best);
            run(&hulls.s[vertices.clone()], &hulls.t[vertices], best);
            run(&s[b..end[i]], &t[b..end[i]], best);
        };
        // Seed with the starts whose window holds the largest sample (they
        // are scanned once: the pass below skips them).
        let peak = self.peak;
        let mut seeded = peak + 1;
        let poll = |k: usize| {
            if k.is_multiple_of(STOP_POLL_STARTS) && stop() {
                Err(Stopped)
            } else {
                Ok(())
            }
        };
        for (k, i) in (0..=peak).rev().take_while(|&i| end[i] > peak).enumerate() {
            poll(k)?;
            scan(i, &mut best);
            seeded = i;
        }
        for (k, i) in (0..seeded).chain(peak + 1..n).enumerate() {
            poll(k)?;
            let e = end[i];
            let span = t[e - 1] - t[i];
            let top = smax.as_ref().map_or(s[e - 1], |smax| smax[i]);
            let am = (c * amax[i]).max(0.0);
            let a15 = am * am.sqrt();
            let bound = (span * am * a15).min((top - s[i]).max(0.0) * a15);
            if bound > best.value {
                scan(i, &mut best);
            }
        }
        // The hulls' margin holds where candidates are computed to full
        // precision: a subnormal or overflowing best is found again without
        // them (found by review before the scaling above, which now keeps
        // such records in range: HIC ≈ 4e-321 of accelerations ≈ 1e-129 g
        // moved its window).
        if hulls.is_some() && !(best.value.is_finite() && best.value >= 1e-290) {
            return self.search_with(isa, window, Hulling::Never, stop);
        }
        best.value = scale2(best.value, 5 * self.m);
        Ok(Some(best))
    }
}

/// The `m` with `x / 4^m` in [1, 4) for `x > 0` (up to `log2`'s
/// rounding at a power of four: any power of four scales exactly), 0 for
/// 0, within ±400 (beyond, only for accelerations past 1e240 g or below
/// 1e-240 g, the scaled record is merely nearer the range).
fn four_power(x: f64) -> i32 {
    if x > 0.0 {
        ((x.log2() / 2.0).floor() as i32).clamp(-400, 400)
    } else {
        0
    }
}

/// `x · 2^k` for `|k| ≤ 2000`, exact wherever the result is a normal
/// number, in two factors (`2^k` alone is not a float beyond ±1023).
fn scale2(x: f64, k: i32) -> f64 {
    // The float `2^k` for |k| ≤ 1000, from its bits.
    let p = |k: i32| f64::from_bits(((1023 + k) as u64) << 52);
    x * p(k / 2) * p(k - k / 2)
}

/// Ends per block of [`Hulls`].
const HULL_BLOCK: usize = 32;

/// The upper convex hull of each block of [`HULL_BLOCK`] consecutive
/// points `(tⱼ, sⱼ)` (the integral against time), its vertices' `s` and
/// `t` laid end to end in block order.
///
/// For a start `i`, HIC's candidate `max(Δs, 0)^2.5 / Δt^1.5` is a
/// quasi-convex function of the end `(Δt, Δs)` (its sublevel sets
/// `Δs ≤ c Δt^0.6` are convex), nondecreasing in `Δs`: over a block
/// wholly inside the window, no end beats the best of the block's upper
/// hull's vertices (a point below the hull is below a point of one of its
/// edges, which is no better than that edge's better end). A point is
/// dropped only when it lies below the hull by more than `1e-9` of the
/// record's largest `|s|`, so a dropped end is worse than a kept one by
/// ≥ 1.25·10⁻⁹ of its value, far beyond the rounding of either: the
/// maximum found, and which window attains it first, stay those of
/// judging every end. A rough record's block (a random walk) keeps a few
/// of its 32 points, so most starts judge a fraction of their ends.
struct Hulls {
    s: Vec<f64>,
    t: Vec<f64>,
    /// `start[b]..start[b + 1]`: block `b`'s vertices.
    start: Vec<usize>,
}

impl Hulls {
    /// The block hulls of `(t, s)`, or `None` when a sample of them (every
    /// eighth block) keeps over a quarter of its points: a smooth
    /// record's, whose concave stretches keep every point, where building
    /// them (≈ 4 ns a point) costs more than they save. The result is the
    /// same either way; only the time differs.
    fn worthwhile(s: &[f64], t: &[f64], always: bool) -> Option<Self> {
        let margin = 1e-9 * s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let n = s.len();
        let mut sample = Hulls::with_capacity(n / 8 + HULL_BLOCK);
        let mut points = 0;
        for block in (0..n).step_by(8 * HULL_BLOCK) {
            sample.push(s, t, block, margin);
            points += (n - block).min(HULL_BLOCK);
        }
        if !always && 4 * sample.s.len() > points {
            return None;
        }
        let mut hulls = Hulls::with_capacity(n);
        for block in (0..n).step_by(HULL_BLOCK) {
            hulls.push(s, t, block, margin);
        }
        hulls.start.push(hulls.s.len());
        Some(hulls)
    }

    fn with_capacity(n: usize) -> Self {
        Hulls {
            s: Vec::with_capacity(n),
            t: Vec::with_capacity(n),
            start: Vec::with_capacity(n / HULL_BLOCK + 2),
        }
    }

    /// Append the hull of the block from `block`.
    fn push(&mut self, s: &[f64], t: &[f64], block: usize, margin: f64) {
        let first = self.s.len();
        self.start.push(first);
        for j in block..(block + HULL_BLOCK).min(s.len()) {
            // Drop the last vertex while it lies below the chord from the
            // one before it to `j` by more than the margin:
            // `chord(t₁) − s₁ > margin`, multiplied out by `t[j] − t₀ > 0`
            // (no division in the loop).
            while self.s.len() >= first + 2 {
                let k = self.s.len();
                let (t0, s0) = (self.t[k - 2], self.s[k - 2]);
                let (t1, s1) = (self.t[k - 1], self.s[k - 1]);
                let dt = t[j] - t0;
                if (s[j] - s0) * (t1 - t0) - (s1 - s0) * dt > margin * dt {
                    self.s.pop();
                    self.t.pop();
                } else {
                    break;
                }
            }
            self.s.push(s[j]);
            self.t.push(t[j]);
        }
    }
}

/// The windows of [`hic`] from the start `(ti, si)` to each end
/// `(t[k], s[k])` in order, the best so far updated in place.
struct Scan<'a, 'b> {
    si: f64,
    ti: f64,
    s: &'a [f64],
    t: &'a [f64],
    best: &'b mut Hic,
    /// `s` non-decreasing and `t` increasing, so a block of ends is ruled
    /// out by its last integral against its first time ([`END_BLOCK`]).
    monotone: bool,
}

/// Ends judged at once by [`Scan`]'s filter.
const LANES: usize = 8;

/// Ends ruled out together by [`Scan`]'s block bound on a monotone
/// record: four groups of [`LANES`].
const END_BLOCK: usize = 4 * LANES;

#[cfg(test)]
thread_local! {
    /// Blocks of ends [`Scan`] tested at their corner, and of them
    /// scanned end by end (not ruled out), on this thread: tests only, to
    /// show the block bound is exercised (a bound that never rules out,
    /// or whose verdict is ignored, is slower, not wrong, so no result
    /// test would catch it).
    static BLOCKS: std::cell::Cell<(u64, u64)> = const { std::cell::Cell::new((0, 0)) };
}

/// The least `b2 dt³` at which [`Scan`]'s filter rules ends out:
/// `2^31` times the least normal number, so a fifth power computed
/// through subnormals (off by at most a few least normals) is far below
/// it, and below it judging is exact.
const FILTER_FLOOR: f64 = f64::MIN_POSITIVE * 2_147_483_648.0;

impl Kernel for Scan<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Scan {
            si,
            ti,
            s,
            t,
            best,
            monotone,
        } = self;
        let end = s.len().min(t.len());
        // `ds^2.5 / dt^1.5 ≤ best` ⟸ `ds > 0` and `ds⁵ ≤ b2 dt³` with
        // `b2 = best² (1 − 1e-9)`: a filter of multiplications only, with a
        // slack far above its rounding. Ends it cannot rule out are judged
        // on their exact value, in order, so the result is the same as
        // judging every end (this start's first largest window).
        // Only where `b2 dt³` is a normal number far above the subnormal
        // range (and `b2` normal: callers check): a fifth power that
        // underflows is then truly below it, and one that overflows is
        // not (found by review: at `dt` = 1e-70 s, `ds⁵` and `b2 dt³`
        // both flushed to 0, and over windows of 1e63 s both overflowed,
        // `inf ≤ inf`, and ruled the best window out; the scaling of `a`
        // helps neither).
        // (`&`, not `contains`' `&&`: no branch, so the lanes vectorise.)
        #[allow(clippy::manual_range_contains)]
        let cannot_win = |ds: f64, dt: f64, b2: f64| {
            let (ds2, dt2) = (ds * ds, dt * dt);
            let rhs = b2 * dt2 * dt;
            (ds > 0.0) & (ds2 * ds2 * ds <= rhs) & (rhs >= FILTER_FLOOR) & (rhs <= f64::MAX)
        };
        // The filter's `b2` for the best so far (one slack for every test:
        // the exactness argument needs the same one in each).
        let slack = |best: &Hic| best.value * best.value * (1.0 - 1e-9);
        let judge = |j: usize, best: &mut Hic| {
            let ds = s[j] - si;
            let dt = t[j] - ti;
            let b2 = slack(best);
            if b2.is_normal() && cannot_win(ds, dt, b2) {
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
        // Groups of `LANES` ends first ruled out together, with no branch
        // (so in vectors: most groups of a smooth pulse go at once), then
        // the rest one by one.
        let group = |j: usize, best: &mut Hic| {
            let b2 = slack(best);
            let (sb, tb) = (&s[j..j + LANES], &t[j..j + LANES]);
            let all_out = b2.is_normal()
                & sb.iter().zip(tb).fold(true, |out, (&sj, &tj)| {
                    out & cannot_win(sj - si, tj - ti, b2)
                });
            if !all_out {
                for k in j..j + LANES {
                    judge(k, best);
                }
            }
        };
        let mut j = 0;
        // On a monotone record, first whole blocks of `END_BLOCK` ends,
        // each ruled out at once where its corner cannot win: the block's
        // last integral against its first time. Every end `k` of the block
        // has `s[k] − si ≤ s[last] − si` and `t[k] − ti ≥ t[first] − ti`
        // (rounding is monotone, so the computed differences too), and the
        // candidate grows with `Δs` and falls with `Δt`: its exact value
        // is at most the corner's, which the filter puts below
        // `best·(1 − 5e-10)`, far beyond the few ulps of computing it. So
        // no end of the block could have replaced the best (only a larger
        // value does), and the result is that of judging every end.
        if monotone {
            while j + END_BLOCK <= end {
                let b2 = slack(best);
                let out = b2.is_normal() && cannot_win(s[j + END_BLOCK - 1] - si, t[j] - ti, b2);
                #[cfg(test)]
                BLOCKS.with(|c| c.set((c.get().0 + 1, c.get().1)));
                if !out {
                    #[cfg(test)]
                    BLOCKS.with(|c| c.set((c.get().0, c.get().1 + 1)));
                    for g in (j..j + END_BLOCK).step_by(LANES) {
                        group(g, best);
                    }
                }
                j += END_BLOCK;
            }
        }
        while j + LANES <= end {
            group(j, best);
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

/// DAMAGE along one axis: `δ̈ + c δ̇ + k δ = α(t)` from rest with `α`
/// linear between the samples, `DAMAGE = 2.9903·max|δ|`. Each interval is
/// stepped exactly (the oscillator is linear: a ramp's particular solution
/// plus the decaying free motion, [`Oscillator`]), and `max|δ|` is taken
/// over the whole motion: at the samples and at every turning point
/// (`δ̇ = 0`) between two, however far apart they are ([`scan`]). So it
/// is the same however coarsely a piecewise-linear `α` is sampled; the
/// UVA reference code's Newmark-β (average acceleration) at the samples
/// converges to it (on its own example trace, sagittal axis, 0.216 574
/// against 0.216 579 1 here, which SciPy's DOP853 at rtol 1e-12 gives to
/// 1e-12: `tests/damage.rs`). Intervals with `ωh ≤ 1e-3` ([`SERIES_BELOW`]) are stepped
/// by their Taylor series ([`Series`]) instead, which stays exact as `h`
/// shrinks. `None` with fewer than two samples, one not finite, times
/// not strictly increasing, or a motion that overflows.
pub fn damage(t: &[f64], alpha: &[f64]) -> Option<f64> {
    let n = t.len().min(alpha.len());
    if n < 2
        || !t[..n].iter().chain(&alpha[..n]).all(|x| x.is_finite())
        || t[..n].windows(2).any(|w| w[1] <= w[0])
    {
        return None;
    }
    let osc = Oscillator::new(DAMAGE_K, DAMAGE_C);
    let (mut d, mut v) = (0.0, 0.0);
    let mut max: f64 = 0.0;
    // The last interval's free motion, reused while the step is the same
    // to within the times' own rounding (a grid `i/rate`'s steps differ in
    // their last bits; recomputed each, it cost 130 µs of 3001 samples).
    let mut free: Option<(f64, [f64; 4])> = None;
    for i in 1..n {
        let h = t[i] - t[i - 1];
        let (f0, f1) = (alpha[i - 1], alpha[i]);
        let visit = &mut |x: f64| max = max.max(x.abs());
        let (d1, v1) = if osc.omega * h <= SERIES_BELOW {
            let series = Series::new(&osc, h, d, v, f0, f1);
            let (d1, v1) = series.end();
            let ends = osc.ends(f0, f1, d, v, d1, v1)?;
            scan(&series, h, h, osc.half_period, ends, visit);
            (d1, v1)
        } else {
            let rounding = 4.0 * f64::EPSILON * t[i].abs().max(t[i - 1].abs());
            let phi = match free {
                Some((last, phi)) if (last - h).abs() <= rounding => phi,
                _ => {
                    let phi = osc.transition(h);
                    free = Some((h, phi));
                    phi
                }
            };
            let ramp = osc.ramp(f0, (f1 - f0) / h);
            let (d1, v1) = ramp.step(&phi, h, d, v);
            let ends = osc.ends(f0, f1, d, v, d1, v1)?;
            if !quiet(h, osc.half_period, ends) {
                let span = h.min(DECAYED / osc.sigma);
                scan(
                    &ramp.motion(&osc, d, v),
                    h,
                    span,
                    osc.half_period,
                    ends,
                    visit,
                );
            }
            (d1, v1)
        };
        (d, v) = (d1, v1);
        max = max.max(d.abs());
    }
    Some(DAMAGE_BETA * max)
}

/// The free motion's decay beyond which [`scan`] stops
/// looking for turning points: after `40/σ` (0.58 s for DAMAGE) it is
/// `e⁻⁴⁰ ≈ 4·10⁻¹⁸` of what it was, and `δ` is its monotone ramp to
/// within that.
const DECAYED: f64 = 40.0;

/// The damped oscillator `δ̈ + c δ̇ + k δ = f(t)`, underdamped
/// (`c² < 4k`, as DAMAGE's is: ζ ≈ 0.45).
#[derive(Debug, Clone, Copy)]
struct Oscillator {
    k: f64,
    c: f64,
    /// Decay rate `c/2`, s⁻¹.
    sigma: f64,
    /// Damped angular frequency `√(k − σ²)`, rad/s.
    omega: f64,
    /// `π/ω`, s: the spacing of the free motion's (and so of `δ̈`'s)
    /// zeros.
    half_period: f64,
}

/// The oscillator's response to a ramp `f = f₀ + r τ` over one interval:
/// the particular solution `δ_p = a + b τ` and the free motion about it.
#[derive(Debug, Clone, Copy)]
struct Ramp {
    a: f64,
    b: f64,
}

/// One interval's motion in closed form, `τ` from its start:
/// `δ = a + b τ + e^{−στ}(p₀ cos ωτ + q₀ sin ωτ)`, `δ̇` and `δ̈` alike
/// with `(p₁, q₁)`, `(p₂, q₂)` (the ramp's part has no `δ̈`).
#[derive(Debug, Clone, Copy)]
struct Motion {
    a: f64,
    b: f64,
    sigma: f64,
    omega: f64,
    pq: [(f64, f64); 3],
}

impl Oscillator {
    fn new(k: f64, c: f64) -> Self {
        let sigma = 0.5 * c;
        debug_assert!(sigma * sigma < k, "underdamped");
        let omega = (k - sigma * sigma).sqrt();
        Oscillator {
            k,
            c,
            sigma,
            omega,
            half_period: std::f64::consts::PI / omega,
        }
    }

    /// The free motion's transition matrix over `h` (row-major 2 × 2 on
    /// `(δ, δ̇)`): `e^{−σh}` times the rotation-like part.
    fn transition(&self, h: f64) -> [f64; 4] {
        let (sn, cs) = super::trig::sin_cos_any(self.omega * h);
        let e = super::trig::exp(-self.sigma * h);
        let (w, s) = (self.omega, self.sigma);
        [
            e * (cs + s / w * sn),
            e * sn / w,
            -e * self.k * sn / w,
            e * (cs - s / w * sn),
        ]
    }

    /// `[δ, δ̇, δ̈]` at an interval's two ends, `δ̈` from the equation of
    /// motion; `None` if one is not finite (an input so large that the
    /// motion overflows: there is then no DAMAGE to report).
    fn ends(&self, f0: f64, f1: f64, d: f64, v: f64, d1: f64, v1: f64) -> Option<[[f64; 3]; 2]> {
        let ends = [
            [d, v, f0 - self.c * v - self.k * d],
            [d1, v1, f1 - self.c * v1 - self.k * d1],
        ];
        ends.iter().flatten().all(|x| x.is_finite()).then_some(ends)
    }

    /// The particular solution for `f = f₀ + r τ`: `k b = r`, `k a + c b = f₀`.
    fn ramp(&self, f0: f64, r: f64) -> Ramp {
        let b = r / self.k;
        Ramp {
            a: (f0 - self.c * b) / self.k,
            b,
        }
    }
}

impl Ramp {
    /// `(δ, δ̇)` after `h` from `(d, v)`, `phi` the transition over `h`.
    fn step(&self, phi: &[f64; 4], h: f64, d: f64, v: f64) -> (f64, f64) {
        let (e, de) = (d - self.a, v - self.b);
        (
            self.a + self.b * h + phi[0] * e + phi[1] * de,
            self.b + phi[2] * e + phi[3] * de,
        )
    }

    /// The motion from `(d, v)` at the interval's start.
    fn motion(&self, osc: &Oscillator, d: f64, v: f64) -> Motion {
        let (w, s) = (osc.omega, osc.sigma);
        // `d/dτ e^{−στ}(p cos + q sin) = e^{−στ}((qω − σp) cos − (pω + σq) sin)`.
        let derive = |(p, q): (f64, f64)| (q * w - s * p, -(p * w + s * q));
        let (e, de) = (d - self.a, v - self.b);
        let p0 = (e, (de + s * e) / w);
        let p1 = derive(p0);
        Motion {
            a: self.a,
            b: self.b,
            sigma: s,
            omega: w,
            pq: [p0, p1, derive(p1)],
        }
    }
}

/// An interval's motion, `τ` from its start.
trait Path {
    /// `[δ, δ̇, δ̈]` at `τ`.
    fn at(&self, tau: f64) -> [f64; 3];
}

impl Path for Motion {
    fn at(&self, tau: f64) -> [f64; 3] {
        let (sn, cs) = super::trig::sin_cos_any(self.omega * tau);
        let e = super::trig::exp(-self.sigma * tau);
        let free = |(p, q): (f64, f64)| e * (p * cs + q * sn);
        [
            self.a + self.b * tau + free(self.pq[0]),
            self.b + free(self.pq[1]),
            free(self.pq[2]),
        ]
    }
}

/// Steps with `ω h` at most this are taken by [`Series`]: the closed form
/// loses `≈ 1e-18/h` (relative) to cancellation, the ramp's particular
/// solution growing as `Δα/h` (1.7 % at `h` = 1 ulp of 0.01 s, found by
/// review), where the series' terms stay bounded. 1e-3 is `h` ≈ 7.3 µs
/// (137 kHz), where the closed form is still right to ≈ 1e-13; coarser
/// records, 10 kHz among them, take the closed form, which costs less.
const SERIES_BELOW: f64 = 1e-3;

/// Terms of [`Series`]: the next is `≈ (ωh)⁸/8! ≤ 3·10⁻²⁹` of `δ`.
const SERIES_TERMS: usize = 8;

/// A short interval's motion as its Taylor series in `s = τ/h`,
/// `δ = Σ yⱼ sʲ`, `yⱼ = hʲ δ⁽ʲ⁾(0)/j!`: from the equation of motion,
/// `yⱼ₊₂ = Fⱼ − c h yⱼ₊₁/(j+2) − k h² yⱼ/((j+2)(j+1))`, `F₀ = f₀h²/2`,
/// `F₁ = (f₁ − f₀)h²/6`, the rest 0: no term grows as `h` shrinks.
#[derive(Debug, Clone, Copy)]
struct Series {
    h: f64,
    y: [f64; SERIES_TERMS],
}

impl Series {
    fn new(osc: &Oscillator, h: f64, d: f64, v: f64, f0: f64, f1: f64) -> Self {
        let mut y = [0.0; SERIES_TERMS];
        y[0] = d;
        y[1] = v * h;
        for j in 0..SERIES_TERMS - 2 {
            let forced = match j {
                0 => 0.5 * f0 * h * h,
                1 => (f1 - f0) * h * h / 6.0,
                _ => 0.0,
            };
            // `1/(j+2)` and `1/((j+2)(j+1))`, multiplied rather than
            // divided (the recurrence is a chain).
            let (r1, r2) = (1.0 / (j + 2) as f64, 1.0 / ((j + 2) * (j + 1)) as f64);
            y[j + 2] = forced - osc.c * h * y[j + 1] * r1 - osc.k * h * h * y[j] * r2;
        }
        Series { h, y }
    }

    /// `(δ, δ̇)` at the interval's end.
    fn end(&self) -> (f64, f64) {
        let d = self.y.iter().rev().sum();
        let v = (1..SERIES_TERMS)
            .rev()
            .map(|j| j as f64 * self.y[j])
            .sum::<f64>()
            / self.h;
        (d, v)
    }
}

impl Path for Series {
    fn at(&self, tau: f64) -> [f64; 3] {
        let s = tau / self.h;
        let (mut x, mut dx, mut ddx) = (0.0, 0.0, 0.0);
        for j in (0..SERIES_TERMS).rev() {
            let jf = j as f64;
            x = x * s + self.y[j];
            if j >= 1 {
                dx = dx * s + jf * self.y[j];
            }
            if j >= 2 {
                ddx = ddx * s + jf * (jf - 1.0) * self.y[j];
            }
        }
        [x, dx / self.h, ddx / self.h / self.h]
    }
}

/// `visit(δ)` at every turning point of `path` inside `(0, h)` (and at
/// the ends of the pieces it is cut into), `ends` its `[δ, δ̇, δ̈]` at 0
/// and `h`, `span ≤ h` how far to look ([`DECAYED`]). Where `δ̈` has one
/// strict sign at both ends of an interval shorter than half a period,
/// it has no zero inside (its zeros are half a period apart), so `δ̇` is
/// monotone and a turning point is where it changes sign. Otherwise the
/// interval is cut into pieces shorter than half a period (at most 26),
/// each holding at most one zero of `δ̈`; cut there too, `δ̇` is
/// monotone on each part.
fn scan(
    path: &impl Path,
    h: f64,
    span: f64,
    half_period: f64,
    [start, end]: [[f64; 3]; 2],
    visit: &mut impl FnMut(f64),
) {
    let turn = |x: (f64, [f64; 3]), y: (f64, [f64; 3]), visit: &mut dyn FnMut(f64)| {
        if opposite(x.1[1], y.1[1]) {
            let tau = regula_falsi(|tau| path.at(tau)[1], (x.0, x.1[1]), (y.0, y.1[1]));
            visit(path.at(tau)[0]);
        }
    };
    if h < half_period && same_sign(start[2], end[2]) {
        turn((0.0, start), (h, end), visit);
        return;
    }
    let pieces = (span / half_period).floor() as usize + 1;
    let mut lo = (0.0, start);
    for j in 1..=pieces {
        let tau = if j == pieces {
            span
        } else {
            span * j as f64 / pieces as f64
        };
        let hi = if tau == h {
            (h, end)
        } else {
            (tau, path.at(tau))
        };
        if opposite(lo.1[2], hi.1[2]) {
            let mid = regula_falsi(|x| path.at(x)[2], (lo.0, lo.1[2]), (hi.0, hi.1[2]));
            let mid = (mid, path.at(mid));
            turn(lo, mid, visit);
            turn(mid, hi, visit);
        } else {
            turn(lo, hi, visit);
        }
        visit(hi.1[0]);
        lo = hi;
    }
}

/// No turning point inside an interval, as [`scan`] would find: the most
/// common case, told before building the interval's [`Motion`].
fn quiet(h: f64, half_period: f64, [start, end]: [[f64; 3]; 2]) -> bool {
    h < half_period && same_sign(start[2], end[2]) && !opposite(start[1], end[1])
}

/// `x` and `y` of strictly opposite signs (a product would underflow to
/// 0 for tiny values, found by review: a constant α below 1e-160 read
/// 0.5–1.5 % low).
fn opposite(x: f64, y: f64) -> bool {
    (x < 0.0 && y > 0.0) || (x > 0.0 && y < 0.0)
}

/// `x` and `y` of one strict sign.
fn same_sign(x: f64, y: f64) -> bool {
    (x > 0.0 && y > 0.0) || (x < 0.0 && y < 0.0)
}

/// A zero of `f` between `lo` and `hi` (each `(x, f(x))`, of opposite
/// signs) by regula falsi, Illinois variant (a stale end's value halved),
/// to 1e-9 of the bracket: where it finds a turning point `δ` is flat, so
/// that error in `τ` leaves `δ` right to ~1e-18 of `h²·δ̈`.
fn regula_falsi(f: impl Fn(f64) -> f64, mut lo: (f64, f64), mut hi: (f64, f64)) -> f64 {
    let tol = 1e-9 * (hi.0 - lo.0);
    let mut side = 0i8;
    for _ in 0..100 {
        if hi.0 - lo.0 <= tol {
            break;
        }
        // The secant's point, or the middle where it is not strictly
        // inside (rounding, or a value far below the ends': then the
        // halving alone would stall on one end).
        let secant = lo.0 - lo.1 * (hi.0 - lo.0) / (hi.1 - lo.1);
        let x = if lo.0 < secant && secant < hi.0 {
            secant
        } else {
            0.5 * (lo.0 + hi.0)
        };
        let fx = f(x);
        if fx == 0.0 {
            return x;
        }
        if (fx > 0.0) == (lo.1 > 0.0) {
            lo = (x, fx);
            if side == -1 {
                hi.1 *= 0.5;
            }
            side = -1;
        } else {
            hi = (x, fx);
            if side == 1 {
                lo.1 *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (lo.0 + hi.0)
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
    never_stopped(kinematic_metrics_until(t, omega, alpha, lin, &|| false))
}

/// [`kinematic_metrics`], ending early with [`Stopped`] once `stop()`
/// holds (HIC's search polls it: [`hics_until`]; the other metrics are
/// one pass over the samples).
pub fn kinematic_metrics_until(
    t: &[f64],
    omega: Option<&[f64]>,
    alpha: Option<&[f64]>,
    lin: Option<&[f64]>,
    stop: &dyn Fn() -> bool,
) -> Result<Metrics, Stopped> {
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
        [m.hic15, m.hic36] = hics_until(t, &g, [0.015, 0.036], stop)?;
    }
    if let (Some(pa), Some(pl)) = (m.peak_angular_acceleration, m.peak_linear_acceleration) {
        m.concussion_probability = Some(concussion_probability(pl.value / G0, pa.value.abs()));
    }
    Ok(m)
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
        // Sampled, the pulse is 100 samples at 80 g (0.05 … 0.0599 s) with a
        // one-sample trapezoid ramp at each edge. The plateau alone,
        // 0.0099 s at 80 g, beats taking in a ramp (0.01 s at 79.6 g:
        // 0.98755·; both ramps 0.0101 s at 79.2 g: 0.9852·): HIC is
        // 0.0099·80^2.5 over [0.05, 0.0599], against the continuous
        // pulse's 0.01·80^2.5.
        let expected = 0.0099 * 80f64.powf(2.5);
        assert!(
            (h.value - expected).abs() <= 1e-9 * expected,
            "{} vs {expected}",
            h.value
        );
        assert!(
            (h.t1 - 0.05).abs() < 1e-12 && (h.t2 - 0.0599).abs() < 1e-12,
            "{h:?}"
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

    /// The trapezoid integral of `a` over `t`, as `hic_on` builds it.
    fn integral(t: &[f64], a: &[f64]) -> Vec<f64> {
        let mut s = vec![0.0; t.len()];
        for i in 1..t.len() {
            s[i] = s[i - 1] + 0.5 * (a[i] + a[i - 1]) * (t[i] - t[i - 1]);
        }
        s
    }

    /// HIC by judging every window's exact value in order (the first
    /// largest window), from the integral `s`.
    fn every_pair(t: &[f64], s: &[f64], w: f64) -> Hic {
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
        want
    }

    /// `hic_on` finds `want` on every instruction set the processor has,
    /// with the hulls never, where worthwhile, and always; and so does
    /// a record searched at half the window first (as HIC15 before
    /// HIC36), whose hulls that search may have built.
    fn every_path_finds(t: &[f64], a: &[f64], w: f64, want: Hic, case: &str) {
        for isa in Isa::ALL.into_iter().filter(|l| l.available()) {
            for hulls in [Hulling::Never, Hulling::Worthwhile, Hulling::Always] {
                assert_eq!(
                    hic_on(isa, hulls, t, a, w),
                    Some(want),
                    "{isa:?} {case} window {w} hulls {hulls:?}"
                );
                let record = HicRecord::new(t, a, hulls).unwrap();
                let half = record.search(isa, 0.5 * w, &|| false);
                assert_eq!(half, Ok(hic_on(isa, hulls, t, a, 0.5 * w)), "{case}");
                assert_eq!(
                    record.search(isa, w, &|| false),
                    Ok(Some(want)),
                    "{case}, after w/2"
                );
            }
        }
        let [half, whole] = hics(t, a, [0.5 * w, w]);
        assert_eq!((half, whole), (hic(t, a, 0.5 * w), Some(want)), "{case}");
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
            let s = integral(&t, &a);
            for w in [0.015, 0.036] {
                let want = every_pair(&t, &s, w);
                assert!(want.value > 0.0);
                every_path_finds(&t, &a, w, want, &format!("seed {seed}"));
            }
        }
    }

    /// The block bound over ends is exercised, not bypassed: on an
    /// impact-like resultant (a 10 ms half-sine and a decaying ringing,
    /// 3001 samples at 10 kHz, none negative) over a quarter of the blocks
    /// tested at their corner are ruled out and not scanned (73 of 204 for
    /// HIC15, 520 of 660 for HIC36 when written, the same counts in every
    /// hull mode), on each instruction set and hull mode, with the very
    /// window of judging every pair; on a record with a negative sample
    /// no block is tested (the corner bounds no end there). A bound that
    /// never rules out, whose verdict is ignored, or that is never tried
    /// is slower, not wrong: only a count like this one catches it.
    #[test]
    fn hic_block_bound_rules_out_blocks_of_an_impact() {
        let t: Vec<f64> = (0..3001).map(|i| i as f64 * 1e-4).collect();
        let pulse = |x: f64| {
            let p = std::f64::consts::PI;
            if x < 0.01 {
                80.0 * (p * x / 0.01).sin()
            } else {
                (12.0 * (-(x - 0.01) / 0.04).exp() * (2.0 * p * 25.0 * (x - 0.01)).sin()).abs()
            }
        };
        let a: Vec<f64> = t.iter().map(|&x| pulse(x)).collect();
        let s = integral(&t, &a);
        for w in [0.015, 0.036] {
            let want = every_pair(&t, &s, w);
            for isa in Isa::ALL.into_iter().filter(|l| l.available()) {
                for hulls in [Hulling::Never, Hulling::Worthwhile, Hulling::Always] {
                    BLOCKS.with(|c| c.set((0, 0)));
                    assert_eq!(
                        hic_on(isa, hulls, &t, &a, w),
                        Some(want),
                        "{isa:?} {hulls:?} {w}"
                    );
                    let (tested, scanned) = BLOCKS.with(|c| c.get());
                    let skipped = tested - scanned;
                    assert!(tested > 0, "{isa:?} {hulls:?} {w}: no block tested");
                    assert!(
                        skipped * 4 > tested,
                        "{isa:?} {hulls:?} {w}: {skipped} of {tested} blocks ruled out"
                    );
                }
            }
        }
        let mut signed = a.clone();
        signed[2000] = -1.0;
        for isa in Isa::ALL.into_iter().filter(|l| l.available()) {
            BLOCKS.with(|c| c.set((0, 0)));
            assert!(hic_on(isa, Hulling::Worthwhile, &t, &signed, 0.015).is_some());
            assert_eq!(BLOCKS.with(|c| c.get()).0, 0, "{isa:?}");
        }
    }

    /// On spike trains (the records that defeat HIC's bounds) and a
    /// noisy random walk, the hull-pruned scan finds the very window of
    /// judging every pair (value, start and end to the bit), on each
    /// instruction set, while the block hulls keep under a third of the
    /// points (so the pruning is exercised, not bypassed).
    #[test]
    fn hic_hulls_change_nothing_on_spike_trains() {
        for seed in 1..=4u64 {
            let mut rng = crate::testkit::Xorshift::new(seed);
            let n = 2500;
            let t: Vec<f64> = (0..n).map(|i| i as f64 / 100_000.0).collect();
            let levels = [0.0, 0.0, 0.0, 1000.0, 1e6];
            let a: Vec<f64> = (0..n)
                .map(|i| match seed {
                    4 => 50.0 + 40.0 * (rng.uniform() - 0.5) - 1e-3 * i as f64,
                    _ => levels[((rng.uniform() * 5.0) as usize).min(4)],
                })
                .collect();
            let s = integral(&t, &a);
            let kept = Hulls::worthwhile(&s, &t, false).map_or(n, |h| h.s.len());
            assert!(kept * 3 < n, "seed {seed}: {kept} of {n} kept");
            for w in [0.005, 0.015, 0.036] {
                let want = every_pair(&t, &s, w);
                every_path_finds(&t, &a, w, want, &format!("seed {seed}"));
            }
        }
    }

    /// HIC is homogeneous (`a·c` gives `c^2.5` times the value, in the
    /// same window): scaled by powers of four, the very window and the
    /// value times the exact power of two, down to accelerations whose
    /// integral's fifth power underflows (which read HIC 0 when the
    /// search ran unscaled: every window was ruled out) and up to ones
    /// whose fifth power overflows; scaled by 1e-100, the same window.
    /// And where the filter's `b2 dt³` underflows (1e-70 s steps), or
    /// the positive part is tiny beside a negative one, every pair's
    /// search's window and value to the bit.
    #[test]
    fn hic_is_homogeneous_from_tiny_to_huge_accelerations() {
        let mut rng = crate::testkit::Xorshift::new(7);
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 1e-4).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|&x| 90.0 * (-((x - 0.02) / 0.006f64).powi(2)).exp() + 10.0 * rng.uniform())
            .collect();
        for w in [0.015, 0.036] {
            let want = hic(&t, &a, w).unwrap();
            assert!(want.value > 1.0, "{want:?}");
            for k in [-120, -60, -35, -8, 3, 40, 110] {
                let scaled: Vec<f64> = a.iter().map(|x| scale2(*x, 2 * k)).collect();
                let expect = Hic {
                    value: scale2(want.value, 5 * k),
                    ..want
                };
                every_path_finds(&t, &scaled, w, expect, &format!("a·4^{k}"));
            }
            // Where the filter's `b2 dt³` underflows (1e-70 s steps; a
            // tiny positive part beside a negative one) or overflows
            // (steps of 1e62 s): each ruled the best window out before
            // the reviews' mends.
            for (t, a, w) in [
                (vec![0.0, 1e-70], vec![1.0, 1.0], w),
                (vec![0.0, 1e-4, 2e-4], vec![1e-100, 1e-100, -4.0], w),
                (vec![0.0, 1e62, 1e63], vec![4.0, 0.0, 3.0], 1e64),
            ] {
                let want = every_pair(&t, &integral(&t, &a), w);
                assert!(want.value > 0.0, "{want:?}");
                every_path_finds(&t, &a, w, want, &format!("{a:?}"));
            }
            // The scale follows the largest positive sample, not the
            // largest magnitude: scaled by the magnitude (1), the
            // positive part's `ds^2.5` is subnormal and inexact. Judged
            // against every pair of the record scaled by 4^98 (exactly),
            // its value scaled back (exactly).
            let (t, a) = (vec![0.0, 1e-6, 2e-6], vec![1e-118, 1e-118, -1.0]);
            let scaled: Vec<f64> = a.iter().map(|x| scale2(*x, 2 * 98)).collect();
            let mut want = every_pair(&t, &integral(&t, &scaled), w);
            want.value = scale2(want.value, -5 * 98);
            assert!(want.value > 1e-305, "{want:?}");
            every_path_finds(&t, &a, w, want, "a positive part 1e-118 of the magnitude");
            let tiny: Vec<f64> = a.iter().map(|x| x * 1e-100).collect();
            let h = hic(&t, &tiny, w).unwrap();
            assert_eq!((h.t1, h.t2), (want.t1, want.t2));
            let expect = want.value * 1e-250;
            assert!(
                (h.value - expect).abs() <= 1e-12 * expect,
                "{h:?} vs {expect}"
            );
        }
    }

    /// A window whose integral falls after its best end (a pulse, then a
    /// deep negative stretch within the window), away from the largest
    /// sample: the start bound must use the largest integral within the
    /// window, not its last (which holds only where no sample is
    /// negative). Judged against every pair.
    #[test]
    fn hic_bound_holds_where_the_integral_falls() {
        let t: Vec<f64> = (0..1200).map(|i| i as f64 * 1e-4).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|&x| match x {
                x if (0.01..0.015).contains(&x) => 100.0,
                x if (0.015..0.025).contains(&x) => -300.0,
                x if (0.1..0.10005).contains(&x) => 150.0,
                _ => 0.0,
            })
            .collect();
        for w in [0.015, 0.036] {
            let want = every_pair(&t, &integral(&t, &a), w);
            assert!(want.value > 400.0 && want.t1 >= 0.01, "{want:?}");
            every_path_finds(&t, &a, w, want, "a falling integral");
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

    /// A step of angular acceleration from rest, `α = A`: the oscillator's
    /// closed form, first overshoot at `π/ω`, `max δ = (A/k)(1 +
    /// e^{−σπ/ω})`. The step is linear between any samples, so DAMAGE is
    /// this however coarsely (and unevenly) it is sampled: to 1e-12, where
    /// Newmark-β at 5 ms is 2.2 % off.
    #[test]
    fn damage_of_a_step_is_closed_form_at_any_sampling() {
        let osc = Oscillator::new(DAMAGE_K, DAMAGE_C);
        let a = 1000.0;
        let want = DAMAGE_BETA * a / DAMAGE_K
            * (1.0 + (-osc.sigma * std::f64::consts::PI / osc.omega).exp());
        // (0.05 and 0.3 s: the overshoot and more turning points between
        // two samples, the motion from rest, `δ̇ = 0`, at the first.)
        for dt in [1e-4, 1e-3, 5e-3, 0.013, 0.05, 0.3] {
            let t: Vec<f64> = (0..=(0.3 / dt) as usize).map(|i| i as f64 * dt).collect();
            let d = damage(&t, &vec![a; t.len()]).unwrap();
            assert!((d - want).abs() <= 1e-12 * want, "dt {dt}: {d} vs {want}");
        }
        let mut rng = crate::testkit::Xorshift::new(7);
        let mut t = vec![0.0];
        while *t.last().unwrap() < 0.3 {
            let last = *t.last().unwrap();
            t.push(last + 4e-3 * (0.25 + rng.uniform()));
        }
        let d = damage(&t, &vec![a; t.len()]).unwrap();
        assert!((d - want).abs() <= 1e-12 * want, "uneven: {d} vs {want}");
        // Newmark-β (average acceleration) at the samples, as the UVA code
        // steps: 1.0e-5 high at 0.1 ms, 1.1e-3 at 1 ms, 2.2e-2 at 5 ms.
        let newmark = |dt: f64| {
            let (k, c) = (DAMAGE_K, DAMAGE_C);
            let (mut d, mut v, mut acc, mut max) = (0.0f64, 0.0, a, 0.0f64);
            for _ in 0..(0.3 / dt) as usize {
                let (pv, pd) = (v + 0.5 * dt * acc, d + dt * v + 0.25 * dt * dt * acc);
                acc = (a - c * pv - k * pd) / (1.0 + 0.5 * c * dt + 0.25 * k * dt * dt);
                (v, d) = (pv + 0.5 * dt * acc, pd + 0.25 * dt * dt * acc);
                max = max.max(d.abs());
            }
            DAMAGE_BETA * max
        };
        assert!((newmark(1e-4) - want).abs() < 2e-5 * want);
        assert!((newmark(5e-3) - want).abs() > 0.01 * want);
    }

    /// A piecewise-linear `α` given only at its knots and the same
    /// function sampled every ≤ 50 µs: one motion, so the same DAMAGE (the
    /// turning points between the knots found, not the knots' values).
    /// Knots 5 ms apart on a smooth pulse, and random ones 1–80 ms apart
    /// (one to nearly four of the oscillator's half periods, 23 ms, so
    /// several turning points between two knots) ending with a 2 s gap;
    /// a short pulse followed by a long gap.
    #[test]
    fn damage_of_a_piecewise_linear_pulse_does_not_depend_on_sampling() {
        let resampled = |knots_t: &[f64], knots_a: &[f64]| {
            let (mut t, mut a) = (Vec::new(), Vec::new());
            for k in 0..knots_t.len() - 1 {
                let h = knots_t[k + 1] - knots_t[k];
                let m = (h / 5e-5).ceil() as usize;
                for j in 0..m {
                    let f = j as f64 / m as f64;
                    t.push(knots_t[k] + f * h);
                    a.push(knots_a[k] + f * (knots_a[k + 1] - knots_a[k]));
                }
            }
            t.push(*knots_t.last().unwrap());
            a.push(*knots_a.last().unwrap());
            (t, a)
        };
        let smooth_t: Vec<f64> = (0..=60).map(|i| i as f64 * 5e-3).collect();
        let smooth_a: Vec<f64> = smooth_t
            .iter()
            .map(|&x| {
                4000.0 * (-((x - 0.02) / 0.008f64).powi(2)).exp()
                    - 1500.0 * (-((x - 0.05) / 0.01f64).powi(2)).exp()
            })
            .collect();
        // A triangular 8 ms pulse, then nothing for 0.19 s: the motion's
        // largest swings are inside that gap.
        let gap = (vec![0.0, 0.004, 0.008, 0.2], vec![0.0, 4000.0, 0.0, 0.0]);
        // Two found by review, each passing the tests before it: turning
        // points in an interval over half a period long but under a
        // period; and in one under half a period where δ̈ changes sign.
        let long = (vec![0.0, 0.004, 0.008, 0.0433], vec![0.0, 4000.0, 0.0, 0.0]);
        let bent = (vec![0.0, 0.021246, 0.024989], vec![-667.0, 369.6, 660.2]);
        let mut records = vec![(smooth_t, smooth_a), gap, long, bent];
        let mut rng = crate::testkit::Xorshift::new(11);
        for _ in 0..4 {
            let (mut t, mut a) = (vec![0.0], vec![0.0]);
            while *t.last().unwrap() < 0.4 {
                let last = *t.last().unwrap();
                t.push(last + 1e-3 + 0.079 * rng.uniform());
                a.push(4000.0 * (2.0 * rng.uniform() - 1.0));
            }
            let last = *t.last().unwrap();
            t.push(last + 2.0);
            a.push(0.0);
            records.push((t, a));
        }
        for (knots_t, knots_a) in &records {
            let coarse = damage(knots_t, knots_a).unwrap();
            let (t, a) = resampled(knots_t, knots_a);
            let fine = damage(&t, &a).unwrap();
            assert!(coarse > 0.01, "{coarse}");
            assert!((coarse - fine).abs() <= 1e-9 * fine, "{coarse} vs {fine}");
        }
        let (t, mut a) = resampled(&records[0].0, &records[0].1);
        // A sample that is not finite: no DAMAGE (not the one before it).
        a[100] = f64::NAN;
        assert_eq!(damage(&t, &a), None);
        // Times not increasing: none either.
        assert_eq!(damage(&[0.0, 1e-3, 1e-3], &[1.0, 2.0, 3.0]), None);
    }

    /// Two steps of α, the second over a tiny interval (1 ulp of 0.01 s,
    /// 1e-30 s or 1e-300 s): the superposed closed forms, maximised over a
    /// 0.1 µs grid. The closed-form step alone lost the state to
    /// cancellation there (1.7 % and 13 % off, found by review); the
    /// series keeps it. And inputs that overflow give no DAMAGE (they
    /// gave `Some(0.0)`, or a panic in the root finder); a tiny α is
    /// scaled, not lost to underflow.
    #[test]
    fn damage_is_exact_over_tiny_intervals_and_refuses_overflow() {
        let osc = Oscillator::new(DAMAGE_K, DAMAGE_C);
        let unit = |t: f64| {
            if t <= 0.0 {
                0.0
            } else {
                let (sn, cs) = (osc.omega * t).sin_cos();
                (1.0 - (-osc.sigma * t).exp() * (cs + osc.sigma / osc.omega * sn)) / DAMAGE_K
            }
        };
        let cases = [
            (0.01, 0.01f64.next_up(), 1000.0, 2000.0),
            (0.0, 1e-30, 1000.0, 2000.0),
            (0.0, 1e-300, 1e3, 1e10),
        ];
        for (t1, t2, a1, a2) in cases {
            let t = [t1 - 0.01, t1, t2, t1 + 0.29];
            let d = damage(&t, &[a1, a1, a2, a2]).unwrap();
            let mut want: f64 = 0.0;
            for i in 0..=3_000_000 {
                let x = t[0] + i as f64 * 1e-7;
                want = want.max((a1 * unit(x - t[0]) + (a2 - a1) * unit(x - t1)).abs());
            }
            want *= DAMAGE_BETA;
            assert!((d - want).abs() <= 1e-9 * want, "{t:?}: {d} vs {want}");
        }
        assert_eq!(damage(&[0.0, 1e-4, 2e-4], &[0.0, 1e305, -1e305]), None);
        assert_eq!(damage(&[0.0, 0.023, 0.1], &[1.5e308; 3]), None);
        let tiny = 1e-200;
        let step: Vec<f64> = (0..=300).map(|i| i as f64 * 1e-3).collect();
        let scaled = damage(&step, &vec![tiny; step.len()]).unwrap() / tiny;
        let whole = damage(&step, &vec![1.0; step.len()]).unwrap();
        assert!(
            (scaled - whole).abs() <= 1e-12 * whole,
            "{scaled} vs {whole}"
        );
    }

    /// [`scan`] visits every turning point of a free motion decaying over
    /// 0.5 s (σ·0.5 s ≈ 35, inside [`DECAYED`]): each found on a 1 µs grid
    /// is among the visited values.
    #[test]
    fn scan_finds_every_turning_point_of_a_long_interval() {
        let osc = Oscillator::new(DAMAGE_K, DAMAGE_C);
        let motion = osc.ramp(0.0, 0.0).motion(&osc, 1.0, 0.0);
        let h = 0.5;
        let mut seen = Vec::new();
        let ends = [motion.at(0.0), motion.at(h)];
        scan(
            &motion,
            h,
            h.min(DECAYED / osc.sigma),
            osc.half_period,
            ends,
            &mut |x| seen.push(x),
        );
        let mut found = 0;
        let mut last = motion.at(0.0);
        for i in 1..=500_000 {
            let now = motion.at(i as f64 * 1e-6);
            if opposite(last[1], now[1]) {
                found += 1;
                let x = now[0];
                assert!(
                    seen.iter().any(|&y| (y - x).abs() <= 1e-6 * x.abs()),
                    "turning point {found} at {x} not visited"
                );
            }
            last = now;
        }
        assert!(found >= 20, "{found}");
    }

    /// HIC's search asks its `stop` at least once per
    /// [`STOP_POLL_STARTS`] starts of each window (on the sawtooth that
    /// defeats its pruning, so every start is scanned; and on a ramp, whose
    /// starts are every one seeds of the first loop), ends at the first
    /// `true` with [`Stopped`], and with a stop that never holds finds
    /// what [`hics`] does; so do the metrics around it.
    #[test]
    fn hic_search_polls_its_stop_and_ends_when_it_holds() {
        use std::cell::Cell;
        let n = 20_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / 83_000.0).collect();
        let a: Vec<f64> = (0..n)
            .map(|i| 1e3 * (1.0 - (i % 32) as f64 / 32.0))
            .collect();
        let windows = [0.015, 0.036];
        let calls = Cell::new(0usize);
        let never = || {
            calls.set(calls.get() + 1);
            false
        };
        assert_eq!(
            hics_until(&t, &a, windows, &never),
            Ok(hics(&t, &a, windows))
        );
        assert!(
            calls.get() >= 2 * n / STOP_POLL_STARTS,
            "{} polls over two windows of {n} starts",
            calls.get()
        );
        for at in [1, 2, 3, n / STOP_POLL_STARTS] {
            calls.set(0);
            let third = || {
                calls.set(calls.get() + 1);
                calls.get() >= at
            };
            assert_eq!(hics_until(&t, &a, windows, &third), Err(Stopped), "at {at}");
            assert_eq!(calls.get(), at, "asked again after it held");
        }
        // A ramp of 2000 samples inside one 36 ms window: every start's
        // window holds the largest (last) sample, so every start is a
        // seed and the search's first loop alone asks the stop.
        let ramp: Vec<f64> = (0..2000).map(|i| i as f64).collect();
        let rt = &t[..ramp.len()];
        calls.set(0);
        assert_eq!(
            hics_until(rt, &ramp, [0.036], &never),
            Ok(hics(rt, &ramp, [0.036]))
        );
        assert_eq!(calls.get(), ramp.len().div_ceil(STOP_POLL_STARTS));
        calls.set(0);
        let second = || {
            calls.set(calls.get() + 1);
            calls.get() >= 2
        };
        assert_eq!(hics_until(rt, &ramp, [0.036], &second), Err(Stopped));
        assert_eq!(calls.get(), 2);
        let lin: Vec<f64> = a.iter().map(|x| x * G0).collect();
        let all = |stop: &dyn Fn() -> bool| {
            kinematic_metrics_until(&t, Some(&a), Some(&a), Some(&lin), stop)
        };
        assert_eq!(
            all(&|| false),
            Ok(kinematic_metrics(&t, Some(&a), Some(&a), Some(&lin)))
        );
        assert_eq!(all(&|| true), Err(Stopped));
    }

    /// The pair count HIC is held to, against counting every pair; and for
    /// a simulation's times before they exist.
    #[test]
    fn hic_pairs_count_every_pair_within_the_window() {
        let mut rng = crate::testkit::Xorshift::new(3);
        let mut t = vec![0.0];
        for _ in 1..500 {
            let last = *t.last().unwrap();
            t.push(last + 2e-4 * (0.1 + 2.0 * rng.uniform()));
        }
        for w in [0.015, 0.036] {
            let mut want = 0u64;
            for i in 0..t.len() {
                want += (i + 1..t.len())
                    .filter(|&j| t[j] - t[i] <= w * (1.0 + 1e-12))
                    .count() as u64;
            }
            assert_eq!(hic_pairs(&t, w), want);
        }
        let rate = 1e4;
        let grid: Vec<f64> = (0..3001).map(|i| i as f64 / rate).collect();
        assert_eq!(
            hic_pairs_of(3001, |i| i as f64 / rate, 0.036),
            hic_pairs(&grid, 0.036)
        );
        // 360 later samples within 36 ms of each but the last 360.
        assert_eq!(hic_pairs(&grid, 0.036), 360 * 3001 - 360 * 361 / 2);
        assert_eq!(hic(&[0.0, 1e-3], &[f64::INFINITY, 1.0], 0.015), None);
        assert_eq!(peak(&[0.0, 1e-3], &[1.0, f64::NAN]), None);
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
