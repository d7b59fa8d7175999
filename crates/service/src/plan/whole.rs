//! Integer fields take any JSON number with no fractional part (`9` and `9.0`), as JSON
//! Schema's `integer` (and so the OpenAPI document) defines them; `null` is "not given".

use serde::de::Error;
use serde::{Deserialize, Deserializer};

fn convert<T: TryFrom<u64>, E: Error>(x: f64) -> Result<T, E> {
    if x.fract() != 0.0 || x < 0.0 || x > u64::MAX as f64 {
        return Err(E::custom(format!("expected a whole non-negative number, got {x}")));
    }
    T::try_from(x as u64).map_err(|_| E::custom(format!("{x} is too large")))
}

pub fn required<'de, D: Deserializer<'de>, T: TryFrom<u64>>(d: D) -> Result<T, D::Error> {
    convert(f64::deserialize(d)?)
}

pub fn option<'de, D: Deserializer<'de>, T: TryFrom<u64>>(d: D) -> Result<Option<T>, D::Error> {
    Option::<f64>::deserialize(d)?.map(convert).transpose()
}
