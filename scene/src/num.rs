//! Numbers and fixed-length vectors as the formats write them: JSON numbers
//! converted to finite `f32`, arrays of an exact length. Used through
//! `#[serde(deserialize_with = ...)]`, so errors carry the field's path.

use serde::de::{Deserialize, Deserializer, Error as _};

/// A JSON number that is finite as `f32` (converted with `as`, round to nearest).
struct Num(f32);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let x = f64::deserialize(d)?;
        let y = x as f32;
        if !y.is_finite() {
            return Err(D::Error::custom(format!(
                "{x} is not a finite 32-bit number"
            )));
        }
        Ok(Num(y))
    }
}

/// An array of exactly `N` numbers (`N` from the field's type).
pub(crate) struct Vector<const N: usize>(pub(crate) [f32; N]);

impl<'de, const N: usize> Deserialize<'de> for Vector<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<Num>::deserialize(d)?;
        if v.len() != N {
            return Err(D::Error::custom(format!(
                "expected {N} numbers, got {}",
                v.len()
            )));
        }
        let mut out = [0.0; N];
        for (o, n) in out.iter_mut().zip(v) {
            *o = n.0;
        }
        Ok(Vector(out))
    }
}

/// A finite `f32` field.
pub(crate) fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    Num::deserialize(d).map(|n| n.0)
}

/// An `[f32; N]` field.
pub(crate) fn vector<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<[f32; N], D::Error> {
    Vector::<N>::deserialize(d).map(|v| v.0)
}

/// A list of `[f32; N]`.
pub(crate) fn vectors<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Vec<[f32; N]>, D::Error> {
    Ok(Vec::<Vector<N>>::deserialize(d)?
        .into_iter()
        .map(|v| v.0)
        .collect())
}

/// A 3×3 matrix as three rows of three numbers, row-major.
pub(crate) fn matrix3<'de, D: Deserializer<'de>>(d: D) -> Result<[[f32; 3]; 3], D::Error> {
    let rows = Vec::<Vector<3>>::deserialize(d)?;
    if rows.len() != 3 {
        return Err(D::Error::custom(format!(
            "expected 3 rows of 3 numbers, got {} rows",
            rows.len()
        )));
    }
    Ok([rows[0].0, rows[1].0, rows[2].0])
}

/// An optional `[f32; N]` field (use with `#[serde(default)]`).
pub(crate) fn opt_vector<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f32; N]>, D::Error> {
    Vector::<N>::deserialize(d).map(|v| Some(v.0))
}

/// A rotation matrix, row-major, written either as 9 numbers
/// `[r11, r12, r13, r21, .., r33]` or as 3 rows of 3 numbers. Whether it is a
/// rotation is not checked here (see the crate docs).
pub(crate) fn rotation<'de, D: Deserializer<'de>>(d: D) -> Result<[[f32; 3]; 3], D::Error> {
    let v = Vec::<serde_json::Value>::deserialize(d)?;
    let num = |x: &serde_json::Value, at: String| -> Result<f32, D::Error> {
        let f = x
            .as_f64()
            .ok_or_else(|| D::Error::custom(format!("{at}: {x} is not a number")))?;
        let y = f as f32;
        if !y.is_finite() {
            return Err(D::Error::custom(format!(
                "{at}: {f} is not a finite 32-bit number"
            )));
        }
        Ok(y)
    };
    let mut out = [[0.0f32; 3]; 3];
    if v.len() == 9 && v.iter().all(|x| !x.is_array()) {
        for (k, x) in v.iter().enumerate() {
            out[k / 3][k % 3] = num(x, format!("element {k}"))?;
        }
        return Ok(out);
    }
    if v.len() == 3 && v.iter().all(|x| x.is_array()) {
        for (i, row) in v.iter().enumerate() {
            let row = row.as_array().map(Vec::as_slice).unwrap_or(&[]);
            if row.len() != 3 {
                return Err(D::Error::custom(format!(
                    "row {i}: expected 3 numbers, got {}",
                    row.len()
                )));
            }
            for (j, x) in row.iter().enumerate() {
                out[i][j] = num(x, format!("row {i} element {j}"))?;
            }
        }
        return Ok(out);
    }
    Err(D::Error::custom(
        "expected 9 numbers (row-major) or 3 rows of 3 numbers",
    ))
}

/// An optional rotation (see [`rotation`]; use with `#[serde(default)]`).
pub(crate) fn opt_rotation<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<[[f32; 3]; 3]>, D::Error> {
    rotation(d).map(Some)
}

/// An optional 3×3 matrix as three rows (see [`matrix3`]; use with `#[serde(default)]`).
pub(crate) fn opt_matrix3<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<[[f32; 3]; 3]>, D::Error> {
    matrix3(d).map(Some)
}
