//! The Wilcoxon signed-rank test for paired samples, as `scipy.stats.wilcoxon` computes it, and
//! the standard normal CDF it needs.
//!
//! Owns the test itself (ranks, statistic, z score, p value). It does not own the pairing of
//! evaluation reports (that is `compare.rs`).
//!
//! How it works:
//! 1. the differences `d_i = x_i − y_i` are formed; zero differences are dropped (SciPy's
//!    default `zero_method="wilcox"`);
//! 2. the remaining `|d_i|` are ranked, tied values getting their average rank; `R+` (`R−`) is
//!    the sum of the ranks of the positive (negative) differences;
//! 3. the normal approximation: `z = (R+ − n(n+1)/4) / σ`, with
//!    `σ² = (n(n+1)(2n+1) − Σ(t³ − t)/2) / 24` (tie correction over the tie groups `t`), and
//!    optionally the continuity correction `∓0.5/σ` (SciPy: `correction=False` by default);
//! 4. the p value comes from the method [`WilcoxonMethod::Auto`] picks, which is SciPy 1.17's
//!    `method="auto"` rule (the rule since SciPy 1.13; before 1.9 it was "exact when n ≤ 25"):
//!    - more than 50 pairs (zeros included): the normal approximation;
//!    - otherwise, no ties and no zeros: the exact null distribution of `R+`;
//!    - otherwise, at most 13 pairs: the exact permutation test over all sign flips of the
//!      differences (what SciPy's `PermutationMethod()` computes deterministically there);
//!    - otherwise: the normal approximation.
//!
//! Alternatives follow SciPy: `Less` tests whether the distribution of `x − y` is shifted below
//! zero ("pair 1 is less than pair 2", the paper's Table 5), `Greater` above, `TwoSided` either.
//! The reported statistic is `R+` for one-sided alternatives and `min(R+, R−)` for two-sided,
//! and the reported `z` is `−|z|` for two-sided (both as SciPy).
//!
//! ```
//! use camrl::eval::{wilcoxon, Alternative, WilcoxonOptions, WilcoxonMethod};
//! let x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0];
//! let y = [2.5, 3.0, 3.5, 5.5, 5.6, 7.5, 8.0, 9.9, 9.1, 12.0];
//! let opts = WilcoxonOptions { alternative: Alternative::Less, method: WilcoxonMethod::Asymptotic, ..Default::default() };
//! let r = wilcoxon(&x, &y, &opts).unwrap();
//! assert!(r.z < 0.0 && r.p < 0.05);
//! ```

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Errors of the signed-rank test.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WilcoxonError {
    /// The two samples are not paired (different lengths).
    #[error("paired samples differ in length: {x} vs {y}")]
    LengthMismatch {
        /// Length of the first sample.
        x: usize,
        /// Length of the second sample.
        y: usize,
    },
    /// There is nothing to test.
    #[error("no pairs to test")]
    Empty,
    /// A value (or a difference) is NaN or infinite.
    #[error("pair {index}: the difference {value} is not finite")]
    NonFinite {
        /// Index of the pair.
        index: usize,
        /// The offending difference.
        value: f64,
    },
}

/// The alternative hypothesis about the differences `x − y`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Alternative {
    /// The differences are not centred on zero (SciPy's default).
    #[default]
    TwoSided,
    /// `x` tends to be less than `y` (the paper's Table 5: pair 1 < pair 2).
    Less,
    /// `x` tends to be greater than `y`.
    Greater,
}

impl fmt::Display for Alternative {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Alternative::TwoSided => "two-sided",
            Alternative::Less => "less",
            Alternative::Greater => "greater",
        })
    }
}

impl FromStr for Alternative {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "two-sided" | "two_sided" => Ok(Alternative::TwoSided),
            "less" => Ok(Alternative::Less),
            "greater" => Ok(Alternative::Greater),
            other => Err(format!(
                "unknown alternative `{other}` (expected less, greater or two-sided)"
            )),
        }
    }
}

/// How the p value is computed (SciPy's `method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WilcoxonMethod {
    /// SciPy's `"auto"` rule (see the module docs).
    #[default]
    Auto,
    /// The exact null distribution of `R+` (exact only without ties and zeros; with them a
    /// fractional `R+` is rounded conservatively, as SciPy does).
    Exact,
    /// The normal approximation.
    Asymptotic,
}

/// The method that produced a p value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PValueMethod {
    /// The exact null distribution of `R+`.
    Exact,
    /// The exact permutation test over all sign flips (small samples with ties or zeros).
    Permutation,
    /// The normal approximation.
    Asymptotic,
}

impl fmt::Display for PValueMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PValueMethod::Exact => "exact",
            PValueMethod::Permutation => "permutation",
            PValueMethod::Asymptotic => "normal",
        })
    }
}

/// Options of [`wilcoxon`]; the default is SciPy's default (two-sided, no continuity
/// correction, `"auto"` method, zeros dropped).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct WilcoxonOptions {
    /// The alternative hypothesis (default: `TwoSided`).
    pub alternative: Alternative,
    /// Apply the continuity correction to `z` (default: `false`, as SciPy).
    pub correction: bool,
    /// How the p value is computed (default: `Auto`).
    pub method: WilcoxonMethod,
}

impl WilcoxonOptions {
    /// The paper's test: one-sided `less`, otherwise SciPy's defaults.
    pub fn paper() -> Self {
        WilcoxonOptions {
            alternative: Alternative::Less,
            ..Default::default()
        }
    }
}

/// The outcome of one signed-rank test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WilcoxonResult {
    /// Pairs given (zeros included).
    pub n_pairs: usize,
    /// Pairs with a non-zero difference (those ranked).
    pub n_nonzero: usize,
    /// Whether some non-zero `|d|` are tied.
    pub ties: bool,
    /// Sum of the ranks of the positive differences.
    pub r_plus: f64,
    /// Sum of the ranks of the negative differences.
    pub r_minus: f64,
    /// SciPy's reported statistic: `R+` for one-sided alternatives, `min(R+, R−)` two-sided.
    pub statistic: f64,
    /// z score of the normal approximation (tie-corrected, continuity-corrected when asked;
    /// `−|z|` for two-sided). Reported whatever method gave `p`; `0` when no difference is
    /// non-zero.
    pub z: f64,
    /// The p value under the alternative (`1` when no difference is non-zero).
    pub p: f64,
    /// The method that gave `p`.
    pub method: PValueMethod,
}

/// Tests the paired samples `x`, `y` (see the module docs).
pub fn wilcoxon(
    x: &[f64],
    y: &[f64],
    opts: &WilcoxonOptions,
) -> Result<WilcoxonResult, WilcoxonError> {
    if x.len() != y.len() {
        return Err(WilcoxonError::LengthMismatch {
            x: x.len(),
            y: y.len(),
        });
    }
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    wilcoxon_differences(&d, opts)
}

/// Tests the differences `d_i = x_i − y_i` directly.
pub fn wilcoxon_differences(
    d: &[f64],
    opts: &WilcoxonOptions,
) -> Result<WilcoxonResult, WilcoxonError> {
    if d.is_empty() {
        return Err(WilcoxonError::Empty);
    }
    if let Some((index, &value)) = d.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(WilcoxonError::NonFinite { index, value });
    }
    let n_pairs = d.len();
    let nonzero: Vec<f64> = d.iter().copied().filter(|v| *v != 0.0).collect();
    let n = nonzero.len();
    let n_zero = n_pairs - n;
    let ranks2 = doubled_ranks(&nonzero);
    let r_plus2: u64 = nonzero
        .iter()
        .zip(&ranks2)
        .filter(|(v, _)| **v > 0.0)
        .map(|(_, r)| *r)
        .sum();
    let total2 = (n * (n + 1)) as u64;
    let r_plus = r_plus2 as f64 / 2.0;
    let r_minus = (total2 - r_plus2) as f64 / 2.0;
    let tie_sum = tie_term(&nonzero);
    let ties = tie_sum > 0.0;
    let statistic = match opts.alternative {
        Alternative::TwoSided => r_plus.min(r_minus),
        _ => r_plus,
    };

    let method = match opts.method {
        WilcoxonMethod::Asymptotic => PValueMethod::Asymptotic,
        WilcoxonMethod::Exact => PValueMethod::Exact,
        WilcoxonMethod::Auto if n_pairs > 50 => PValueMethod::Asymptotic,
        WilcoxonMethod::Auto if !ties && n_zero == 0 => PValueMethod::Exact,
        WilcoxonMethod::Auto if n_pairs <= 13 => PValueMethod::Permutation,
        WilcoxonMethod::Auto => PValueMethod::Asymptotic,
    };

    if n == 0 {
        // Nothing ranked: SciPy's normal approximation gives 0/0 = NaN here; with no evidence
        // against the null hypothesis we report z = 0 and p = 1 (its permutation test agrees).
        return Ok(WilcoxonResult {
            n_pairs,
            n_nonzero: 0,
            ties,
            r_plus,
            r_minus,
            statistic,
            z: 0.0,
            p: 1.0,
            method,
        });
    }

    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let se = ((nf * (nf + 1.0) * (2.0 * nf + 1.0) - tie_sum / 2.0) / 24.0).sqrt();
    let mut z = (r_plus - mean) / se;
    if opts.correction {
        let sign = match opts.alternative {
            Alternative::Greater => 1.0,
            Alternative::Less => -1.0,
            Alternative::TwoSided => signum0(z),
        };
        z -= sign * 0.5 / se;
    }

    let p = match method {
        PValueMethod::Asymptotic => match opts.alternative {
            Alternative::Less => normal_cdf(z),
            Alternative::Greater => normal_cdf(-z),
            Alternative::TwoSided => 2.0 * normal_cdf(-z.abs()),
        },
        PValueMethod::Exact => exact_p(n, r_plus, opts.alternative),
        PValueMethod::Permutation => permutation_p(&ranks2, r_plus2, opts.alternative),
    };
    let z = if opts.alternative == Alternative::TwoSided {
        -z.abs()
    } else {
        z
    };
    Ok(WilcoxonResult {
        n_pairs,
        n_nonzero: n,
        ties,
        r_plus,
        r_minus,
        statistic,
        z,
        p,
        method,
    })
}

/// `sign(z)` with `sign(0) = 0`, as NumPy's.
fn signum0(z: f64) -> f64 {
    if z > 0.0 {
        1.0
    } else if z < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Twice the average ranks (1-based) of `|v|`, in the order of `v`: integers, so sums compare
/// exactly (a tie group over ranks a..=b gets a + b).
fn doubled_ranks(v: &[f64]) -> Vec<u64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&i, &j| v[i].abs().total_cmp(&v[j].abs()));
    let mut out = vec![0u64; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]].abs() == v[idx[i]].abs() {
            j += 1;
        }
        let r2 = (i + 1 + j + 1) as u64;
        for &k in &idx[i..=j] {
            out[k] = r2;
        }
        i = j + 1;
    }
    out
}

/// Σ (t³ − t) over the tie groups of `|v|`.
fn tie_term(v: &[f64]) -> f64 {
    let mut a: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    a.sort_by(f64::total_cmp);
    let mut sum = 0.0;
    let mut i = 0;
    while i < a.len() {
        let mut j = i;
        while j + 1 < a.len() && a[j + 1] == a[i] {
            j += 1;
        }
        let t = (j - i + 1) as f64;
        sum += t * t * t - t;
        i = j + 1;
    }
    sum
}

/// The null distribution of `R+` for `n` untied ranks: probabilities of 0..=n(n+1)/2 (SciPy's
/// `_get_wilcoxon_distr`, built one rank at a time with weights ½).
fn exact_pmf(n: usize) -> Vec<f64> {
    let mut c = vec![1.0];
    for k in 1..=n {
        let len = k * (k + 1) / 2 + 1;
        let mut next = vec![0.0; len];
        let m = c.len();
        for (i, v) in c.iter().enumerate() {
            next[i] += v * 0.5;
            next[len - m + i] += v * 0.5;
        }
        c = next;
    }
    c
}

/// The exact p value of `R+ = r_plus` among `n` ranks, rounding a fractional `R+` (ties) up for
/// `Less` and down for `Greater`, as SciPy (gh-19872).
fn exact_p(n: usize, r_plus: f64, alt: Alternative) -> f64 {
    let pmf = exact_pmf(n);
    let mean = (n * (n + 1)) as f64 / 4.0;
    let max = pmf.len() as i64 - 1;
    let sum = |lo: i64, hi: i64| -> f64 {
        let (lo, hi) = (lo.max(0), hi.min(max));
        if lo > hi {
            0.0
        } else {
            pmf[lo as usize..=hi as usize].iter().sum()
        }
    };
    // The smaller tail is summed directly, the larger one as a complement (as SciPy).
    let cdf = |k: i64| {
        if (k as f64) <= mean {
            sum(0, k)
        } else {
            1.0 - sum(k + 1, max)
        }
    };
    let sf = |k: i64| {
        if (k as f64) <= mean {
            sum(k, max)
        } else {
            1.0 - sum(0, k - 1)
        }
    };
    let up = r_plus.ceil() as i64;
    let down = r_plus.floor() as i64;
    match alt {
        Alternative::Less => cdf(up),
        Alternative::Greater => sf(down),
        Alternative::TwoSided => (2.0 * sf(down).min(cdf(up))).clamp(0.0, 1.0),
    }
}

/// The exact permutation p value: the share of the 2ⁿ sign flips whose `R+` is at most
/// (`Less`) or at least (`Greater`) the observed one; ranks are doubled integers. Zeros are left
/// out: flipping them changes nothing, so the shares equal SciPy's over 2^(n + zeros).
fn permutation_p(ranks2: &[u64], r_plus2: u64, alt: Alternative) -> f64 {
    let n = ranks2.len();
    // Only reached with at most 13 pairs (`Auto`), so 2ⁿ ≤ 8192.
    let total = 1u64 << n;
    let (mut le, mut ge) = (0u64, 0u64);
    for mask in 0..total {
        let s: u64 = ranks2
            .iter()
            .enumerate()
            .filter(|(i, _)| mask >> i & 1 == 1)
            .map(|(_, r)| *r)
            .sum();
        le += u64::from(s <= r_plus2);
        ge += u64::from(s >= r_plus2);
    }
    let (pl, pg) = (le as f64 / total as f64, ge as f64 / total as f64);
    match alt {
        Alternative::Less => pl,
        Alternative::Greater => pg,
        Alternative::TwoSided => (2.0 * pl.min(pg)).min(1.0),
    }
}

/// The standard normal CDF Φ(z) = erfc(−z/√2)/2, with a relative error below about 1e-13
/// wherever the result is a normal `f64`.
pub fn normal_cdf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// The complementary error function.
///
/// For |x| ≤ 1: erf by its all-positive series `erf x = 2/√π e^{−x²} Σ 2ⁿ x^{2n+1}/(2n+1)!!`
/// (no cancellation). Beyond: the continued fraction
/// `erfc x = e^{−x²}/√π · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + …))))` by the modified Lentz
/// method. `e^{−x²}` is split as `e^{−xh²} e^{−(x−xh)(x+xh)}` so that rounding `x²` does not
/// cost precision in the far tail (as Cephes' `ndtr`).
fn erfc(x: f64) -> f64 {
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x <= 1.0 {
        return 1.0 - erf_series(x);
    }
    if x > 27.3 {
        return 0.0; // below the smallest subnormal
    }
    let frac_1_sqrt_pi = std::f64::consts::FRAC_2_SQRT_PI / 2.0;
    exp_neg_sq(x) * frac_1_sqrt_pi * erfc_continued_fraction(x)
}

/// erf(x) for 0 ≤ x ≤ 1 by the positive series.
fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    let mut n = 0.0;
    while term > sum * 1e-17 {
        n += 1.0;
        term *= 2.0 * x2 / (2.0 * n + 1.0);
        sum += term;
    }
    std::f64::consts::FRAC_2_SQRT_PI * exp_neg_sq(x) * sum
}

/// `1/(x + a1/(x + a2/(x + …)))` with `a_k = k/2`, by the modified Lentz method.
fn erfc_continued_fraction(x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut d = 0.0;
    // At most ~190 terms for x > 1 (1e-16 steps).
    for k in 1..2000 {
        let a = k as f64 / 2.0;
        d = x + a * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = x + a / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    1.0 / f
}

/// `e^{−x²}` with `x²` split into an exactly representable part and a small remainder.
fn exp_neg_sq(x: f64) -> f64 {
    let xh = (x * 16.0).trunc() / 16.0;
    let xl = x - xh;
    (-xh * xh).exp() * (-xl * (x + xh)).exp()
}

#[cfg(test)]
mod tests {
    //! Reference values computed with SciPy 1.17.1 (NumPy 2.4.6): `scipy.stats.wilcoxon(x, y,
    //! alternative=…, method=…, correction=…)` (statistic, `zstatistic` where SciPy gives one,
    //! pvalue) and `scipy.special.ndtr`, printed with `repr`.
    use super::*;
    use Alternative::{Greater, Less, TwoSided};
    use PValueMethod as P;
    use WilcoxonMethod::{Asymptotic as Asy, Auto, Exact};

    /// One SciPy call: data set, method, correction, alternative; the method our `Auto` (or the
    /// forced one) must pick; SciPy's statistic, z (NaN where SciPy gives none), p.
    struct Ref(
        &'static str,
        WilcoxonMethod,
        bool,
        Alternative,
        PValueMethod,
        f64,
        f64,
        f64,
    );
    const NAN: f64 = f64::NAN;

    #[rustfmt::skip]
    const REFS: &[Ref] = &[
        // exact10: no ties, no zeros, n = 10.
        Ref("exact10", Auto, false, TwoSided, P::Exact, 5.0, NAN, 0.01953125),
        Ref("exact10", Auto, false, Less, P::Exact, 50.0, NAN, 0.9931640625),
        Ref("exact10", Auto, false, Greater, P::Exact, 50.0, NAN, 0.009765625),
        Ref("exact10", Exact, false, Less, P::Exact, 50.0, NAN, 0.9931640625),
        Ref("exact10", Asy, false, TwoSided, P::Asymptotic, 5.0, -2.293412361469315, 0.02182427562605354),
        Ref("exact10", Asy, false, Less, P::Asymptotic, 50.0, 2.293412361469315, 0.9890878621869732),
        Ref("exact10", Asy, false, Greater, P::Asymptotic, 50.0, 2.293412361469315, 0.01091213781302677),
        Ref("exact10", Asy, true, TwoSided, P::Asymptotic, 5.0, -2.242447642325552, 0.024932455602863144),
        Ref("exact10", Asy, true, Less, P::Asymptotic, 50.0, 2.3443770806130777, 0.9904705541991348),
        Ref("exact10", Asy, true, Greater, P::Asymptotic, 50.0, 2.242447642325552, 0.012466227801431572),
        // exact30: no ties, n = 30 ≤ 50, so `auto` is still exact.
        Ref("exact30", Auto, false, TwoSided, P::Exact, 218.0, NAN, 0.7765688337385654),
        Ref("exact30", Auto, false, Less, P::Exact, 218.0, NAN, 0.3882844168692827),
        Ref("exact30", Auto, false, Greater, P::Exact, 218.0, NAN, 0.619467263109982),
        Ref("exact30", Asy, false, TwoSided, P::Asymptotic, 218.0, -0.2982409206459645, 0.7655192919016102),
        Ref("exact30", Asy, false, Less, P::Asymptotic, 218.0, -0.2982409206459645, 0.3827596459508051),
        Ref("exact30", Asy, true, Greater, P::Asymptotic, 218.0, -0.3085250903234116, 0.6211585942710127),
        // ties_zeros20: 4 zeros, ties, n = 20 > 13: `auto` falls back to the normal approximation.
        Ref("ties_zeros20", Auto, false, TwoSided, P::Asymptotic, 42.5, -1.3507860449825269, 0.17676397961291546),
        Ref("ties_zeros20", Auto, false, Less, P::Asymptotic, 42.5, -1.3507860449825269, 0.08838198980645773),
        Ref("ties_zeros20", Auto, false, Greater, P::Asymptotic, 42.5, -1.3507860449825269, 0.9116180101935423),
        Ref("ties_zeros20", Asy, true, TwoSided, P::Asymptotic, 42.5, -1.3243000441005166, 0.18540341589398945),
        Ref("ties_zeros20", Asy, true, Less, P::Asymptotic, 42.5, -1.3243000441005166, 0.09270170794699473),
        Ref("ties_zeros20", Asy, true, Greater, P::Asymptotic, 42.5, -1.377272045864537, 0.9157859227558285),
        // perm8: ties and a zero, n = 8 ≤ 13: `auto` is SciPy's exhaustive permutation test.
        Ref("perm8", Auto, false, TwoSided, P::Permutation, 12.0, NAN, 0.859375),
        Ref("perm8", Auto, false, Less, P::Permutation, 12.0, NAN, 0.4296875),
        Ref("perm8", Auto, false, Greater, P::Permutation, 12.0, NAN, 0.671875),
        Ref("perm8", Exact, false, TwoSided, P::Exact, 12.0, NAN, 0.8125),
        Ref("perm8", Exact, false, Less, P::Exact, 12.0, NAN, 0.40625),
        Ref("perm8", Exact, false, Greater, P::Exact, 12.0, NAN, 0.65625),
        Ref("perm8", Asy, false, TwoSided, P::Asymptotic, 12.0, -0.3417430630867044, 0.7325442614275862),
        Ref("perm8", Asy, false, Less, P::Asymptotic, 12.0, -0.3417430630867044, 0.3662721307137931),
        Ref("perm8", Asy, false, Greater, P::Asymptotic, 12.0, -0.3417430630867044, 0.633727869286207),
        Ref("perm8", Asy, true, TwoSided, P::Asymptotic, 12.0, -0.25630729731502827, 0.7977135629736372),
        Ref("perm8", Asy, true, Less, P::Asymptotic, 12.0, -0.25630729731502827, 0.3988567814868186),
        Ref("perm8", Asy, true, Greater, P::Asymptotic, 12.0, -0.4271788288583805, 0.6653754598201896),
        // ties10 / ties20: ties but no zeros (`wilcoxon(d)`): permutation test for n ≤ 13, else normal.
        Ref("ties10", Auto, false, TwoSided, P::Permutation, 18.5, NAN, 0.388671875),
        Ref("ties10", Auto, false, Less, P::Permutation, 36.5, NAN, 0.8193359375),
        Ref("ties10", Auto, false, Greater, P::Permutation, 36.5, NAN, 0.1943359375),
        Ref("ties10", Asy, false, Greater, P::Asymptotic, 36.5, 0.9185586535436918, 0.17916323337444012),
        Ref("ties20", Auto, false, TwoSided, P::Asymptotic, 64.5, -1.5122365995234694, 0.1304736833448406),
        Ref("ties20", Auto, false, Less, P::Asymptotic, 145.5, 1.5122365995234694, 0.9347631583275797),
        Ref("ties20", Auto, false, Greater, P::Asymptotic, 145.5, 1.5122365995234694, 0.0652368416724203),
        // binary30: success 1/0 per case as in Table 5; 19 zeros, all |d| tied.
        Ref("binary30", Auto, false, TwoSided, P::Asymptotic, 12.0, -2.1105794120443453, 0.034808478811867126),
        Ref("binary30", Auto, false, Less, P::Asymptotic, 54.0, 2.1105794120443453, 0.9825957605940664),
        Ref("binary30", Auto, false, Greater, P::Asymptotic, 54.0, 2.1105794120443453, 0.017404239405933563),
        Ref("binary30", Asy, true, TwoSided, P::Asymptotic, 12.0, -2.0603275212813847, 0.03936724062349523),
        Ref("binary30", Asy, true, Less, P::Asymptotic, 54.0, 2.160831302807306, 0.9846458134589912),
        Ref("binary30", Asy, true, Greater, P::Asymptotic, 54.0, 2.0603275212813847, 0.019683620311747616),
        // big60: no ties, n = 60 > 50: `auto` is the normal approximation.
        Ref("big60", Auto, false, TwoSided, P::Asymptotic, 830.0, -0.6257362551382533, 0.5314879489046715),
        Ref("big60", Auto, false, Less, P::Asymptotic, 1000.0, 0.6257362551382533, 0.7342560255476642),
        Ref("big60", Auto, false, Greater, P::Asymptotic, 1000.0, 0.6257362551382533, 0.2657439744523358),
        Ref("big60", Asy, true, TwoSided, P::Asymptotic, 830.0, -0.62205545363744, 0.533905405059526),
        Ref("big60", Asy, true, Less, P::Asymptotic, 1000.0, 0.6294170566390666, 0.7354619728760461),
        Ref("big60", Asy, true, Greater, P::Asymptotic, 1000.0, 0.62205545363744, 0.266952702529763),
    ];

    /// The data sets, built exactly as the NumPy script built them.
    #[rustfmt::skip]
    #[allow(clippy::approx_constant)] // 3.14 is a measurement in `exact10`, not π
    fn data(name: &str) -> (Vec<f64>, Vec<f64>) {
        let r6 = |v: f64| (v * 1e6).round() / 1e6;
        match name {
            "exact10" => (
                vec![1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30, 0.45],
                vec![0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29, 0.2],
            ),
            // x = arange(30), y = arange(30) + (arange(30) % 7 − 2.7) · linspace(1, 2, 30).
            "exact30" => (
                (0..30).map(f64::from).collect(),
                (0..30).map(|i| f64::from(i) + (f64::from(i % 7) - 2.7) * (f64::from(i) * (1.0 / 29.0) + 1.0)).collect(),
            ),
            "ties_zeros20" => (
                (1..=20).map(f64::from).collect(),
                vec![3., 2., 1., 6., 5., 8., 5., 10., 7., 12., 11., 16., 9., 16., 18., 16., 20., 15., 22., 23.],
            ),
            // Differences only: y = 0.
            "ties10" => (vec![1., 1., 2., -3., 4., -4., 5., 6., -7., 8.], vec![0.0; 10]),
            "ties20" => (
                vec![1., 1., 2., -3., 4., -4., 5., 6., -7., 8., 9., -10., 11., 12., -13., 14., 15., 16., -17., 18.],
                vec![0.0; 20],
            ),
            "perm8" => (vec![1., 2., 3., 4., 5., 6., 7., 8.], vec![2., 1., 5., 2., 7., 6., 4., 11.]),
            "binary30" => (
                vec![1., 1., 1., 0., 1., 1., 1., 1., 0., 1., 1., 1., 1., 1., 0., 1., 1., 1., 1., 1., 1., 1., 0., 1., 1., 1., 1., 1., 1., 1.],
                vec![1., 0., 1., 0., 0., 1., 1., 0., 1., 1., 0., 1., 1., 0., 0., 1., 1., 0., 1., 1., 1., 0., 1., 1., 1., 0., 1., 1., 0., 1.],
            ),
            // x = round(sin(1.7 i)·3 + 0.01 i, 6), y = round(cos(0.9 i)·3, 6), i = 0..60.
            "big60" => (
                (0..60).map(|i| r6((f64::from(i) * 1.7).sin() * 3.0 + f64::from(i) * 0.01)).collect(),
                (0..60).map(|i| r6((f64::from(i) * 0.9).cos() * 3.0)).collect(),
            ),
            other => panic!("no data set {other}"),
        }
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    #[test]
    fn matches_scipy() {
        for Ref(name, method, correction, alternative, want_method, stat, z, p) in REFS {
            let (x, y) = data(name);
            let opts = WilcoxonOptions {
                alternative: *alternative,
                correction: *correction,
                method: *method,
            };
            let r = wilcoxon(&x, &y, &opts).unwrap();
            let ctx = format!("{name} {opts:?}: got {r:?}, SciPy W={stat} z={z} p={p}");
            assert_eq!(r.method, *want_method, "{ctx}");
            assert!(close(r.statistic, *stat, 1e-12), "{ctx}");
            assert!(close(r.p, *p, 1e-10), "{ctx}");
            assert!(z.is_nan() || close(r.z, *z, 1e-12), "{ctx}");
        }
    }

    #[test]
    fn counts_ties_and_zeros() {
        let (x, y) = data("ties_zeros20");
        let r = wilcoxon(&x, &y, &WilcoxonOptions::paper()).unwrap();
        assert_eq!((r.n_pairs, r.n_nonzero, r.ties), (20, 16, true));
        assert_eq!(r.r_plus + r.r_minus, 16.0 * 17.0 / 2.0);
        let (x, y) = data("exact30");
        let r = wilcoxon(&x, &y, &WilcoxonOptions::default()).unwrap();
        assert_eq!((r.n_pairs, r.n_nonzero, r.ties), (30, 30, false));
    }

    #[test]
    fn normal_cdf_matches_scipy_ndtr() {
        #[rustfmt::skip]
        let table = [
            (-38.0, 0.0), (-20.0, 2.7536241186061556e-89), (-8.5, 9.47953482220325e-18),
            (-6.0, 9.865876450376946e-10), (-5.0, 2.866515718791933e-07), (-3.3, 0.00048342414238377744),
            (-2.0, 0.022750131948179195), (-1.0, 0.15865525393145707), (-0.5, 0.3085375387259869),
            (-0.001, 0.49960105778608893), (0.0, 0.5), (0.3, 0.6179114221889526), (1.0, 0.8413447460685429),
            (1.96, 0.9750021048517795), (2.5, 0.9937903346742238), (4.0, 0.9999683287581669),
            (7.0, 0.9999999999987201), (9.0, 1.0),
        ];
        for (z, want) in table {
            let got = normal_cdf(z);
            let ok = if want == 0.0 {
                got < 1e-300
            } else {
                close(got, want, 1e-13)
            };
            assert!(ok, "Φ({z}) = {got:e}, SciPy {want:e}");
        }
        // Symmetry and monotonicity on a fine grid across the series / continued-fraction seam.
        let mut prev = 0.0;
        for i in -1000..=1000 {
            let z = f64::from(i) * 0.01;
            let p = normal_cdf(z);
            assert!(
                (p + normal_cdf(-z) - 1.0).abs() < 1e-15,
                "Φ({z}) + Φ(−{z}) ≠ 1"
            );
            assert!(p >= prev, "Φ not monotone at {z}");
            prev = p;
        }
        assert!(normal_cdf(f64::NAN).is_nan());
        assert_eq!(normal_cdf(f64::INFINITY), 1.0);
        assert_eq!(normal_cdf(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn errors_and_degenerate_inputs() {
        let o = WilcoxonOptions::paper();
        assert_eq!(
            wilcoxon(&[1.0], &[1.0, 2.0], &o),
            Err(WilcoxonError::LengthMismatch { x: 1, y: 2 })
        );
        assert_eq!(wilcoxon(&[], &[], &o), Err(WilcoxonError::Empty));
        let r = wilcoxon(&[1.0, f64::NAN], &[0.0, 0.0], &o);
        assert!(
            matches!(r, Err(WilcoxonError::NonFinite { index: 1, .. })),
            "{r:?}"
        );
        // All differences zero: nothing ranked, no evidence against H0.
        let r = wilcoxon(&[1.0; 60], &[1.0; 60], &o).unwrap();
        assert_eq!((r.n_nonzero, r.z, r.p, r.statistic), (0, 0.0, 1.0, 0.0));
    }

    #[test]
    fn exact_distribution_is_a_distribution() {
        for n in [0, 1, 5, 20, 60] {
            let pmf = exact_pmf(n);
            assert_eq!(pmf.len(), n * (n + 1) / 2 + 1);
            assert!((pmf.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(
                pmf.iter()
                    .zip(pmf.iter().rev())
                    .all(|(a, b)| (a - b).abs() < 1e-15),
                "symmetric"
            );
        }
        // n = 3: R+ ∈ {0, 1, 2, 3, 3, 4, 5, 6}.
        assert_eq!(
            exact_pmf(3),
            vec![0.125, 0.125, 0.125, 0.25, 0.125, 0.125, 0.125]
        );
    }
}
