//! Golden-output tests (RTIC's kind): fixed drawn episodes, each summed into a short digest
//! that a committed file holds. The property tests say what is *right*; a golden file says the
//! output did not change beyond rounding, which is how cargo-mutants' survivors that only hold
//! back more than needed, or search another way, are seen. A deliberate change re-blesses the
//! file after the property tests pass (`RG_BLESS=1 cargo test -p rg-core --lib <test>`), and
//! its commit says why the output changed.

/// Agreement asked of each digest value: relative, with an absolute floor (rounding only).
pub const TOLERANCE: f64 = 1e-10;

/// SplitMix64: the draws are the same on every machine and build.
pub struct Draw(pub u64);

impl Draw {
    /// The next 64 bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// `true` with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }
}

/// One episode's digest: its kind, its index, its values.
pub type Digest = (usize, usize, std::vec::Vec<f64>);

fn format(test: &str, digests: &[Digest]) -> std::string::String {
    use core::fmt::Write;
    let mut out = std::format!(
        "# rg-core {test}: kind episode, then the digest values (see its source). Re-bless:\n\
         # RG_BLESS=1 cargo test -p rg-core --lib {test}\n"
    );
    for (kind, e, d) in digests {
        let _ = write!(out, "{kind} {e}");
        for v in d {
            let _ = write!(out, " {v:.17e}");
        }
        out.push('\n');
    }
    out
}

/// Compare `now` with the golden file's text `golden` (the test `test`'s, at `path` under the
/// crate), or write it there when `RG_BLESS` is set.
pub fn check(test: &str, path: &str, golden: &str, now: &[Digest]) {
    if std::env::var_os("RG_BLESS").is_some() {
        let path = std::format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
        std::fs::write(path, format(test, now)).expect("write the golden file");
        return;
    }
    let golden: std::vec::Vec<std::vec::Vec<f64>> = golden
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| l.split_whitespace().map(|v| v.parse().expect("a number")).collect())
        .collect();
    assert_eq!(golden.len(), now.len(), "episodes in {path}");
    for ((kind, e, d), g) in now.iter().zip(&golden) {
        assert_eq!((g[0], g[1]), (*kind as f64, *e as f64), "episode order");
        assert_eq!(d.len() + 2, g.len(), "digest values, kind {kind}, episode {e}");
        for (j, (v, w)) in d.iter().zip(&g[2..]).enumerate() {
            assert!(
                (v - w).abs() <= TOLERANCE * w.abs().max(1.0),
                "{test}: kind {kind}, episode {e}, digest value {j}: {v:e}, golden {w:e} (see {path} to re-bless)"
            );
        }
    }
}
