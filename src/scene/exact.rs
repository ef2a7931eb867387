//! Fixed-length arrays in scene files, read whole: `[x, y, z]` with four
//! values is an error naming the key's line, not three values and a fourth
//! dropped (serde's arrays stop reading after their length and toml does not
//! check what is left). Used through `#[serde(deserialize_with = …)]`.

use serde::de::{Deserialize, Deserializer, Error, SeqAccess, Visitor};
use std::fmt;
use std::marker::PhantomData;
use toml::Spanned;

/// `[T; N]` that refuses sequences of any other length.
struct Exact<T, const N: usize>([T; N]);

impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T, const N: usize>(PhantomData<T>);
        impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Visitor<'de> for V<T, N> {
            type Value = Exact<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of exactly {N} values")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = [T::default(); N];
                let mut n = 0;
                while let Some(v) = seq.next_element::<T>()? {
                    if n < N {
                        out[n] = v;
                    }
                    n += 1;
                }
                if n != N {
                    return Err(A::Error::custom(format!(
                        "{n} values where exactly {N} belong{}; give {N}",
                        if N == 3 { " ([x, y, z])" } else { "" }
                    )));
                }
                Ok(Exact(out))
            }
        }
        d.deserialize_seq(V::<T, N>(PhantomData))
    }
}

pub fn xyz<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    Exact::<f64, 3>::deserialize(d).map(|e| e.0)
}

pub fn opt_xyz<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    Option::<Exact<f64, 3>>::deserialize(d).map(|o| o.map(|e| e.0))
}

pub fn opt_points<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 3]>>, D::Error> {
    Option::<Vec<Exact<f64, 3>>>::deserialize(d).map(|o| o.map(|v| v.into_iter().map(|e| e.0).collect()))
}

pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    Exact::<f64, 2>::deserialize(d).map(|e| e.0)
}

pub fn points<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 3]>, D::Error> {
    Vec::<Exact<f64, 3>>::deserialize(d).map(|v| v.into_iter().map(|e| e.0).collect())
}

pub fn spanned_xyz<'de, D: Deserializer<'de>>(d: D) -> Result<Spanned<[f64; 3]>, D::Error> {
    let s = Spanned::<Exact<f64, 3>>::deserialize(d)?;
    Ok(Spanned::new(s.span(), s.into_inner().0))
}

pub fn spanned_count<'de, D: Deserializer<'de>>(d: D) -> Result<Spanned<[i64; 3]>, D::Error> {
    let s = Spanned::<Exact<i64, 3>>::deserialize(d)?;
    Ok(Spanned::new(s.span(), s.into_inner().0))
}
