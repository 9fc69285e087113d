//! Validation of untrusted numeric input (files, the wire) into the library's types.

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::{non_unit_base_quaternion, Model, UNIT_QUATERNION_TOLERANCE};

/// What is wrong with an input document.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// A vector of the wrong length.
    #[error("state {state}: '{field}' has {got} values, the robot needs {expected}")]
    WrongLength {
        /// Index of the state.
        state: usize,
        /// Field name.
        field: String,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// A NaN or infinite number.
    #[error("state {state}: '{field}'[{index}] is not a finite number")]
    NonFinite {
        /// Index of the state.
        state: usize,
        /// Field name.
        field: String,
        /// Index in the vector.
        index: usize,
    },
    /// A base quaternion that is not of unit norm.
    #[error(
        "state {state}: the base quaternion q[3..7] has norm {norm}, not 1 (within {})",
        UNIT_QUATERNION_TOLERANCE
    )]
    NonUnitQuaternion {
        /// Index of the state.
        state: usize,
        /// Its norm.
        norm: f64,
    },
    /// A frame name the robot does not have.
    #[error("the robot has no frame (link or joint) named '{0}'")]
    UnknownFrame(String),
    /// A `NaN` or `Infinity` token, or a number too large for a double: JSON has no
    /// non-finite numbers, and none is a valid input.
    #[error("line {line}, column {column}: {what} is not a finite number (JSON has no NaN or Infinity, and every value must be finite)")]
    NonFiniteJson {
        /// What was read there.
        what: String,
        /// Line of the token (1-based).
        line: usize,
        /// Column where the parser stopped (1-based).
        column: usize,
    },
    /// Malformed JSON, or a document of the wrong shape.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Checks one state vector (length, finiteness, unit base quaternion for `q`) into a DVector.
pub fn check_state_vector(
    model: &Model,
    state: usize,
    field: &str,
    x: &[f64],
    expected: usize,
) -> Result<DVector<f64>, InputError> {
    if x.len() != expected {
        return Err(InputError::WrongLength {
            state,
            field: field.into(),
            got: x.len(),
            expected,
        });
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(InputError::NonFinite {
            state,
            field: field.into(),
            index,
        });
    }
    if field == "q" {
        if let Some(norm) = non_unit_base_quaternion(model, x) {
            return Err(InputError::NonUnitQuaternion { state, norm });
        }
    }
    Ok(DVector::from_column_slice(x))
}

/// Parses a JSON document into `T`. A `NaN`, `Infinity` or `-Infinity` token (which Python's
/// `json` writes) and a number out of a double's range are reported as
/// [`InputError::NonFiniteJson`], naming the token, rather than as a syntax error.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, InputError> {
    serde_json::from_str(text).map_err(|e| {
        let (line, column) = (e.line(), e.column());
        if e.to_string().starts_with("number out of range") {
            return InputError::NonFiniteJson {
                what: "a number out of range".into(),
                line,
                column,
            };
        }
        // The parser stops at (or just after) the start of the token.
        let here = text.lines().nth(line.saturating_sub(1)).unwrap_or("");
        let start = here
            .char_indices()
            .map(|(i, _)| i)
            .nth(column.saturating_sub(2))
            .unwrap_or(here.len());
        let rest = here[start..].trim_start_matches(|c: char| c == ',' || c.is_whitespace());
        for token in ["-Infinity", "Infinity", "-inf", "inf", "NaN", "nan"] {
            if rest.starts_with(token) || here[..start].ends_with(token) {
                return InputError::NonFiniteJson {
                    what: format!("'{token}'"),
                    line,
                    column,
                };
            }
        }
        InputError::Json(e)
    })
}

/// A matrix as a list of rows.
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}
