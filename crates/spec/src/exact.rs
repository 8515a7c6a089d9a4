//! Fixed-length arrays that refuse extra elements: serde's `[T; N]` reads the first `N`
//! elements of a TOML array and ignores the rest (`position = [0, 1, 2, "junk"]` would load).
//! Fields use `#[serde(deserialize_with = "exact")]` (the scenario's here, a sweep's in
//! softgrasp-scenario).

use serde::Deserializer;
use serde::de::{self, DeserializeSeed, IgnoredAny, SeqAccess, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// A value whose arrays, at every level, must have exactly their length.
pub trait ExactLen: Sized {
    /// Reads the value, each of its arrays of exactly its length.
    fn deserialize_exact<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
}

/// `#[serde(deserialize_with = "exact")]`: `T` with every array of exactly its length.
pub fn exact<'de, D: Deserializer<'de>, T: ExactLen>(d: D) -> Result<T, D::Error> {
    T::deserialize_exact(d)
}

/// Optional fields: `#[serde(default, deserialize_with = "exact_option")]`.
pub fn exact_option<'de, D: Deserializer<'de>, T: ExactLen>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize_exact(d).map(Some)
}

impl ExactLen for f64 {
    fn deserialize_exact<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        serde::Deserialize::deserialize(d)
    }
}

/// One element, read through [`ExactLen`].
struct Element<T>(PhantomData<T>);

impl<'de, T: ExactLen> DeserializeSeed<'de> for Element<T> {
    type Value = T;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<T, D::Error> {
        T::deserialize_exact(d)
    }
}

struct ArrayVisitor<T, const N: usize>(PhantomData<T>);

impl<'de, T: ExactLen, const N: usize> Visitor<'de> for ArrayVisitor<T, N> {
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of exactly {N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
        let mut items = Vec::with_capacity(N);
        while let Some(item) = seq.next_element_seed(Element::<T>(PhantomData))? {
            items.push(item);
            if items.len() == N {
                let mut extra = 0;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(de::Error::invalid_length(N + extra, &self));
                }
            }
        }
        let found = items.len();
        items.try_into().map_err(|_| de::Error::invalid_length(found, &self))
    }
}

impl<T: ExactLen, const N: usize> ExactLen for [T; N] {
    fn deserialize_exact<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(ArrayVisitor::<T, N>(PhantomData))
    }
}

struct VecVisitor<T>(PhantomData<T>);

impl<'de, T: ExactLen> Visitor<'de> for VecVisitor<T> {
    type Value = Vec<T>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an array")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element_seed(Element::<T>(PhantomData))? {
            items.push(item);
        }
        Ok(items)
    }
}

impl<T: ExactLen> ExactLen for Vec<T> {
    fn deserialize_exact<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(VecVisitor::<T>(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::exact;

    #[derive(Debug, serde::Deserialize)]
    struct Probe {
        #[serde(deserialize_with = "exact")]
        v: [f64; 3],
        #[serde(default, deserialize_with = "exact")]
        m: Vec<[f64; 2]>,
    }

    fn read(text: &str) -> Result<Probe, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    #[test]
    fn wrong_lengths_are_refused_at_every_level() {
        let ok = read("v = [1, 2, 3]\nm = [[1, 2]]").unwrap();
        assert_eq!((ok.v, ok.m), ([1.0, 2.0, 3.0], vec![[1.0, 2.0]]));
        let extra = read("v = [1, 2, 3, 4]").unwrap_err();
        assert!(extra.contains("invalid length 4, expected an array of exactly 3"), "{extra}");
        let junk = read("v = [0, 1.19, 0.64, \"junk\"]").unwrap_err();
        assert!(junk.contains("invalid length 4"), "{junk}");
        assert!(read("v = [1, 2]").unwrap_err().contains("invalid length 2"));
        let inner = read("v = [1, 2, 3]\nm = [[1, 2], [1, 2, 3]]").unwrap_err();
        assert!(inner.contains("invalid length 3, expected an array of exactly 2"), "{inner}");
        // A TOML table's value (a sweep's changed scenario) reads the same way.
        let table: toml::Table = toml::from_str("v = [1, 2, 3, 4]").unwrap();
        let err = toml::Value::Table(table).try_into::<Probe>().unwrap_err().to_string();
        assert!(err.contains("invalid length 4"), "{err}");
    }
}
