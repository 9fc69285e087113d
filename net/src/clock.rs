//! The wall clock of the messages' `stamp_us` and `received_us` fields.

use std::time::{SystemTime, UNIX_EPOCH};

/// The wall clock, µs since the UNIX epoch (0 if the clock is before it).
pub fn wall_clock_us() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

#[cfg(test)]
mod tests {
    #[test]
    fn after_2020_and_monotone_enough() {
        let a = super::wall_clock_us();
        let b = super::wall_clock_us();
        // 2020-01-01T00:00:00Z in µs.
        assert!(a > 1_577_836_800_000_000, "{a}");
        assert!(b >= a);
    }
}
