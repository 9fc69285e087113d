//! Cross-crate integration tests of pfc live in `tests/tests/`.
