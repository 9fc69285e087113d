//! Householder reflections applied to several columns at once, shared by the QR and the RZ
//! step of [`Cod`](super::Cod).

use super::kernels::{axpy, dot, scal};

/// Applies `H = I − τ·v·vᵀ`, `v = [1; v_tail]` acting on rows `k..k + 1 + v_tail.len()`, to the
/// columns `cols` of the column-major buffer `buf` (column stride `stride`), four columns at a
/// time so that each entry of `v` is loaded once per four columns.
pub(super) fn apply_to_columns(
    v_tail: &[f64],
    tau: f64,
    buf: &mut [f64],
    stride: usize,
    k: usize,
    cols: std::ops::Range<usize>,
) {
    if tau == 0.0 || cols.is_empty() {
        return;
    }
    let end = k + 1 + v_tail.len();
    let block = &mut buf[cols.start * stride..cols.end * stride];
    let mut quads = block.chunks_exact_mut(4 * stride);
    for quad in &mut quads {
        let (c01, c23) = quad.split_at_mut(2 * stride);
        let (c0, c1) = c01.split_at_mut(stride);
        let (c2, c3) = c23.split_at_mut(stride);
        let (h0, t0) = c0[k..end].split_first_mut().expect("k < end");
        let (h1, t1) = c1[k..end].split_first_mut().expect("k < end");
        let (h2, t2) = c2[k..end].split_first_mut().expect("k < end");
        let (h3, t3) = c3[k..end].split_first_mut().expect("k < end");
        reflect4(v_tail, tau, [h0, h1, h2, h3], [t0, t1, t2, t3]);
    }
    for col in quads.into_remainder().chunks_exact_mut(stride) {
        let (h, t) = col[k..end].split_first_mut().expect("k < end");
        reflect1(v_tail, tau, h, t);
    }
}

/// `[h; t] ← (I − τ·v·vᵀ) [h; t]` for one column, `v = [1; v_tail]`, `t.len() = v_tail.len()`.
#[inline]
pub(super) fn reflect1(v_tail: &[f64], tau: f64, h: &mut f64, t: &mut [f64]) {
    let s = tau * (*h + dot(v_tail, t));
    *h -= s;
    axpy(-s, v_tail, t);
}

/// [`reflect1`] on four columns at once.
#[inline]
pub(super) fn reflect4(v_tail: &[f64], tau: f64, h: [&mut f64; 4], t: [&mut [f64]; 4]) {
    let len = v_tail.len();
    let [h0, h1, h2, h3] = h;
    let [t0, t1, t2, t3] = t;
    let (t0, t1, t2, t3) = (
        &mut t0[..len],
        &mut t1[..len],
        &mut t2[..len],
        &mut t3[..len],
    );
    // Four lanes per column (quads of entries), sixteen independent chains in all: two SSE2
    // or one AVX register per column.
    let mut acc = [[0.0_f64; 4]; 4];
    let quads = len / 4 * 4;
    for (((v, a0), (a1, a2)), a3) in v_tail[..quads]
        .chunks_exact(4)
        .zip(t0[..quads].chunks_exact(4))
        .zip(t1[..quads].chunks_exact(4).zip(t2[..quads].chunks_exact(4)))
        .zip(t3[..quads].chunks_exact(4))
    {
        for l in 0..4 {
            acc[0][l] += v[l] * a0[l];
            acc[1][l] += v[l] * a1[l];
            acc[2][l] += v[l] * a2[l];
            acc[3][l] += v[l] * a3[l];
        }
    }
    let mut s = [0.0_f64; 4];
    for (sc, ac) in s.iter_mut().zip(&acc) {
        *sc = (ac[0] + ac[2]) + (ac[1] + ac[3]);
    }
    for i in quads..len {
        let v = v_tail[i];
        s[0] += v * t0[i];
        s[1] += v * t1[i];
        s[2] += v * t2[i];
        s[3] += v * t3[i];
    }
    let s = [
        tau * (*h0 + s[0]),
        tau * (*h1 + s[1]),
        tau * (*h2 + s[2]),
        tau * (*h3 + s[3]),
    ];
    *h0 -= s[0];
    *h1 -= s[1];
    *h2 -= s[2];
    *h3 -= s[3];
    for i in 0..len {
        let v = v_tail[i];
        t0[i] -= s[0] * v;
        t1[i] -= s[1] * v;
        t2[i] -= s[2] * v;
        t3[i] -= s[3] * v;
    }
}

/// [`make_householder`] for `x = [alpha; tail]` stored apart: on return `alpha` holds `β` and
/// `tail` the reflector's tail; returns `τ`.
pub(super) fn householder_split(alpha: &mut f64, tail: &mut [f64]) -> f64 {
    let a = *alpha;
    let tail_sq = dot(tail, tail);
    if tail_sq == 0.0 {
        return 0.0;
    }
    let norm = (a * a + tail_sq).sqrt();
    let beta = if a >= 0.0 { -norm } else { norm };
    scal(1.0 / (a - beta), tail);
    *alpha = beta;
    (beta - a) / beta
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::cod::pseudo_random;
    use crate::linalg::kernels::make_householder;

    #[test]
    fn split_householder_matches_the_contiguous_one() {
        let x = [0.3, -1.2, 0.7, 2.5, -0.1];
        let mut contiguous = x;
        let tau = make_householder(&mut contiguous);
        let mut alpha = x[0];
        let mut tail = [x[1], x[2], x[3], x[4]];
        assert_eq!(householder_split(&mut alpha, &mut tail), tau);
        assert_eq!(alpha, contiguous[0]);
        assert_eq!(tail, contiguous[1..]);
        // A zero tail: H = I, alpha untouched.
        let mut alpha = -2.0;
        assert_eq!(householder_split(&mut alpha, &mut [0.0; 3]), 0.0);
        assert_eq!(alpha, -2.0);
    }

    #[test]
    fn four_column_reflection_matches_one_at_a_time() {
        for len in [0, 1, 2, 3, 4, 5, 8, 13, 28] {
            let v: Vec<f64> = (0..len).map(|i| (i as f64 * 0.37).sin()).collect();
            let tau = 1.3;
            let cols = pseudo_random(len + 1, 6, len as u64);
            let mut one = cols.clone();
            for mut c in one.column_iter_mut() {
                let (h, t) = c.as_mut_slice().split_first_mut().unwrap();
                reflect1(&v, tau, h, t);
            }
            let mut four = cols.clone();
            apply_to_columns(&v, tau, four.as_mut_slice(), len + 1, 0, 0..6);
            assert!((&one - &four).amax() <= 1e-14, "len {len}");
        }
    }
}
