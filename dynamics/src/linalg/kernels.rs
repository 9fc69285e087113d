//! Small slice kernels shared by the decompositions.
//!
//! All matrices in this module are stored column-major in flat `f64` slices, so a column is a
//! contiguous sub-slice. The loops below are written with several independent accumulators so
//! that the compiler can vectorise them (floating-point addition is not reassociated otherwise).

/// `xᵀ y` over the common length of `x` and `y`.
#[inline]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let len = x.len().min(y.len());
    let (x, y) = (&x[..len], &y[..len]);
    let mut acc = [0.0_f64; 4];
    let mut xc = x.chunks_exact(4);
    let mut yc = y.chunks_exact(4);
    for (a, b) in (&mut xc).zip(&mut yc) {
        acc[0] += a[0] * b[0];
        acc[1] += a[1] * b[1];
        acc[2] += a[2] * b[2];
        acc[3] += a[3] * b[3];
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (a, b) in xc.remainder().iter().zip(yc.remainder()) {
        s += a * b;
    }
    s
}

/// `y ← y + alpha·x` over the common length of `x` and `y`.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `x ← alpha·x`.
#[inline]
pub(crate) fn scal(alpha: f64, x: &mut [f64]) {
    for xi in x {
        *xi *= alpha;
    }
}

/// Plane rotation of two columns: `[x y] ← [x y]·[c s; −s c]`, i.e.
/// `x ← c·x − s·y`, `y ← s·x + c·y`.
#[inline]
pub(crate) fn rotate(x: &mut [f64], y: &mut [f64], c: f64, s: f64) {
    for (xi, yi) in x.iter_mut().zip(y.iter_mut()) {
        let (a, b) = (*xi, *yi);
        *xi = c * a - s * b;
        *yi = s * a + c * b;
    }
}

/// Columns `i < j` of a column-major buffer with column stride `stride`, each `len` long, borrowed
/// mutably at the same time.
#[inline]
pub(crate) fn two_columns_mut(
    buf: &mut [f64],
    stride: usize,
    len: usize,
    i: usize,
    j: usize,
) -> (&mut [f64], &mut [f64]) {
    debug_assert!(i < j);
    let (head, tail) = buf.split_at_mut(j * stride);
    (&mut head[i * stride..i * stride + len], &mut tail[..len])
}

/// Swaps columns `i` and `j` (`len` entries each) of a column-major buffer.
#[inline]
pub(crate) fn swap_columns(buf: &mut [f64], stride: usize, len: usize, i: usize, j: usize) {
    if i == j {
        return;
    }
    let (a, b) = two_columns_mut(buf, stride, len, i.min(j), i.max(j));
    a.swap_with_slice(b);
}

/// Turns `x` into a Householder vector in place and returns `τ` (LAPACK `dlarfg` convention).
///
/// On return `H = I − τ·v·vᵀ` with `v = [1; x[1..]]` maps the original `x` to `β·e₁`,
/// `β = −sign(x₀)·‖x‖`; `x[0]` holds `β`. `τ = 0` (H = I) when `x[1..]` is zero.
pub(crate) fn make_householder(x: &mut [f64]) -> f64 {
    let Some((head, tail)) = x.split_first_mut() else {
        return 0.0;
    };
    let alpha = *head;
    let tail_sq = dot(tail, tail);
    if tail_sq == 0.0 {
        return 0.0;
    }
    let norm = (alpha * alpha + tail_sq).sqrt();
    let beta = if alpha >= 0.0 { -norm } else { norm };
    scal(1.0 / (alpha - beta), tail);
    *head = beta;
    (beta - alpha) / beta
}

/// Applies `H = I − τ·v·vᵀ`, `v = [1; v_tail]`, to the column `y` (same length as `v`).
#[inline]
pub(crate) fn apply_householder(v_tail: &[f64], tau: f64, y: &mut [f64]) {
    if tau == 0.0 {
        return;
    }
    let Some((y0, y_tail)) = y.split_first_mut() else {
        return;
    };
    let s = tau * (*y0 + dot(v_tail, y_tail));
    *y0 -= s;
    axpy(-s, v_tail, y_tail);
}
