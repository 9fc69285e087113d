//! Dense linear-algebra kernels that allocate nothing after set-up.
