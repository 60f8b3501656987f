//! Space-filling designs in the unit cube `[0, 1)^d`, point by point from the index.

use crate::rng::{mix, unit};

/// A design that cannot be built.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DesignError {
    /// More dimensions than the direction numbers cover, or none.
    #[error("{dims} dimensions: a Sobol sequence here has 1 to {max}")]
    Dims {
        /// Dimensions asked for.
        dims: usize,
        /// The most supported.
        max: usize,
    },
    /// No points.
    #[error("a design needs at least one point")]
    Empty,
}

/// The Sobol sequence in `dims` dimensions with the Joe-Kuo D6 direction numbers
/// (new-joe-kuo-6, through the `sobol` crate), 64-bit resolution, in Gray-code order
/// (Antonov and Saleev): point `n` is the XOR of the direction numbers of the set bits
/// of `n ^ (n >> 1)`. Point 0 is the origin; the first `2^m` points form a (t, m, d)-net.
#[derive(Clone, Debug)]
pub struct SobolSequence {
    dirs: Vec<Vec<u64>>,
    /// Digital shift of each dimension (XORed into every point; zero for none).
    shift: Vec<u64>,
}

impl SobolSequence {
    /// The most dimensions supported.
    pub const MAX_DIMS: usize = 100;

    /// The sequence in `dims` dimensions.
    pub fn new(dims: usize) -> Result<Self, DesignError> {
        if dims == 0 || dims > Self::MAX_DIMS {
            return Err(DesignError::Dims { dims, max: Self::MAX_DIMS });
        }
        let params = sobol::params::JoeKuoD6::minimal();
        let dirs = sobol::Sobol::<f64>::init_direction_vals::<u32>(dims, 64, &params);
        Ok(Self { dirs, shift: vec![0; dims] })
    }

    /// The sequence with a random digital shift drawn from `seed` (seed 0: none). A
    /// digital shift XORs one random word into every coordinate of a dimension: the
    /// points stay a net (each stratum still holds one of the first `2^m`), and the
    /// design no longer starts at the origin.
    pub fn shifted(dims: usize, seed: u64) -> Result<Self, DesignError> {
        let mut s = Self::new(dims)?;
        if seed != 0 {
            for (d, x) in s.shift.iter_mut().enumerate() {
                *x = mix(seed ^ mix(d as u64 + 1));
            }
        }
        Ok(s)
    }

    /// Its dimensions.
    pub fn dims(&self) -> usize {
        self.dirs.len()
    }

    /// Point `index` into `out` (`out.len() == dims()`).
    pub fn point(&self, index: u64, out: &mut [f64]) {
        let gray = index ^ (index >> 1);
        for ((o, dirs), shift) in out.iter_mut().zip(&self.dirs).zip(&self.shift) {
            let mut v = *shift;
            let mut bits = gray;
            let mut b = 0;
            while bits != 0 {
                if bits & 1 == 1 {
                    v ^= dirs[b];
                }
                bits >>= 1;
                b += 1;
            }
            *o = v as f64 / 18_446_744_073_709_551_616.0;
        }
    }
}

/// A Latin hypercube of `n` points in `dims` dimensions: in every dimension each of
/// the `n` equal strata holds exactly one point, placed uniformly inside it. The
/// stratum of point `i` in dimension `d` is a keyed permutation of `i` (a bijection on
/// the next power of two, walked until it lands below `n`), so any point is computed
/// from `(seed, i)` alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LatinHypercube {
    n: u64,
    dims: usize,
    seed: u64,
}

impl LatinHypercube {
    /// The design of `n` points in `dims` dimensions drawn with `seed`.
    pub fn new(n: u64, dims: usize, seed: u64) -> Result<Self, DesignError> {
        if n == 0 {
            return Err(DesignError::Empty);
        }
        if dims == 0 {
            return Err(DesignError::Dims { dims, max: usize::MAX });
        }
        Ok(Self { n, dims, seed })
    }

    /// Point `i` (`i < n`) into `out` (`out.len() == dims`).
    pub fn point(&self, i: u64, out: &mut [f64]) {
        for (d, o) in out.iter_mut().enumerate().take(self.dims) {
            let key = mix(self.seed ^ mix(d as u64 + 1));
            let stratum = permute(i, self.n, key);
            let jitter = unit(mix(key ^ mix(i.wrapping_add(0x51_7cc1_b727_220a))));
            *o = (stratum as f64 + jitter) / self.n as f64;
        }
    }
}

/// A keyed permutation of `0..n`: an invertible mix of `bits` bits (multiplication by
/// an odd number, xor-shift and addition, all bijective modulo `2^bits`), applied
/// again while the result is `>= n` (cycle walking keeps it a bijection on `0..n`).
fn permute(i: u64, n: u64, key: u64) -> u64 {
    let bits = 64 - (n - 1).leading_zeros().min(63);
    let mask = if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 };
    let shift = (bits / 2).max(1);
    let round = |mut x: u64| {
        for r in 0..3u64 {
            let k = mix(key.wrapping_add(r));
            x = x.wrapping_mul(k | 1) & mask;
            x ^= x >> shift;
            x = x.wrapping_add(k >> 7) & mask;
        }
        x
    };
    let mut x = round(i);
    while x >= n {
        x = round(x);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobol_matches_the_crates_sequential_generator() {
        // A second route to the same points: the sobol crate's own iterator, which
        // steps by the rightmost zero bit. Exact (the same integers, scaled by 2^-64).
        let params = sobol::params::JoeKuoD6::minimal();
        let seq = SobolSequence::new(12).unwrap();
        let mut p = vec![0.0; 12];
        for (n, q) in sobol::Sobol::<f64>::new(12, &params).take(3000).enumerate() {
            seq.point(n as u64, &mut p);
            for (a, b) in p.iter().zip(&q) {
                assert!((a - b).abs() <= f64::EPSILON, "point {n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn sobol_points_stratify_every_dimension() {
        // The net property in one dimension: of the first 2^m points, exactly one lies in
        // each interval [k 2^-m, (k+1) 2^-m), in every dimension. And the first points of
        // dimension 1 are the van der Corput sequence in Gray-code order.
        let seq = SobolSequence::new(30).unwrap();
        let m = 10;
        let n = 1usize << m;
        let mut counts = vec![vec![0u32; n]; 30];
        let mut p = vec![0.0; 30];
        for i in 0..n as u64 {
            seq.point(i, &mut p);
            for (d, x) in p.iter().enumerate() {
                assert!((0.0..1.0).contains(x));
                counts[d][(x * n as f64) as usize] += 1;
            }
        }
        assert!(counts.iter().all(|c| c.iter().all(|&k| k == 1)));
        let first: Vec<f64> = (0..4)
            .map(|i| {
                seq.point(i, &mut p);
                p[0]
            })
            .collect();
        for (a, b) in first.iter().zip([0.0, 0.5, 0.75, 0.25]) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn shifted_sobol_points_still_stratify() {
        let seq = SobolSequence::shifted(5, 99).unwrap();
        let n = 256usize;
        let mut counts = vec![vec![0u32; n]; 5];
        let mut p = vec![0.0; 5];
        for i in 0..n as u64 {
            seq.point(i, &mut p);
            for (d, x) in p.iter().enumerate() {
                counts[d][(x * n as f64) as usize] += 1;
            }
        }
        assert!(counts.iter().all(|c| c.iter().all(|&k| k == 1)));
        seq.point(0, &mut p);
        assert!(p.iter().all(|&x| x > 0.0));
    }

    #[test]
    fn sobol_rejects_unsupported_dimensions() {
        assert!(SobolSequence::new(0).is_err());
        assert!(SobolSequence::new(101).is_err());
    }

    #[test]
    fn latin_hypercube_puts_one_point_in_each_stratum() {
        for n in [1u64, 2, 7, 64, 1000, 1025] {
            let lhs = LatinHypercube::new(n, 5, 42).unwrap();
            let mut seen = vec![vec![false; n as usize]; 5];
            let mut p = [0.0; 5];
            for i in 0..n {
                lhs.point(i, &mut p);
                for (d, x) in p.iter().enumerate() {
                    assert!((0.0..1.0).contains(x));
                    let k = (x * n as f64) as usize;
                    assert!(!seen[d][k], "n = {n}: stratum {k} of dimension {d} twice");
                    seen[d][k] = true;
                }
            }
        }
    }

    #[test]
    fn latin_hypercube_is_reproducible_and_depends_on_the_seed() {
        let (a, b) =
            (LatinHypercube::new(100, 3, 1).unwrap(), LatinHypercube::new(100, 3, 2).unwrap());
        let (mut p, mut q, mut r) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let mut differ = 0;
        for i in 0..100 {
            a.point(i, &mut p);
            a.point(i, &mut q);
            b.point(i, &mut r);
            assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits));
            differ += usize::from(p.iter().zip(&r).any(|(x, y)| (x - y).abs() > 1e-12));
        }
        assert!(differ > 90);
    }
}
