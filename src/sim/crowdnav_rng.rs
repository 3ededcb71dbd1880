//! A numpy-compatible random generator, so that scenario seeds give CrowdNav's exact cases.
//!
//! CrowdNav seeds numpy's legacy global generator with `np.random.seed(seed)` and draws with
//! `np.random.random()` and `np.random.uniform(low, high)`. This module owns the bit-exact
//! reproduction of those three calls and nothing else (the draw order lives in
//! [`super::scenario`]).
//!
//! How a draw works:
//! 1. `seed(s)` for an integer `s` is MT19937's `init_genrand(s)` (numpy's `_legacy_seeding`
//!    with an `int`), which is what `rand_mt::Mt::new` (the 32-bit MT19937 of rand_mt 5) does;
//! 2. `random()` takes two 32-bit outputs `a`, `b` and returns
//!    `((a >> 5) · 2²⁶ + (b >> 6)) / 2⁵³`, a double in `[0, 1)` with 53 random bits
//!    (numpy's `random_standard_uniform` / `legacy_double`);
//! 3. `uniform(low, high)` is `low + (high − low) · random()` (numpy's `random_uniform`).

use rand_mt::Mt as Mt19937GenRand32;

/// The state of numpy's legacy `RandomState` as CrowdNav uses it (MT19937 plus the 53-bit
/// double conversion). Not a general `rand::Rng`: only the draws CrowdNav makes.
#[derive(Clone, Debug)]
pub(crate) struct NumpyRandom {
    mt: Mt19937GenRand32,
}

impl NumpyRandom {
    /// `np.random.seed(seed)`.
    ///
    /// numpy rejects seeds ≥ 2³²; we keep the low 32 bits, which is identical for every seed
    /// numpy accepts (CrowdNav's largest is `2³² − 1`).
    pub(crate) fn seed(seed: u64) -> Self {
        NumpyRandom {
            mt: Mt19937GenRand32::new(seed as u32),
        }
    }

    /// `np.random.random()`: a uniform double in `[0, 1)`.
    pub(crate) fn random(&mut self) -> f64 {
        let a = u64::from(self.mt.next_u32() >> 5);
        let b = u64::from(self.mt.next_u32() >> 6);
        (a * 67_108_864 + b) as f64 / 9_007_199_254_740_992.0
    }

    /// `np.random.uniform(low, high)`: `low + (high − low) · random()`.
    pub(crate) fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.random()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference values printed by numpy 2.4.6 (an independent implementation):
    // `np.random.seed(0); [np.random.random() for _ in range(3)]`.
    #[test]
    fn matches_numpy_seed_0() {
        let mut rng = NumpyRandom::seed(0);
        assert_eq!(rng.random(), 0.548_813_503_927_324_8);
        assert_eq!(rng.random(), 0.715_189_366_372_419_5);
        assert_eq!(rng.random(), 0.602_763_376_071_643_9);
    }

    // `np.random.seed(1000); [np.random.random() for _ in range(2)]` (CrowdNav's test case 0).
    #[test]
    fn matches_numpy_seed_1000() {
        let mut rng = NumpyRandom::seed(1000);
        assert_eq!(rng.random(), 0.653_589_585_464_609_5);
        assert_eq!(rng.random(), 0.115_006_943_124_405_74);
    }

    // `np.random.seed(0); np.random.uniform(0.5, 3.0)`.
    #[test]
    fn uniform_matches_numpy() {
        let mut rng = NumpyRandom::seed(0);
        assert_eq!(rng.uniform(0.5, 3.0), 1.872_033_759_818_311_9);
    }

    #[test]
    fn random_is_in_unit_interval() {
        let mut rng = NumpyRandom::seed(42);
        for _ in 0..10_000 {
            let x = rng.random();
            assert!((0.0..1.0).contains(&x));
        }
    }
}
