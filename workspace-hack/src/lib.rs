//! Feature unification for the pfc workspace; see its `Cargo.toml`. No code.
