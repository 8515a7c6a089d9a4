//! xorshift64*: deterministic and dependency-free.

use nalgebra::{DVector, Matrix3, Matrix3xX, Rotation3, Vector3};

/// A deterministic generator: the same seed gives the same sequence on every machine.
pub struct Rng(u64);

impl Rng {
    /// The generator seeded by `seed` (any value, 0 included).
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `[0, 1)`, on the grid of 2⁻⁵³.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[-1, 1)`.
    pub fn signed(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// `n` numbers uniform in `[lo, hi)`.
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(lo, hi)).collect()
    }

    /// Entries uniform in `[-s, s)`.
    pub fn vec3(&mut self, s: f64) -> Vector3<f64> {
        Vector3::new(self.signed(), self.signed(), self.signed()) * s
    }

    /// Entries uniform in `[-s, s)`.
    pub fn dvec(&mut self, n: usize, s: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.signed() * s)
    }

    /// Entries uniform in `[-s, s)`.
    pub fn mat3x(&mut self, n: usize, s: f64) -> Matrix3xX<f64> {
        Matrix3xX::from_fn(n, |_, _| self.signed() * s)
    }

    /// A rotation by a rotation vector with entries uniform in `[-2, 2)`.
    pub fn rotation(&mut self) -> Matrix3<f64> {
        *Rotation3::new(self.vec3(2.0)).matrix()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_reproducibility() {
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        for _ in 0..1000 {
            let x = a.range(-3.0, 2.0);
            assert!((-3.0..2.0).contains(&x));
            assert_eq!(x, b.range(-3.0, 2.0));
            assert!((-1.0..1.0).contains(&a.signed()));
            assert!(a.below(5) < 5);
            b.signed();
            b.below(5);
        }
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
    }
}
