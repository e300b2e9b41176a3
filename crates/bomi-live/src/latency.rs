//! Latency statistics of the frame path without allocating per sample: a fixed
//! histogram for percentiles over a whole session, and a window (count, mean, max) for
//! the live status line.
//!
//! The histogram has 100 ns bins up to 1 ms and 10 µs bins from 1 ms to 100 ms; longer
//! samples go to an overflow count (their percentile reads as the largest sample). A
//! percentile is the upper edge of its bin, capped by the largest sample, so it is never
//! below the true value and at most one bin above it.

use std::time::Duration;

/// Width of the fine bins, ns.
const FINE_NS: u64 = 100;
/// Fine bins: 0 to 1 ms.
const FINE_BINS: usize = 10_000;
/// Width of the coarse bins, ns.
const COARSE_NS: u64 = 10_000;
/// Coarse bins: 1 ms to 100 ms.
const COARSE_BINS: usize = 9_900;
/// Where the coarse bins start, ns.
const COARSE_START_NS: u64 = FINE_NS * FINE_BINS as u64;

/// A latency histogram (allocated once, by [`LatencyHistogram::new`]).
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    bins: Vec<u64>,
    overflow: u64,
    count: u64,
    sum_ns: u128,
    max_ns: u64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram::new()
    }
}

impl LatencyHistogram {
    /// An empty histogram.
    pub fn new() -> LatencyHistogram {
        LatencyHistogram {
            bins: vec![0; FINE_BINS + COARSE_BINS],
            overflow: 0,
            count: 0,
            sum_ns: 0,
            max_ns: 0,
        }
    }

    /// Adds one sample.
    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        let bin = if ns < COARSE_START_NS {
            Some((ns / FINE_NS) as usize)
        } else {
            let k = ((ns - COARSE_START_NS) / COARSE_NS) as usize;
            (k < COARSE_BINS).then_some(FINE_BINS + k)
        };
        match bin {
            Some(b) => self.bins[b] += 1,
            None => self.overflow += 1,
        }
        self.count += 1;
        self.sum_ns += u128::from(ns);
        self.max_ns = self.max_ns.max(ns);
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The largest sample.
    pub fn max(&self) -> Duration {
        Duration::from_nanos(self.max_ns)
    }

    /// The mean sample (zero when empty).
    pub fn mean(&self) -> Duration {
        if self.count == 0 {
            return Duration::ZERO;
        }
        Duration::from_nanos((self.sum_ns / u128::from(self.count)) as u64)
    }

    /// The `q` quantile (`0 ≤ q ≤ 1`, e.g. 0.99), `None` when empty or `q` is outside.
    pub fn quantile(&self, q: f64) -> Option<Duration> {
        if self.count == 0 || !(0.0..=1.0).contains(&q) {
            return None;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0u64;
        for (b, &c) in self.bins.iter().enumerate() {
            seen += c;
            if seen >= rank {
                let upper = if b < FINE_BINS {
                    (b as u64 + 1) * FINE_NS
                } else {
                    COARSE_START_NS + ((b - FINE_BINS) as u64 + 1) * COARSE_NS
                };
                return Some(Duration::from_nanos(upper.min(self.max_ns)));
            }
        }
        Some(self.max())
    }
}

/// Count, mean and maximum of the samples since the last [`LatencyWindow::take`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LatencyWindow {
    /// Samples in the window.
    pub count: u64,
    sum_ns: u128,
    max_ns: u64,
}

impl LatencyWindow {
    /// Adds one sample.
    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        self.count += 1;
        self.sum_ns += u128::from(ns);
        self.max_ns = self.max_ns.max(ns);
    }

    /// The mean (zero when empty).
    pub fn mean(&self) -> Duration {
        if self.count == 0 {
            return Duration::ZERO;
        }
        Duration::from_nanos((self.sum_ns / u128::from(self.count)) as u64)
    }

    /// The largest sample.
    pub fn max(&self) -> Duration {
        Duration::from_nanos(self.max_ns)
    }

    /// Returns the window and starts a new one.
    pub fn take(&mut self) -> LatencyWindow {
        std::mem::take(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_within_one_bin_above() {
        let mut h = LatencyHistogram::new();
        assert_eq!(h.quantile(0.5), None);
        for us in 1..=1000u64 {
            h.record(Duration::from_micros(us));
        }
        let p50 = h.quantile(0.5).unwrap();
        assert!(p50 >= Duration::from_micros(500) && p50 <= Duration::from_nanos(500_100));
        let p99 = h.quantile(0.99).unwrap();
        assert!(p99 >= Duration::from_micros(990) && p99 <= Duration::from_micros(1000));
        assert_eq!(h.quantile(1.0).unwrap(), Duration::from_micros(1000));
        assert_eq!(h.count(), 1000);
        assert_eq!(h.mean(), Duration::from_nanos(500_500));
        h.record(Duration::from_millis(50));
        h.record(Duration::from_secs(3));
        assert_eq!(h.quantile(1.0).unwrap(), Duration::from_secs(3));
        assert_eq!(h.max(), Duration::from_secs(3));
        assert_eq!(h.quantile(1.5), None);
    }

    #[test]
    fn the_window_resets() {
        let mut w = LatencyWindow::default();
        w.record(Duration::from_micros(10));
        w.record(Duration::from_micros(30));
        let t = w.take();
        assert_eq!(
            (t.count, t.mean(), t.max()),
            (2, Duration::from_micros(20), Duration::from_micros(30))
        );
        assert_eq!(w.count, 0);
    }
}
