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

/// Swaps columns `i` and `j` (`len` entries each) of a column-major buffer.
#[inline]
pub(crate) fn swap_columns(buf: &mut [f64], stride: usize, len: usize, i: usize, j: usize) {
    if i == j {
        return;
    }
    let (i, j) = (i.min(j), i.max(j));
    let (head, tail) = buf.split_at_mut(j * stride);
    head[i * stride..i * stride + len].swap_with_slice(&mut tail[..len]);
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

/// `max |xᵢ|`, and whether every entry is finite (four independent lanes, so that the loop
/// vectorises).
pub(crate) fn max_abs(x: &[f64]) -> (f64, bool) {
    let mut mx = [0.0_f64; 4];
    // `x·0` is 0 for a finite `x` and NaN otherwise, and NaN propagates through the sums.
    let mut nan = [0.0_f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for l in 0..4 {
            let a = c[l].abs();
            mx[l] = if a > mx[l] { a } else { mx[l] };
            nan[l] += c[l] * 0.0;
        }
    }
    for &v in chunks.remainder() {
        let a = v.abs();
        mx[0] = if a > mx[0] { a } else { mx[0] };
        nan[0] += v * 0.0;
    }
    let m = mx[0].max(mx[1]).max(mx[2].max(mx[3]));
    let finite = (nan[0] + nan[1] + nan[2] + nan[3]) == 0.0;
    (m, finite)
}

/// Index of the first largest entry (0 for an empty slice).
pub(crate) fn argmax(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in x.iter().enumerate() {
        if v > x[best] {
            best = i;
        }
    }
    best
}

/// `2^e` for `|e| ≤ 1000`, exactly.
pub(crate) fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_abs_sees_every_entry_and_non_finite_ones() {
        for len in 0..11 {
            for at in 0..len {
                let mut x = vec![0.5; len];
                x[at] = -3.0;
                assert_eq!(max_abs(&x), (3.0, true));
                x[at] = f64::NAN;
                assert!(!max_abs(&x).1);
                x[at] = f64::NEG_INFINITY;
                assert!(!max_abs(&x).1);
            }
        }
        assert_eq!(max_abs(&[]), (0.0, true));
    }
}
