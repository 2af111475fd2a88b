//! Named, independent random streams derived from one scenario seed.
//!
//! Every component that needs randomness asks for its own stream by name
//! (`"waves"`, `"wind"`, `"gps.3"`, ...). Streams are independent of each other
//! and of the order in which they are requested, so adding a new consumer never
//! changes the numbers an existing one sees.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The random generator type used everywhere in Lagoon.
pub type StreamRng = ChaCha8Rng;

/// Factory of named random streams for one seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RngStreams {
    seed: u64,
}

impl RngStreams {
    /// Streams for `seed`.
    pub fn new(seed: u64) -> Self {
        Self { seed }
    }

    /// The seed these streams derive from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The stream called `name`: the same `(seed, name)` always gives the same sequence.
    pub fn stream(&self, name: &str) -> StreamRng {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&self.seed.to_le_bytes());
        key[8..16].copy_from_slice(&fnv1a(name.as_bytes(), 0xcbf2_9ce4_8422_2325).to_le_bytes());
        key[16..24].copy_from_slice(&fnv1a(name.as_bytes(), 0x8422_2325_cbf2_9ce4).to_le_bytes());
        key[24..32].copy_from_slice(&(name.len() as u64).to_le_bytes());
        ChaCha8Rng::from_seed(key)
    }
}

/// 64-bit FNV-1a hash with a configurable offset basis.
fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    bytes.iter().fold(basis, |hash, &b| {
        (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_are_reproducible_and_independent() {
        let streams = RngStreams::new(7);
        let a: Vec<u64> = (0..4).map(|_| streams.stream("waves").random()).collect();
        let mut s1 = streams.stream("waves");
        let mut s2 = streams.stream("wind");
        let x: u64 = s1.random();
        let y: u64 = s2.random();
        assert_eq!(a[0], x);
        assert_ne!(x, y);
        assert_ne!(
            RngStreams::new(8).stream("waves").random::<u64>(),
            RngStreams::new(7).stream("waves").random::<u64>()
        );
    }
}
