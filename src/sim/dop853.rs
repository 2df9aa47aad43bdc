//! The Dormand–Prince 8(5,3) method with its 7th-order dense output
//! (Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*,
//! 2nd ed., §II.5 and §II.6, the method of their code DOP853), written
//! here for the fixed-size state of the impact.
//!
//! Why our own engine: the `differential-equations` crate's DOPRI5 needs
//! 2291 evaluations of the right-hand side for a 300 ms laboratory impact
//! at rtol 1e-9, and each evaluation is a latency chain the processor
//! cannot overlap; its DOP853 takes 95 steps (ours 94) but its dense output is only
//! ~4th-order accurate (see `integrate.rs`). This engine keeps DOP853's
//! steps and error control and gives the interpolant of the method's
//! authors, with no heap allocation: every stage lives on the stack. The
//! crate's DOPRI5 stays behind the same [`Integrator`] trait; tests check
//! the two engines against each other and against the MuJoCo/SciPy oracle.
//!
//! Tableau: the coefficients published with DOP853 (the same numbers as in
//! the `differential-equations` 0.7 tableau, `dorman_prince.rs`); each row
//! of `A` sums to its node `c` and the `B` weights to 1 (tested).
//!
//! Step control as in DOP853: the 5th- and 3rd-order error estimates
//! combined, `safe = 0.9`, step ratio within `[1/6, 3]`, no step growth
//! right after a rejection, and the authors' initial-step heuristic.
//!
//! Restarts at breakpoints: cold (a fresh derivative and the initial-step
//! heuristic) where the load jumps; warm where it only kinks (every
//! interior sample of a trace, a half-sine's ends), keeping the last
//! derivative, which the continuous load leaves valid, and the step the
//! controller wanted: the authors' code returns that step ("predicted step
//! size of the last accepted step") for a caller to pass back on the next
//! call. A noisy 2 kHz trace is a kink at every sample:
//! there a cold start cost two extra evaluations and a short first step
//! per sample (`dop853_restarts_warm_at_kinks`: 3212 evaluations cold,
//! 1529 warm, on 100 pieces of an oscillator).

use super::integrate::{
    Breakpoint, IntegrateError, Integrator, Piece, Rhs, Sink, State, Stats, Tolerances,
    emit_through, pieces,
};

/// Number of state components.
const N: usize = 6;
type V = [f64; N];

const C: [f64; 16] = [
    0.0,
    0.05260015195876773,
    0.0789002279381516,
    0.1183503419072274,
    0.2816496580927726,
    0.3333333333333333,
    0.25,
    0.3076923076923077,
    0.6512820512820513,
    0.6,
    0.8571428571428571,
    1.0,
    0.0,
    0.1,
    0.2,
    0.7777777777777778,
];
const A1: [(usize, f64); 1] = [(0, 0.05260015195876773)];
const A2: [(usize, f64); 2] = [(0, 0.0197250569845379), (1, 0.0591751709536137)];
const A3: [(usize, f64); 2] = [(0, 0.02958758547680685), (2, 0.08876275643042054)];
const A4: [(usize, f64); 3] = [
    (0, 0.2413651341592667),
    (2, -0.8845494793282861),
    (3, 0.924834003261792),
];
const A5: [(usize, f64); 3] = [
    (0, 0.037037037037037035),
    (3, 0.17082860872947386),
    (4, 0.12546768756682242),
];
const A6: [(usize, f64); 4] = [
    (0, 0.037109375),
    (3, 0.17025221101954405),
    (4, 0.06021653898045596),
    (5, -0.017578125),
];
const A7: [(usize, f64); 5] = [
    (0, 0.03709200011850479),
    (3, 0.17038392571223998),
    (4, 0.10726203044637328),
    (5, -0.015319437748624402),
    (6, 0.008273789163814023),
];
const A8: [(usize, f64); 6] = [
    (0, 0.6241109587160757),
    (3, -3.3608926294469414),
    (4, -0.868219346841726),
    (5, 27.59209969944671),
    (6, 20.154067550477894),
    (7, -43.48988418106996),
];
const A9: [(usize, f64); 7] = [
    (0, 0.47766253643826434),
    (3, -2.4881146199716677),
    (4, -0.590290826836843),
    (5, 21.230051448181193),
    (6, 15.279233632882423),
    (7, -33.28821096898486),
    (8, -0.020331201708508627),
];
const A10: [(usize, f64); 8] = [
    (0, -0.9371424300859873),
    (3, 5.186372428844064),
    (4, 1.0914373489967295),
    (5, -8.149787010746927),
    (6, -18.52006565999696),
    (7, 22.739487099350505),
    (8, 2.4936055526796523),
    (9, -3.0467644718982196),
];
const A11: [(usize, f64); 9] = [
    (0, 2.273310147516538),
    (3, -10.53449546673725),
    (4, -2.0008720582248625),
    (5, -17.9589318631188),
    (6, 27.94888452941996),
    (7, -2.8589982771350235),
    (8, -8.87285693353063),
    (9, 12.360567175794303),
    (10, 0.6433927460157636),
];
const A13: [(usize, f64); 8] = [
    (0, 0.056167502283047954),
    (6, 0.25350021021662483),
    (7, -0.2462390374708025),
    (8, -0.12419142326381637),
    (9, 0.15329179827876568),
    (10, 0.00820105229563469),
    (11, 0.007567897660545699),
    (12, -0.008298),
];
const A14: [(usize, f64); 8] = [
    (0, 0.03183464816350214),
    (5, 0.028300909672366776),
    (6, 0.053541988307438566),
    (7, -0.05492374857139099),
    (10, -0.00010834732869724932),
    (11, 0.0003825710908356584),
    (12, -0.00034046500868740456),
    (13, 0.1413124436746325),
];
const A15: [(usize, f64); 8] = [
    (0, -0.42889630158379194),
    (5, -4.697621415361164),
    (6, 7.683421196062599),
    (7, 4.06898981839711),
    (8, 0.3567271874552811),
    (12, -0.0013990241651590145),
    (13, 2.9475147891527724),
    (14, -9.15095847217987),
];
const B: [(usize, f64); 8] = [
    (0, 0.054293734116568765),
    (5, 4.450312892752409),
    (6, 1.8915178993145003),
    (7, -5.801203960010585),
    (8, 0.3111643669578199),
    (9, -0.1521609496625161),
    (10, 0.20136540080403034),
    (11, 0.04471061572777259),
];
const BH: [(usize, f64); 3] = [
    (0, 0.2440944881889764),
    (8, 0.7338466882816118),
    (11, 0.022058823529411766),
];
const ER: [(usize, f64); 8] = [
    (0, 0.01312004499419488),
    (5, -1.2251564463762044),
    (6, -0.4957589496572502),
    (7, 1.6643771824549864),
    (8, -0.35032884874997366),
    (9, 0.3341791187130175),
    (10, 0.08192320648511571),
    (11, -0.022355307863886294),
];
const D4: [(usize, f64); 12] = [
    (0, -8.428938276109013),
    (5, 0.5667149535193777),
    (6, -3.0689499459498917),
    (7, 2.38466765651207),
    (8, 2.117034582445028),
    (9, -0.871391583777973),
    (10, 2.2404374302607883),
    (11, 0.6315787787694688),
    (12, -0.08899033645133331),
    (13, 18.148505520854727),
    (14, -9.194632392478356),
    (15, -4.436036387594894),
];
const D5: [(usize, f64); 12] = [
    (0, 10.427508642579134),
    (5, 242.28349177525817),
    (6, 165.20045171727028),
    (7, -374.5467547226902),
    (8, -22.113666853125306),
    (9, 7.733432668472264),
    (10, -30.674084731089398),
    (11, -9.332130526430229),
    (12, 15.697238121770845),
    (13, -31.139403219565178),
    (14, -9.35292435884448),
    (15, 35.81684148639408),
];
const D6: [(usize, f64); 12] = [
    (0, 19.985053242002433),
    (5, -387.0373087493518),
    (6, -189.17813819516758),
    (7, 527.8081592054236),
    (8, -11.57390253995963),
    (9, 6.8812326946963),
    (10, -1.0006050966910838),
    (11, 0.7777137798053443),
    (12, -2.778205752353508),
    (13, -60.19669523126412),
    (14, 84.32040550667716),
    (15, 11.99229113618279),
];
const D7: [(usize, f64); 12] = [
    (0, -25.69393346270375),
    (5, -154.18974869023643),
    (6, -231.5293791760455),
    (7, 357.6391179106141),
    (8, 93.40532418362432),
    (9, -37.45832313645163),
    (10, 104.0996495089623),
    (11, 29.8402934266605),
    (12, -43.53345659001114),
    (13, 96.32455395918828),
    (14, -39.17726167561544),
    (15, -149.72683625798564),
];

/// DOP853 with dense output, on the stack.
#[derive(Debug, Clone, Copy, Default)]
pub struct Dop853 {
    /// Tolerances.
    pub tol: Tolerances,
}

/// `y + h Σ a_j k_j` over the listed stages.
#[inline(always)]
fn stage<const M: usize>(y: &V, h: f64, k: &[V; 16], row: &[(usize, f64); M]) -> V {
    let mut out = [0.0; N];
    for i in 0..N {
        let mut s = 0.0;
        for &(j, a) in row {
            s += a * k[j][i];
        }
        out[i] = y[i] + h * s;
    }
    out
}

/// `Σ w_j k_j` over the listed stages.
#[inline(always)]
fn comb<const M: usize>(k: &[V; 16], row: &[(usize, f64); M]) -> V {
    let mut out = [0.0; N];
    for i in 0..N {
        let mut s = 0.0;
        for &(j, w) in row {
            s += w * k[j][i];
        }
        out[i] = s;
    }
    out
}

/// Counts the evaluations and keeps their times inside the current
/// [`Piece`].
struct Evals {
    n: usize,
    piece: Piece,
}

#[inline(always)]
fn eval<F: Rhs>(f: &F, t: f64, y: &V, ev: &mut Evals) -> V {
    ev.n += 1;
    f.rhs(ev.piece.inside(t), &State::from(*y)).into()
}

/// The dense output of one step: `y(t₀ + s h)` for `s ∈ [0, 1]`.
struct Dense {
    t0: f64,
    /// `1 / h`: one division per step instead of one per sample.
    inv_h: f64,
    r: [V; 8],
}

/// Most samples [`Dense::fill`] evaluates at once.
const BLOCK: usize = 64;

/// The 7th-order interpolant of one component at `s ∈ [0, 1]` from its
/// coefficients `r[0..8]` (written once, for [`Dense::at`] and
/// [`Dense::fill`], so the two agree to the bit).
#[inline(always)]
fn interpolate(r: [f64; 8], s: f64) -> f64 {
    let s1 = 1.0 - s;
    let conpar = r[4] + s * (r[5] + s1 * (r[6] + s * r[7]));
    r[0] + s * (r[1] + s1 * (r[2] + s * (r[3] + s1 * conpar)))
}

impl Dense {
    /// `y` at one time within the step.
    #[inline(always)]
    fn at(&self, t: f64) -> V {
        let s = (t - self.t0) * self.inv_h;
        std::array::from_fn(|i| interpolate(self.r.map(|c| c[i]), s))
    }

    /// `y` at the times `ts` (within the step, at most [`BLOCK`]),
    /// column-wise into `cols[c][..ts.len()]`, the same values to the bit
    /// as [`Self::at`]'s. The inner loops run over the samples, so they
    /// vectorise.
    #[inline(always)]
    fn fill(&self, ts: &[f64], cols: &mut [[f64; BLOCK]; N]) {
        let ts = &ts[..ts.len().min(BLOCK)];
        let (t0, inv_h) = (self.t0, self.inv_h);
        for (i, col) in cols.iter_mut().enumerate() {
            let ri = self.r.map(|c| c[i]);
            for (y, &t) in col.iter_mut().zip(ts) {
                *y = interpolate(ri, (t - t0) * inv_h);
            }
        }
    }
}

/// `x^(1/8)` as three square roots, for the step-size controller. Square
/// roots are correctly rounded on every processor, so step sizes (and so
/// every sample) are the same bits everywhere; libm's `pow` is picked at
/// load time by processor (glibc's `sysdeps/x86_64/fpu/multiarch/e_pow.c`
/// chooses among FMA, FMA4 and SSE2 builds of one source, whose error is
/// bounded at 0.54 ulp, its log's 1.3·2⁻⁶⁸ with FMA and 1.5·2⁻⁶⁸
/// without: the builds may round differently), and it cost 2–2.5 % of a
/// 10 kHz impact (perf).
#[inline]
fn eighth_root(x: f64) -> f64 {
    x.sqrt().sqrt().sqrt()
}

/// Weighted squared norm `Σ (v_i / sk_i)²`.
#[inline]
fn sq(v: &V, sk: &V) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        let x = v[i] / sk[i];
        s += x * x;
    }
    s
}

impl Dop853 {
    /// The authors' initial step for a piece starting at `(t, y)` with
    /// derivative `f0`, at most `hmax`.
    fn initial_step<F: Rhs>(&self, f: &F, t: f64, y: &V, f0: &V, hmax: f64, ev: &mut Evals) -> f64 {
        let (rtol, atol) = (self.tol.rtol, self.tol.atol);
        let mut sk = [0.0; N];
        for i in 0..N {
            sk[i] = atol + rtol * y[i].abs();
        }
        let dnf = sq(f0, &sk);
        let dny = sq(y, &sk);
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(hmax);
        let mut y1 = [0.0; N];
        for i in 0..N {
            y1[i] = y[i] + h * f0[i];
        }
        let f1 = eval(f, t + h, &y1, ev);
        let mut d = [0.0; N];
        for i in 0..N {
            d[i] = f1[i] - f0[i];
        }
        let der2 = sq(&d, &sk).sqrt() / h;
        let der12 = der2.abs().max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            eighth_root(0.01 / der12)
        };
        (100.0 * h).min(h1).min(hmax)
    }
}

impl Integrator for Dop853 {
    #[inline(always)]
    fn integrate<F: Rhs>(
        &self,
        f: &F,
        y0: State,
        breaks: &[Breakpoint],
        times: &[f64],
        out: &mut impl Sink,
        stop: &dyn Fn() -> Option<&'static str>,
    ) -> Result<Stats, IntegrateError> {
        const SAFE: f64 = 0.9;
        // Step ratio bounds: h_new / h ∈ [1/6, 1/0.333].
        const FAC_SHRINK: f64 = 1.0 / 0.333;
        const FAC_GROW: f64 = 1.0 / 6.0;
        let Some(&t_end) = times.last() else {
            return Ok(Stats::default());
        };
        let (rtol, atol) = (self.tol.rtol, self.tol.atol);
        let mut stats = Stats::default();
        let mut y: V = y0.into();
        let mut next = 0;
        emit_through(times, &mut next, 0.0, &State::from(y), out);
        let mut pieces = pieces(breaks, t_end).peekable();
        let Some(&first) = pieces.peek() else {
            return Ok(stats);
        };
        let mut ev = Evals { n: 0, piece: first };
        let mut k = [[0.0; N]; 16];
        // The dense output's samples, column-wise (3 KB).
        let mut cols = [[0.0; BLOCK]; N];
        // The controller's step at the end of the previous piece, had it
        // not been cut short by the piece's end (the first piece is never
        // warm, so it is set before it is used).
        let mut carried = 0.0;
        for piece in pieces {
            let (a, b) = (piece.a, piece.b);
            stats.pieces += 1;
            ev.piece = piece;
            let mut t = a;
            // Where the load is continuous (a kink: every interior sample
            // of a trace, a half-sine's ends) the derivative just computed
            // at the previous piece's end (`k[0]`) and the controller's
            // step still hold, so the piece continues warm: two
            // evaluations fewer than a cold start's derivative and initial
            // step heuristic, which count at every sample of a noisy
            // trace. Where the load jumps, the piece starts cold.
            let mut h = if piece.warm {
                carried
            } else {
                k[0] = eval(f, a, &y, &mut ev);
                self.initial_step(f, t, &y, &k[0], b - a, &mut ev)
            };
            let mut rejected = false;
            let mut cut_from = 0.0;
            loop {
                let left = b - t;
                if left <= 8.0 * f64::EPSILON * b.abs() {
                    break;
                }
                // The step-size floor applies to the controller's step, not
                // to a short last step that only closes the piece.
                if 0.1 * h.abs() <= t.abs() * f64::EPSILON {
                    return Err(IntegrateError::Failed {
                        t,
                        reason: "the step size became too small".into(),
                    });
                }
                let wanted = h;
                if t + 1.01 * h >= b {
                    h = left;
                }
                stats.count_step(&self.tol, stop)?;
                k[1] = eval(f, t + C[1] * h, &stage(&y, h, &k, &A1), &mut ev);
                k[2] = eval(f, t + C[2] * h, &stage(&y, h, &k, &A2), &mut ev);
                k[3] = eval(f, t + C[3] * h, &stage(&y, h, &k, &A3), &mut ev);
                k[4] = eval(f, t + C[4] * h, &stage(&y, h, &k, &A4), &mut ev);
                k[5] = eval(f, t + C[5] * h, &stage(&y, h, &k, &A5), &mut ev);
                k[6] = eval(f, t + C[6] * h, &stage(&y, h, &k, &A6), &mut ev);
                k[7] = eval(f, t + C[7] * h, &stage(&y, h, &k, &A7), &mut ev);
                k[8] = eval(f, t + C[8] * h, &stage(&y, h, &k, &A8), &mut ev);
                k[9] = eval(f, t + C[9] * h, &stage(&y, h, &k, &A9), &mut ev);
                k[10] = eval(f, t + C[10] * h, &stage(&y, h, &k, &A10), &mut ev);
                let t_new = if h == left { b } else { t + h };
                k[11] = eval(f, t_new, &stage(&y, h, &k, &A11), &mut ev);
                let inc = comb(&k, &B);
                let mut y_new = [0.0; N];
                for i in 0..N {
                    y_new[i] = y[i] + h * inc[i];
                }
                // Error: the 5th-order estimate, damped by the 3rd-order one.
                let e5 = comb(&k, &ER);
                let e3b = comb(&k, &BH);
                let mut sk = [0.0; N];
                let mut e3 = [0.0; N];
                for i in 0..N {
                    sk[i] = atol + rtol * y[i].abs().max(y_new[i].abs());
                    e3[i] = inc[i] - e3b[i];
                }
                let err5 = sq(&e5, &sk);
                let err3 = sq(&e3, &sk);
                let mut deno = err5 + 0.01 * err3;
                if deno <= 0.0 {
                    deno = 1.0;
                }
                let mut err = h.abs() * err5 * (1.0 / (N as f64 * deno)).sqrt();
                if !err.is_finite() || !y_new.iter().all(|v| v.is_finite()) {
                    // A trial step too long for the dynamics (the initial
                    // heuristic can propose a whole pulse: a half-sine is
                    // zero at both ends) is rejected and shrunk like any
                    // other; a state that truly diverges ends at the
                    // step-size floor above.
                    err = f64::INFINITY;
                }
                let fac11 = eighth_root(err);
                if err <= 1.0 {
                    // Accepted: the derivative at the new point (the next
                    // step's first stage), then the dense output if a
                    // sample falls inside this step.
                    k[12] = eval(f, t_new, &y_new, &mut ev);
                    if !k[12].iter().all(|v| v.is_finite()) {
                        return Err(IntegrateError::Failed {
                            t: t_new,
                            reason: "the state became non-finite".into(),
                        });
                    }
                    // (`t_new ≤ b`, so these samples are inside the piece.)
                    if next < times.len() && times[next] < t_new {
                        k[13] = eval(f, t + C[13] * h, &stage(&y, h, &k, &A13), &mut ev);
                        k[14] = eval(f, t + C[14] * h, &stage(&y, h, &k, &A14), &mut ev);
                        k[15] = eval(f, t + C[15] * h, &stage(&y, h, &k, &A15), &mut ev);
                        let (d4, d5, d6, d7) =
                            (comb(&k, &D4), comb(&k, &D5), comb(&k, &D6), comb(&k, &D7));
                        let mut r = [[0.0; N]; 8];
                        for i in 0..N {
                            let ydiff = y_new[i] - y[i];
                            let bspl = h * k[0][i] - ydiff;
                            r[0][i] = y[i];
                            r[1][i] = ydiff;
                            r[2][i] = bspl;
                            r[3][i] = ydiff - h * k[12][i] - bspl;
                            r[4][i] = h * d4[i];
                            r[5][i] = h * d5[i];
                            r[6][i] = h * d6[i];
                            r[7][i] = h * d7[i];
                        }
                        let dense = Dense {
                            t0: t,
                            inv_h: 1.0 / h,
                            r,
                        };
                        let mut end = next;
                        while end < times.len() && times[end] < t_new {
                            end += 1;
                        }
                        // A few samples (2 kHz: about 6 a step) one by
                        // one; more (10 kHz: about 30) a block at a time,
                        // vectorised over the samples. Blocks for a few
                        // samples made the 2 kHz impact ~10 % slower (six
                        // short copies a step), one by one for many made
                        // the 10 kHz one ~13 % slower (paired runs on the
                        // two cores). Both give the same values (tested).
                        if end - next < 16 {
                            for (i, &ts) in times.iter().enumerate().take(end).skip(next) {
                                out.put(i, &State::from(dense.at(ts)));
                            }
                        } else {
                            for first in (next..end).step_by(BLOCK) {
                                let ts = &times[first..end.min(first + BLOCK)];
                                dense.fill(ts, &mut cols);
                                out.put_columns(
                                    first,
                                    std::array::from_fn(|c| &cols[c][..ts.len()]),
                                );
                            }
                        }
                        next = end;
                    }
                    while next < times.len() && times[next] == t_new && t_new < b {
                        out.put(next, &State::from(y_new));
                        next += 1;
                    }
                    let mut fac = (fac11 / SAFE).clamp(FAC_GROW, FAC_SHRINK);
                    if rejected {
                        fac = fac.max(1.0);
                    }
                    k[0] = k[12];
                    y = y_new;
                    t = t_new;
                    h /= fac;
                    // A step cut to close the piece says nothing against
                    // the longer one the controller wanted.
                    cut_from = if wanted < left { 0.0 } else { wanted };
                    rejected = false;
                } else {
                    h /= FAC_SHRINK.min(fac11 / SAFE);
                    rejected = true;
                }
            }
            carried = h.max(cut_from);
            emit_through(times, &mut next, b, &State::from(y), out);
        }
        stats.evaluations = ev.n;
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::integrate::tests::oscillate;

    #[test]
    fn the_eighth_root_is_pow_to_two_ulps() {
        // Over the controller's range (errors from 1e-300 to 1e300, and
        // the rejected step's infinity); the exponent 1/8 shrinks any
        // relative error of the argument eightfold, so two ulps bound the
        // three roundings.
        assert_eq!(eighth_root(0.0), 0.0);
        assert_eq!(eighth_root(f64::INFINITY), f64::INFINITY);
        assert_eq!(eighth_root(256.0), 2.0);
        let mut x = 1e-300_f64;
        while x < 1e300 {
            let (got, want) = (eighth_root(x), x.powf(0.125));
            assert!(
                (got - want).abs() <= 2.0 * f64::EPSILON * want,
                "{x}: {got} vs {want}"
            );
            x *= 1.37;
        }
    }

    #[test]
    fn the_tableau_is_consistent() {
        fn sum<const M: usize>(row: &[(usize, f64); M]) -> f64 {
            row.iter().map(|&(_, a)| a).sum()
        }
        let rows: [(usize, f64); 14] = [
            (1, sum(&A1)),
            (2, sum(&A2)),
            (3, sum(&A3)),
            (4, sum(&A4)),
            (5, sum(&A5)),
            (6, sum(&A6)),
            (7, sum(&A7)),
            (8, sum(&A8)),
            (9, sum(&A9)),
            (10, sum(&A10)),
            (11, sum(&A11)),
            (13, sum(&A13)),
            (14, sum(&A14)),
            (15, sum(&A15)),
        ];
        for (i, s) in rows {
            assert!((s - C[i]).abs() < 1e-14, "row {i}: {s} vs {}", C[i]);
        }
        assert!((sum(&B) - 1.0).abs() < 1e-15);
        assert!((sum(&BH) - 1.0).abs() < 1e-15);
        assert!(sum(&ER).abs() < 1e-15);
        for d in [sum(&D4), sum(&D5), sum(&D6), sum(&D7)] {
            assert!(d.abs() < 1e-12, "{d}");
        }
    }

    /// The block evaluation gives the sample-by-sample values to the bit,
    /// for a full block, a partial one and a single sample.
    #[test]
    fn the_block_dense_output_equals_the_pointwise_one() {
        let u = |k: usize| ((k * 7 + 3) as f64 * 0.618_034).fract() - 0.5;
        let dense = Dense {
            t0: 0.25,
            inv_h: 1.0 / 0.003,
            r: std::array::from_fn(|a| std::array::from_fn(|i| 10.0 * u(8 * a + i))),
        };
        let mut cols = [[f64::NAN; BLOCK]; N];
        for m in [BLOCK, 37, 1] {
            let ts: Vec<f64> = (0..m).map(|j| 0.25 + 0.003 * j as f64 / m as f64).collect();
            dense.fill(&ts, &mut cols);
            for (j, &t) in ts.iter().enumerate() {
                let want = dense.at(t);
                for c in 0..N {
                    assert_eq!(cols[c][j].to_bits(), want[c].to_bits(), "{m}: {j}, {c}");
                }
            }
        }
    }

    /// The interpolant converges with the tolerance: 10× tighter
    /// tolerances, more than 10× smaller sample errors (3.2e-10 at rtol
    /// 1e-10, 3.2e-12 at rtol 1e-12).
    #[test]
    fn dense_output_converges_with_the_tolerance() {
        let tol = |rtol: f64| Tolerances {
            rtol,
            atol: rtol / 100.0,
            ..Tolerances::default()
        };
        let (coarse, _) = oscillate(&Dop853 { tol: tol(1e-10) }, &[]);
        let (fine, _) = oscillate(&Dop853 { tol: tol(1e-12) }, &[]);
        assert!(coarse < 1e-9, "{coarse:e}");
        assert!(fine < coarse / 10.0, "{fine:e} vs {coarse:e}");
    }

    /// A state that blows up is an error, not a trace of NaN.
    #[test]
    fn a_diverging_state_is_an_error() {
        struct Blow;
        impl Rhs for Blow {
            fn rhs(&self, _t: f64, y: &State) -> State {
                let mut d = State::zeros();
                d[0] = y[0] * y[0];
                d
            }
        }
        let mut y0 = State::zeros();
        y0[0] = 1.0;
        let e = Dop853::default().integrate(
            &Blow,
            y0,
            &[],
            &[0.0, 2.0],
            &mut |_: usize, _: &State| {},
            &|| None,
        );
        assert!(matches!(e, Err(IntegrateError::Failed { .. })), "{e:?}");
    }

    /// A zero-ended pulse after rest: the initial-step heuristic proposes
    /// the whole pulse, whose stages leave the region where the
    /// right-hand side is defined (NaN there, as a mass matrix that stops
    /// being positive definite gives). That trial step is rejected and
    /// shrunk; the run still ends at `y = exp(−2KT/π)`.
    #[test]
    fn a_non_finite_trial_step_is_rejected_not_fatal() {
        const K: f64 = 100.0;
        const T: f64 = 0.1;
        struct Pulse;
        impl Rhs for Pulse {
            fn rhs(&self, t: f64, y: &State) -> State {
                let mut d = State::zeros();
                d[0] = if y[0].abs() > 10.0 {
                    f64::NAN
                } else {
                    1e-11 - K * (std::f64::consts::PI * t / T).sin() * y[0]
                };
                d
            }
        }
        let mut y0 = State::zeros();
        y0[0] = 1.0;
        let mut last = 0.0;
        Dop853::default()
            .integrate(
                &Pulse,
                y0,
                &[],
                &[0.0, T],
                &mut |_: usize, y: &State| last = y[0],
                &|| None,
            )
            .unwrap();
        let exact = (-2.0 * K * T / std::f64::consts::PI).exp();
        assert!((last - exact).abs() < 1e-9, "{last} vs {exact}");
    }
}
