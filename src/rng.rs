//! A small seeded generator: xoshiro256** seeded through splitmix64. The plant draws its
//! noise from it, and the tests of every layer their random cases.
//!
//! Written here (not taken from a crate) so that its state is four plain `u64`s that the FMU
//! state can serialize, and so that its output can never change under a dependency update:
//! a seed names one noise sequence for good.

/// splitmix64: expands one seed into well-mixed words (used only for seeding).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    pub state: u64,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// xoshiro256** (Blackman and Vigna): 256 bits of state, period 2^256 - 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Xoshiro256 {
    pub s: [u64; 4],
}

impl Xoshiro256 {
    /// A generator seeded from `seed` through splitmix64 (which never yields the all-zero
    /// state xoshiro must avoid, for any seed, in practice).
    pub fn from_seed(seed: u64) -> Self {
        let mut sm = SplitMix64::new(seed);
        let mut s = [0u64; 4];
        for w in &mut s {
            *w = sm.next_u64();
        }
        if s == [0; 4] {
            // Unreachable for splitmix64 output, kept so the invariant holds by construction.
            s[0] = 1;
        }
        Self { s }
    }

    /// A generator with a given raw state (e.g. read back from a serialized FMU state).
    /// The all-zero state is rejected because the generator would then output only zeros.
    pub fn from_state(s: [u64; 4]) -> Option<Self> {
        (s != [0; 4]).then_some(Self { s })
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1), with 53 random bits.
    pub fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [-a, a) (exactly 0 when a = 0).
    pub fn uniform_symmetric(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next_unit() - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // First outputs for seed 0 as published with the reference implementation
        // (splitmix64.c by Vigna).
        let mut sm = SplitMix64::new(0);
        assert_eq!(sm.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(sm.next_u64(), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(sm.next_u64(), 0x06c4_5d18_8009_454f);
    }

    #[test]
    fn xoshiro_matches_its_definition_on_a_known_state() {
        // With s = [1, 2, 3, 4] the first output is rotl(2 * 5, 7) * 9 = 1280 * 9 = 11520,
        // the second follows from the documented state update.
        let mut x = Xoshiro256::from_state([1, 2, 3, 4]).unwrap();
        assert_eq!(x.next_u64(), 11520);
        assert_eq!(x.s, [7, 0, 262146, 211106232532992]);
        assert_eq!(x.next_u64(), 0);
        assert_eq!(x.next_u64(), 1509978240);
    }

    #[test]
    fn zero_state_is_rejected() {
        assert!(Xoshiro256::from_state([0; 4]).is_none());
    }

    #[test]
    fn same_seed_same_sequence_different_seed_different() {
        let mut a = Xoshiro256::from_seed(42);
        let mut b = Xoshiro256::from_seed(42);
        let mut c = Xoshiro256::from_seed(43);
        let xa: Vec<u64> = (0..16).map(|_| a.next_u64()).collect();
        let xb: Vec<u64> = (0..16).map(|_| b.next_u64()).collect();
        let xc: Vec<u64> = (0..16).map(|_| c.next_u64()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn uniform_has_the_asked_range_mean_and_variance() {
        let mut x = Xoshiro256::from_seed(7);
        let a = 1e-3;
        let n = 200_000;
        let (mut sum, mut sum2, mut lo, mut hi) = (0.0, 0.0, f64::MAX, f64::MIN);
        for _ in 0..n {
            let v = x.uniform_symmetric(a);
            sum += v;
            sum2 += v * v;
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        assert!(lo >= -a && hi < a, "range [{lo}, {hi}]");
        // Extremes are reached to within 0.1 % of the amplitude.
        assert!(lo < -0.999 * a && hi > 0.999 * a, "range [{lo}, {hi}]");
        // Standard error of the mean is a / sqrt(3 n) ~ 1.3e-6; allow 5 of them.
        assert!(
            mean.abs() < 5.0 * a / (3.0 * n as f64).sqrt(),
            "mean {mean}"
        );
        // Variance of U(-a, a) is a²/3.
        assert!((var / (a * a / 3.0) - 1.0).abs() < 0.01, "variance {var}");
    }
}
