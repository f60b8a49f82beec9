//! The distributions of `[[vary]]` entries and their sampling.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// How one varied field is drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case")]
pub enum Dist {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal with `mean` and `std`, optionally truncated to `[low, high]` (by rejection).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (of the untruncated normal).
        std: f64,
        /// Lower truncation bound.
        low: Option<f64>,
        /// Upper truncation bound.
        high: Option<f64>,
    },
    /// `exp` of a uniform on `[ln low, ln high]`; `0 < low ≤ high`.
    LogUniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// A fixed list, enumerated by the run index (zipped with the other lists, or a Cartesian
    /// grid with `grid = true`).
    List {
        /// The values.
        values: Vec<f64>,
    },
}

/// Smallest probability a truncation interval of a normal may keep.
pub const MIN_TRUNCATED_MASS: f64 = 1e-3;

/// Most rejection attempts for a truncated normal (never reached with the mass above).
const MAX_TRIES: usize = 1_000_000;

impl Dist {
    /// Draws one value from the run's stream. Lists are not drawn (see `Sweep::draw`).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match self {
            Dist::Uniform { low, high } => {
                let u: f64 = rng.random();
                (low + (high - low) * u).clamp(*low, *high)
            }
            Dist::LogUniform { low, high } => {
                let u: f64 = rng.random();
                let (a, b) = (low.ln(), high.ln());
                (a + (b - a) * u).exp().clamp(*low, *high)
            }
            Dist::Normal {
                mean,
                std,
                low,
                high,
            } => {
                let lo = low.unwrap_or(f64::NEG_INFINITY);
                let hi = high.unwrap_or(f64::INFINITY);
                let mut x = *mean;
                for _ in 0..MAX_TRIES {
                    let z: f64 = StandardNormal.sample(rng);
                    x = mean + std * z;
                    if x >= lo && x <= hi {
                        return x;
                    }
                }
                x.clamp(lo, hi)
            }
            Dist::List { values } => values[0],
        }
    }

    /// The distribution's name in files.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Dist::Uniform { .. } => "uniform",
            Dist::Normal { .. } => "normal",
            Dist::LogUniform { .. } => "log_uniform",
            Dist::List { .. } => "list",
        }
    }

    /// A value of the distribution, used to check that its field accepts numbers.
    pub(crate) fn representative(&self) -> f64 {
        match self {
            Dist::Uniform { low, .. } | Dist::LogUniform { low, .. } => *low,
            Dist::Normal { mean, .. } => *mean,
            Dist::List { values } => values[0],
        }
    }
}

/// The random stream of one run for one purpose (`slot`): ChaCha8 keyed by the sweep seed and
/// the slot, on stream number `index`. It depends on nothing else, so the draws of run `index`
/// do not depend on the thread that runs it, on the other runs or on the number of runs.
#[must_use]
pub fn stream(seed: u64, slot: u64, index: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&slot.to_le_bytes());
    key[16..24].copy_from_slice(b"dzctlswp");
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(index);
    rng
}

/// The sensor seed of run `index`.
#[must_use]
pub fn run_seed(seed: u64, index: u64) -> u64 {
    stream(seed, fnv1a(b"sensor.seed"), index).next_u64()
}

/// 64-bit FNV-1a of `bytes`.
#[must_use]
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// erfc(x), Numerical Recipes' Chebyshev fit (fractional error below 1.2e-7): enough to check
/// how much of a normal a truncation interval keeps.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let ans = t * poly.exp();
    if x >= 0.0 {
        ans
    } else {
        2.0 - ans
    }
}

/// P(a ≤ Z ≤ b) for a standard normal Z, without cancellation in either tail.
#[must_use]
pub fn standard_normal_mass(a: f64, b: f64) -> f64 {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    if a >= 0.0 {
        // upper tail: Q(a) − Q(b)
        0.5 * (erfc(a * s) - erfc(b * s))
    } else if b <= 0.0 {
        0.5 * (erfc(-b * s) - erfc(-a * s))
    } else {
        1.0 - 0.5 * erfc(-a * s) - 0.5 * erfc(b * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_mass_matches_known_values() {
        assert!((standard_normal_mass(-1.0, 1.0) - 0.682_689_49).abs() < 1e-6);
        assert!((standard_normal_mass(f64::NEG_INFINITY, 0.0) - 0.5).abs() < 1e-7);
        assert!((standard_normal_mass(3.0, f64::INFINITY) - 1.349_898e-3).abs() < 1e-8);
        assert!((standard_normal_mass(f64::NEG_INFINITY, -3.0) - 1.349_898e-3).abs() < 1e-8);
        assert!(standard_normal_mass(9.0, 10.0) < 1e-15);
    }

    #[test]
    fn streams_differ_by_seed_slot_and_index() {
        let a = stream(1, 2, 3).next_u64();
        assert_eq!(a, stream(1, 2, 3).next_u64());
        assert_ne!(a, stream(2, 2, 3).next_u64());
        assert_ne!(a, stream(1, 3, 3).next_u64());
        assert_ne!(a, stream(1, 2, 4).next_u64());
    }
}
