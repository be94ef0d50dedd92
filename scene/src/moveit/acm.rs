//! MoveIt's allowed collision matrix, read and checked, with MoveIt's rule
//! for a pair of names.

use super::msg::Acm;
use crate::Error;

/// `moveit_msgs/AllowedCollisionMatrix`, checked: `entry_names` with a
/// square, symmetric matrix of booleans (`true`: the pair may touch), and
/// the default entries.
///
/// [`allowed`](Self::allowed) is MoveIt's rule (the message's own
/// definition): a pair found in the matrix takes its value; otherwise the
/// default entry of either name, and when both names have one, both must
/// be `true`; a pair neither the matrix nor the defaults name is not allowed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CollisionMatrix {
    names: Vec<String>,
    values: Vec<Vec<bool>>,
    defaults: Vec<(String, bool)>,
}

impl CollisionMatrix {
    pub(crate) fn from_msg(m: Acm) -> Result<Self, Error> {
        const AT: &str = "allowed_collision_matrix";
        let n = m.entry_names.len();
        if let Some(i) = first_duplicate(&m.entry_names) {
            return Err(Error::field(
                format!("{AT}.entry_names[{i}]"),
                format!("'{}' is listed twice", m.entry_names[i]),
            ));
        }
        if m.entry_values.len() != n {
            return Err(Error::field(
                format!("{AT}.entry_values"),
                format!("{} rows for {n} entry_names", m.entry_values.len()),
            ));
        }
        let values: Vec<Vec<bool>> = m.entry_values.into_iter().map(|r| r.0).collect();
        for (i, row) in values.iter().enumerate() {
            if row.len() != n {
                return Err(Error::field(
                    format!("{AT}.entry_values[{i}]"),
                    format!("{} values for {n} entry_names", row.len()),
                ));
            }
        }
        // Symmetric: (i, j) against (j, i) for every i < j.
        for (i, row) in values.iter().enumerate() {
            for (j, &v) in row.iter().enumerate().skip(i + 1) {
                let w = values[j][i];
                if v != w {
                    return Err(Error::field(
                        format!("{AT}.entry_values[{i}][{j}]"),
                        format!(
                            "{v} but [{j}][{i}] is {w}: the matrix must be symmetric ('{}', '{}')",
                            m.entry_names[i], m.entry_names[j]
                        ),
                    ));
                }
            }
        }
        if m.default_entry_values.len() != m.default_entry_names.len() {
            return Err(Error::field(
                format!("{AT}.default_entry_values"),
                format!(
                    "{} values for {} default_entry_names",
                    m.default_entry_values.len(),
                    m.default_entry_names.len()
                ),
            ));
        }
        if let Some(i) = first_duplicate(&m.default_entry_names) {
            return Err(Error::field(
                format!("{AT}.default_entry_names[{i}]"),
                format!("'{}' is listed twice", m.default_entry_names[i]),
            ));
        }
        Ok(CollisionMatrix {
            names: m.entry_names,
            values,
            defaults: m
                .default_entry_names
                .into_iter()
                .zip(m.default_entry_values)
                .collect(),
        })
    }

    /// The names the matrix lists (robot links, world objects, or names
    /// that are neither, which MoveIt accepts and never matches).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The default entries, `(name, allowed)`.
    pub fn defaults(&self) -> &[(String, bool)] {
        &self.defaults
    }

    /// Whether `a` and `b` may touch (MoveIt's rule, see the type's docs).
    pub fn allowed(&self, a: &str, b: &str) -> bool {
        let i = self.names.iter().position(|n| n == a);
        let j = self.names.iter().position(|n| n == b);
        if let (Some(i), Some(j)) = (i, j) {
            return self.values[i][j];
        }
        let default = |x: &str| self.defaults.iter().find(|(n, _)| n == x).map(|d| d.1);
        match (default(a), default(b)) {
            (Some(x), Some(y)) => x && y,
            (Some(x), None) | (None, Some(x)) => x,
            (None, None) => false,
        }
    }

    /// The pairs the matrix itself allows, `(names[i], names[j])` with `i < j`.
    pub fn allowed_entries(&self) -> Vec<(&str, &str)> {
        let mut out = Vec::new();
        for (i, row) in self.values.iter().enumerate() {
            for (j, &v) in row.iter().enumerate().skip(i + 1) {
                if v {
                    out.push((self.names[i].as_str(), self.names[j].as_str()));
                }
            }
        }
        out
    }
}

fn first_duplicate(names: &[String]) -> Option<usize> {
    (0..names.len()).find(|&i| names[..i].contains(&names[i]))
}

#[cfg(test)]
mod tests {
    use super::super::msg::AcmRow;
    use super::*;

    fn acm(
        names: &[&str],
        rows: &[&[bool]],
        defaults: &[(&str, bool)],
    ) -> Result<CollisionMatrix, Error> {
        CollisionMatrix::from_msg(Acm {
            entry_names: names.iter().map(|s| s.to_string()).collect(),
            entry_values: rows.iter().map(|r| AcmRow(r.to_vec())).collect(),
            default_entry_names: defaults.iter().map(|d| d.0.to_string()).collect(),
            default_entry_values: defaults.iter().map(|d| d.1).collect(),
        })
    }

    #[test]
    fn moveits_rule() {
        let m = acm(
            &["a", "b", "can"],
            &[
                &[false, true, false],
                &[true, false, true],
                &[false, true, false],
            ],
            &[("can", true), ("x", true), ("y", false)],
        )
        .unwrap();
        assert!(m.allowed("a", "b") && m.allowed("b", "a") && m.allowed("b", "can"));
        // In the matrix, false: the matrix wins over the default.
        assert!(!m.allowed("a", "can"));
        // Not in the matrix: the defaults; both named: both must allow.
        assert!(m.allowed("z", "can") && m.allowed("x", "can"));
        assert!(!m.allowed("y", "can") && !m.allowed("z", "w"));
        assert_eq!(m.allowed_entries(), vec![("a", "b"), ("b", "can")]);
    }

    #[test]
    fn malformed_matrices_are_refused() {
        let e = |r: Result<CollisionMatrix, Error>| r.unwrap_err().to_string();
        assert_eq!(
            e(acm(&["a", "b"], &[&[false, true], &[false, false]], &[])),
            "allowed_collision_matrix.entry_values[0][1]: true but [1][0] is false: the matrix must be symmetric ('a', 'b')"
        );
        assert_eq!(
            e(acm(&["a", "b"], &[&[false, true]], &[])),
            "allowed_collision_matrix.entry_values: 1 rows for 2 entry_names"
        );
        assert_eq!(
            e(acm(&["a", "b"], &[&[false, true], &[true]], &[])),
            "allowed_collision_matrix.entry_values[1]: 1 values for 2 entry_names"
        );
        assert_eq!(
            e(acm(&["a", "a"], &[&[false, true], &[true, false]], &[])),
            "allowed_collision_matrix.entry_names[1]: 'a' is listed twice"
        );
    }
}
