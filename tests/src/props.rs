//! The seeded proptest runner of every property test (feature `props`).
//!
//! A run is repeatable: the seed is fixed (2026) unless `PFC_PROPTEST_SEED=N` asks for other
//! inputs, and `PFC_PROPTEST_SCALE=K` multiplies the number of cases (default 1). Nothing is
//! persisted between runs.

use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// `PFC_PROPTEST_SCALE`, 1 if unset or not a number.
pub fn scale() -> u32 {
    std::env::var("PFC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

/// A runner of `cases` × [`scale`] cases with a fixed seed, so that a CI run is repeatable;
/// `PFC_PROPTEST_SEED=N` tries other inputs.
pub fn runner(cases: u32) -> TestRunner {
    let seed: u64 = std::env::var("PFC_PROPTEST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2026);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config {
        cases: cases * scale(),
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
}
