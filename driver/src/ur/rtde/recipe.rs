//! Recipes: the comma-separated lists of a setup request and its reply,
//! [`Recipe`] (an output subscription urplan's client checks), and data
//! packages encoded and decoded field by field through any list of fields.

use super::packet::Writer;
use super::{Field, FieldType, IN_USE, MAX_FIELDS, NOT_FOUND, RtdeError, Value, kind};

/// Writes the comma-separated names of `fields` into `out`; returns them.
pub fn names_csv<'o>(fields: &[Field], out: &'o mut [u8]) -> Result<&'o str, RtdeError> {
    join(fields.iter().map(|f| f.name()), out)
}

/// Writes the comma-separated type names of a setup reply (`None`: `NOT_FOUND`).
pub fn types_csv<'o>(types: &[Option<FieldType>], out: &'o mut [u8]) -> Result<&'o str, RtdeError> {
    join(types.iter().map(|t| t.map_or(NOT_FOUND, |t| t.name())), out)
}

fn join<'o, 'n>(
    items: impl Iterator<Item = &'n str>,
    out: &'o mut [u8],
) -> Result<&'o str, RtdeError> {
    let mut n = 0;
    for (i, s) in items.enumerate() {
        let sep = usize::from(i > 0);
        let end = n + sep + s.len();
        let dst = out
            .get_mut(n..end)
            .ok_or(RtdeError::BufferTooSmall { need: end })?;
        if sep == 1 {
            dst[0] = b',';
        }
        dst[sep..].copy_from_slice(s.as_bytes());
        n = end;
    }
    // Only whole `str`s were copied, so this cannot fail; map it anyway.
    core::str::from_utf8(&out[..n]).map_err(|_| RtdeError::NotUtf8 { offset: 0 })
}

/// An output subscription: its id and fields, in the order of a data package.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Recipe {
    /// Recipe id the robot gave.
    pub id: u8,
    /// The fields, in order.
    pub fields: heapless::Vec<Field, MAX_FIELDS>,
}

impl Recipe {
    /// Checks the robot's setup reply against the `requested` fields: one
    /// type per name, none `NOT_FOUND`, each the standard type; recipe 0 is
    /// a refusal.
    pub fn from_reply(recipe: u8, types: &str, requested: &[Field]) -> Result<Self, RtdeError> {
        if recipe == 0 {
            return Err(RtdeError::Refused {
                kind: kind::SETUP_OUTPUTS,
            });
        }
        let got = types.split(',').count();
        if got != requested.len() {
            return Err(RtdeError::FieldCount {
                expected: requested.len(),
                got,
            });
        }
        let mut fields = heapless::Vec::new();
        for (index, (t, f)) in types.split(',').zip(requested).enumerate() {
            if t == NOT_FOUND {
                return Err(RtdeError::NotFound { index });
            }
            if t == IN_USE {
                return Err(RtdeError::InUse { index });
            }
            if FieldType::from_name(t) != Some(f.ty()) {
                return Err(RtdeError::TypeMismatch {
                    index,
                    expected: f.ty(),
                });
            }
            fields.push(*f).map_err(|_| RtdeError::TooManyFields)?;
        }
        Ok(Self { id: recipe, fields })
    }

    /// Bytes of a data package's fields (after the recipe id).
    pub fn data_len(&self) -> usize {
        data_len(&self.fields)
    }
}

/// Bytes of the fields of a data package of `fields` (after the recipe id).
pub fn data_len(fields: &[Field]) -> usize {
    fields.iter().map(|f| f.ty().size()).sum()
}

/// Writes a whole data package (`U` ‖ recipe id ‖ each field's value) into
/// `out`; `value` gives each field's value (`None`: [`RtdeError::NotHeld`],
/// a value of another type: [`RtdeError::TypeMismatch`]). Returns its size.
pub fn emit_data(
    recipe: u8,
    fields: &[Field],
    mut value: impl FnMut(Field) -> Option<Value>,
    out: &mut [u8],
) -> Result<usize, RtdeError> {
    let mut w = Writer::new(out);
    w.start(kind::DATA_PACKAGE)?;
    w.put(&[recipe])?;
    let mut b = [0u8; 48];
    for (index, f) in fields.iter().enumerate() {
        let v = value(*f).ok_or(RtdeError::NotHeld { index })?;
        if v.ty() != f.ty() {
            return Err(RtdeError::TypeMismatch {
                index,
                expected: f.ty(),
            });
        }
        let n = v
            .emit(&mut b)
            .ok_or(RtdeError::BufferTooSmall { need: 48 })?;
        w.put(&b[..n])?;
    }
    w.finish()
}

/// Reads a data package's field bytes (after the recipe id) as `fields`,
/// calling `each` with every field and its value in order. The length must
/// be exactly [`data_len`]`(fields)`.
pub fn parse_data(
    fields: &[Field],
    data: &[u8],
    mut each: impl FnMut(Field, Value),
) -> Result<(), RtdeError> {
    let need = data_len(fields);
    if data.len() != need {
        return Err(RtdeError::PayloadLength {
            kind: kind::DATA_PACKAGE,
            expected: need + 1,
            got: data.len() + 1,
        });
    }
    let mut at = 0;
    for f in fields {
        let t: FieldType = f.ty();
        // The length was checked above, so every field's bytes are there.
        if let Some(v) = Value::parse(t, &data[at..]) {
            each(*f, v);
        }
        at += t.size();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_data_package_fixture_round_trips() {
        let fields = [
            Field::Timestamp,
            Field::RobotMode,
            Field::InputBitRegister(64),
        ];
        let mut out = [0u8; 64];
        let n = emit_data(
            2,
            &fields,
            |f| match f {
                Field::Timestamp => Some(Value::Double(1.0)),
                Field::RobotMode => Some(Value::Int32(7)),
                _ => Some(Value::Bool(true)),
            },
            &mut out,
        )
        .unwrap();
        let want: [u8; 17] = [0, 17, b'U', 2, 0x3f, 0xf0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 7, 1];
        assert_eq!(&out[..n], &want);
        let mut got = [None; 3];
        let mut i = 0;
        parse_data(&fields, &want[4..], |f, v| {
            got[i] = Some((f, v));
            i += 1;
        })
        .unwrap();
        assert_eq!(got[1], Some((Field::RobotMode, Value::Int32(7))));
        assert_eq!(
            got[2],
            Some((Field::InputBitRegister(64), Value::Bool(true)))
        );
        assert!(matches!(
            parse_data(&fields, &want[4..16], |_, _| {}),
            Err(RtdeError::PayloadLength {
                expected: 14,
                got: 13,
                ..
            })
        ));
        assert_eq!(
            emit_data(1, &fields, |_| None, &mut out),
            Err(RtdeError::NotHeld { index: 0 })
        );
        assert_eq!(
            emit_data(1, &fields, |_| Some(Value::Uint8(0)), &mut out),
            Err(RtdeError::TypeMismatch {
                index: 0,
                expected: FieldType::Double
            })
        );
    }

    #[test]
    fn in_use_and_not_found_name_the_field() {
        let req = [Field::SpeedSliderMask, Field::SpeedSliderFraction];
        assert_eq!(
            Recipe::from_reply(1, "UINT32,IN_USE", &req),
            Err(RtdeError::InUse { index: 1 })
        );
        let mut b = [0u8; 32];
        assert_eq!(
            types_csv(&[Some(FieldType::Uint32), None], &mut b),
            Ok("UINT32,NOT_FOUND")
        );
    }
}
