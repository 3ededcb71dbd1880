//! The ε schedule and the per-episode seeds.

/// ε of RL episode `episode` (0-based): linear from `start` to `end` over `decay` episodes,
/// then `end`.
pub fn epsilon(episode: usize, start: f64, end: f64, decay: usize) -> f64 {
    if decay == 0 || episode >= decay {
        end
    } else {
        start + (end - start) * episode as f64 / decay as f64
    }
}

/// A seed for stream `stream` at step `k` of a run seeded `seed` (SplitMix64 of the three), so
/// that every episode's randomness is a pure function of (seed, episode) and a resumed run
/// needs no generator state.
pub fn derive_seed(seed: u64, stream: u64, k: u64) -> u64 {
    let mut z =
        seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ k.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_decays_linearly_then_stays() {
        assert_eq!(epsilon(0, 0.5, 0.1, 5000), 0.5);
        assert!((epsilon(2500, 0.5, 0.1, 5000) - 0.3).abs() < 1e-12);
        assert_eq!(epsilon(5000, 0.5, 0.1, 5000), 0.1);
        assert_eq!(epsilon(9999, 0.5, 0.1, 5000), 0.1);
    }

    #[test]
    fn derived_seeds_differ_by_stream_and_step() {
        assert_ne!(derive_seed(0, 1, 0), derive_seed(0, 1, 1));
        assert_ne!(derive_seed(0, 1, 0), derive_seed(0, 2, 0));
        assert_eq!(derive_seed(7, 3, 9), derive_seed(7, 3, 9));
    }
}
