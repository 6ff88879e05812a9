//! Latency histograms: an HdrHistogram allocated once at start-up (1 ns to 60 s, 3 significant
//! digits, ≈ 0.1 % resolution), recorded into without allocating, and summarised as the
//! percentiles the reports print.
use hdrhistogram::Histogram;
use serde::Serialize;

/// Highest recordable value, ns (larger values are clamped to it).
pub const MAX_NS: u64 = 60_000_000_000;

/// A preallocated histogram of nanosecond values.
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    h: Histogram<u64>,
}

/// The percentiles of a histogram, ns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Percentiles {
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest value.
    pub max: u64,
    /// Number of values.
    pub count: u64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    /// An empty histogram (this allocates its counts array, ≈ 50 KiB, once).
    pub fn new() -> Self {
        // Start-up only. The bounds are constants that satisfy hdrhistogram's rules (low ≥ 1,
        // high ≥ 2·low, sigfig ≤ 5), so creation cannot fail (the unit test creates one).
        #[allow(clippy::expect_used)]
        let h = Histogram::new_with_bounds(1, MAX_NS, 3).expect("constant, valid histogram bounds");
        Self { h }
    }

    /// Record `ns` (0 counts as 1 ns, above [`MAX_NS`] as `MAX_NS`). Allocation-free.
    #[inline]
    pub fn record(&mut self, ns: u64) {
        self.h.saturating_record(ns.clamp(1, MAX_NS));
    }

    /// Record a signed value, negatives as 1 ns (clock noise on wake-up lateness).
    #[inline]
    pub fn record_signed(&mut self, ns: i64) {
        self.record(ns.max(1) as u64);
    }

    /// Number of values.
    pub fn len(&self) -> u64 {
        self.h.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.h.is_empty()
    }

    /// The percentiles (zeros when empty).
    pub fn percentiles(&self) -> Percentiles {
        if self.h.is_empty() {
            return Percentiles::default();
        }
        Percentiles {
            p50: self.h.value_at_quantile(0.50),
            p90: self.h.value_at_quantile(0.90),
            p99: self.h.value_at_quantile(0.99),
            p999: self.h.value_at_quantile(0.999),
            max: self.h.max(),
            count: self.h.len(),
        }
    }

    /// The underlying histogram, for percentile-distribution output.
    pub fn histogram(&self) -> &Histogram<u64> {
        &self.h
    }

    /// Add every value of `other`.
    pub fn add(&mut self, other: &LatencyHistogram) {
        // Same bounds on both sides, so adding cannot fail.
        let _ = self.h.add(&other.h);
    }

    /// The percentile distribution in HdrHistogram's text format (`.hgrm`, what
    /// `HistogramLogAnalyzer` and the online HdrHistogram plotter read), values in µs, 5 ticks
    /// per half distance, as Java's `outputPercentileDistribution(out, 5, 1000.0)` writes it.
    pub fn hgrm_us(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(s, "{:>12} {:>14} {:>10} {:>14}\n", "Value", "Percentile", "TotalCount", "1/(1-Percentile)");
        let mut total = 0u64;
        if !self.h.is_empty() {
            for v in self.h.iter_quantiles(5) {
                total += v.count_since_last_iteration();
                let q = v.quantile_iterated_to();
                let value = self.h.highest_equivalent(v.value_iterated_to()) as f64 / 1e3;
                if q < 1.0 {
                    let _ = writeln!(s, "{value:12.3} {q:2.12} {total:10} {:14.2}", 1.0 / (1.0 - q));
                } else {
                    let _ = writeln!(s, "{value:12.3} {q:2.12} {total:10}");
                }
            }
        }
        let _ =
            writeln!(s, "#[Mean    = {:12.3}, StdDeviation   = {:12.3}]", self.h.mean() / 1e3, self.h.stdev() / 1e3);
        let _ = writeln!(s, "#[Max     = {:12.3}, Total count    = {:12}]", self.h.max() as f64 / 1e3, self.h.len());
        let _ = writeln!(
            s,
            "#[Buckets = {:12}, SubBuckets     = {:12}]",
            self.h.buckets(),
            self.h.distinct_values() / self.h.buckets().max(1) as usize
        );
        s
    }
}

impl Percentiles {
    /// One line: `p50 … p99 … p99.9 … max … (n)` in ns, for phases well under a microsecond.
    pub fn line_ns(&self) -> String {
        format!(
            "p50 {} ns  p99 {} ns  p99.9 {} ns  max {} ns  (n = {})",
            self.p50, self.p99, self.p999, self.max, self.count
        )
    }

    /// One line: `p50 … p99 … p99.9 … max … (n)` in µs.
    pub fn line_us(&self) -> String {
        let us = |v: u64| v as f64 / 1e3;
        format!(
            "p50 {:.1} µs  p99 {:.1} µs  p99.9 {:.1} µs  max {:.1} µs  (n = {})",
            us(self.p50),
            us(self.p99),
            us(self.p999),
            us(self.max),
            self.count
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_distribution() {
        let mut h = LatencyHistogram::new();
        assert_eq!(h.percentiles(), Percentiles::default());
        for v in 1..=10_000u64 {
            h.record(v * 1000);
        }
        let p = h.percentiles();
        assert_eq!(p.count, 10_000);
        let near = |got: u64, want: u64| (got as f64 - want as f64).abs() <= want as f64 * 1e-3 + 1.0;
        assert!(near(p.p50, 5_000_000), "{p:?}");
        assert!(near(p.p90, 9_000_000), "{p:?}");
        assert!(near(p.p99, 9_900_000), "{p:?}");
        assert!(near(p.p999, 9_990_000), "{p:?}");
        assert!(near(p.max, 10_000_000), "{p:?}");
        let hgrm = h.hgrm_us();
        let rows: Vec<Vec<f64>> = hgrm
            .lines()
            .skip(2)
            .take_while(|l| !l.starts_with('#'))
            .map(|l| l.split_whitespace().map(|v| v.parse().expect("number")).collect())
            .collect();
        assert!(rows.len() > 20);
        let last = rows.last().expect("rows");
        assert_eq!((last[1], last[2]), (1.0, 10_000.0), "ends at percentile 1 with every value");
        assert!(rows.windows(2).all(|w| w[0][0] <= w[1][0] && w[0][1] <= w[1][1]), "monotone");
        let median = rows.iter().find(|r| r[1] >= 0.5).expect("median row");
        assert!((median[0] - 5000.0).abs() < 5.0, "{median:?} (µs)");
        assert!(hgrm.contains("#[Max     =") && hgrm.contains("Total count    =        10000"));
        h.record_signed(-5);
        h.record(u64::MAX);
        assert_eq!(h.len(), 10_002);
        assert!(h.percentiles().max >= MAX_NS);
    }
}
