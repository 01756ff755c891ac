//! Standard normal deviates in bulk, for sensor noise.
//!
//! The ziggurat method (Marsaglia and Tsang, "The ziggurat method for
//! generating random variables", J. Stat. Softw. 5(8), 2000) with 256
//! layers, in the form rand_distr uses for `StandardNormal`: one 64-bit
//! word gives the layer (low 8 bits) and a signed uniform (high 52 bits),
//! and about 99 % of deviates need nothing else. rand_distr draws word by
//! word through the generator's buffer; here the words come from the
//! generator in blocks of [`BLOCK`], which is what makes a run's 2,500 to
//! 5,000 noise samples cheap. The rare wedge and tail cases draw further
//! numbers from the same generator, so the deviates are a deterministic
//! function of the generator's stream. Any generator of `rand` will do; the
//! sensors use a PCG seeded from the run's stream ([`crate::streams::noise_rng`]).

use std::sync::OnceLock;

use rand::{Rng, RngExt};
use rand_chacha::ChaCha8Rng;
use rand_pcg::Pcg64Mcg;

use crate::streams::noise_rng;

/// Words fetched from the generator at a time.
const BLOCK: usize = 256;

/// Right edge of the base layer and the area of each layer (Marsaglia and
/// Tsang's constants for 256 layers).
const R: f64 = 3.654_152_885_361_009;
const V: f64 = 4.928_673_233_99e-3;

struct Tables {
    /// Layer edges, x[0] = V / f(R) (the base layer as a rectangle), x[1] = R,
    /// decreasing to x[256] = 0.
    x: [f64; 257],
    /// f(x) = exp(-x^2 / 2) at each edge.
    f: [f64; 257],
}

fn density(x: f64) -> f64 {
    (-0.5 * x * x).exp()
}

fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut x = [0.0; 257];
        x[0] = V / density(R);
        x[1] = R;
        // Each layer has area V: x[i] (f(x[i]) - f(x[i-1])) ... solved for x[i].
        for i in 2..256 {
            x[i] = (-2.0 * (V / x[i - 1] + density(x[i - 1])).ln()).sqrt();
        }
        x[256] = 0.0;
        let f = x.map(density);
        Tables { x, f }
    })
}

/// Calls `put(k, w)` for `k = 0..n` with `w` a standard normal deviate.
#[inline]
pub(crate) fn for_each_standard_normal<R: Rng>(rng: &mut R, n: usize, put: impl FnMut(usize, f64)) {
    deviates(rng, n, |rng, words| rng.fill(words), put);
}

/// [`for_each_standard_normal`] with each block's words from `fill` (the
/// generator's next words, the generator left after them).
#[inline(always)]
fn deviates<R: Rng>(rng: &mut R, n: usize, mut fill: impl FnMut(&mut R, &mut [u64]), mut put: impl FnMut(usize, f64)) {
    let t = tables();
    let mut words = [0u64; BLOCK];
    let mut k = 0;
    while k < n {
        let m = BLOCK.min(n - k);
        fill(rng, &mut words[..m]);
        for &bits in &words[..m] {
            let (i, u, x) = layer_point(t, bits);
            put(k, if x.abs() < t.x[i + 1] { x } else { slow(rng, t, i, u, x) });
            k += 1;
        }
    }
}

/// `out[k] = scale * w_k`, `w_k` the deviates [`for_each_standard_normal`]
/// gives for `rng`, bit for bit, and `rng` left where it leaves it. With
/// AVX-512 the generator's words are made sixteen at a time: word `k` of a
/// PCG is the output of its state times `M^(k+1)` (`M` its multiplier, mod
/// 2^128, exact), so sixteen states `M^1 .. M^16` ahead, each stepped by
/// `M^16`, give the words in order; without it, four such chains of
/// 128-bit multiplies ([`pcg_words`]).
pub(crate) fn fill_standard_normals(rng: &mut Pcg64Mcg, scale: f64, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512dq") {
        // SAFETY: the processor has AVX-512F and DQ, checked just above.
        return unsafe { wide::fill_standard_normals(rng, scale, out) };
    }
    let powers = pcg_powers();
    deviates(rng, out.len(), |rng, words| pcg_words(rng, &powers, words), |k, w| out[k] = scale * w);
}

/// The PCG's multiplier: its state after one step from 1.
fn pcg_multiplier() -> u128 {
    let mut g = Pcg64Mcg::new(1);
    g.next_u64();
    g.state()
}

/// Multiply chains [`pcg_words`] runs side by side.
const CHAINS: usize = 4;

/// `M^1 ..= M^CHAINS`, `M` the PCG's multiplier.
fn pcg_powers() -> [u128; CHAINS] {
    let m = pcg_multiplier();
    let mut powers = [m; CHAINS];
    for l in 1..CHAINS {
        powers[l] = powers[l - 1].wrapping_mul(m);
    }
    powers
}

/// `words` filled with `rng`'s next words (`powers` from [`pcg_powers`]), `rng` left after them: what
/// `next_u64` gives word by word. Word `k` is the output of the state
/// times `M^(k+1)`, so [`CHAINS`] states `M^1 ..` ahead, each stepped by
/// `M^CHAINS`, give the words in order from independent multiplies where
/// one generator waits on each multiply before the next.
fn pcg_words(rng: &mut Pcg64Mcg, powers: &[u128; CHAINS], words: &mut [u64]) {
    let jump = powers[CHAINS - 1];
    let s0 = rng.state();
    let mut s = powers.map(|p| s0.wrapping_mul(p));
    let mut last = s0;
    let mut rows = words.chunks_exact_mut(CHAINS);
    for row in &mut rows {
        for l in 0..CHAINS {
            row[l] = xsl_rr(s[l]);
        }
        last = s[CHAINS - 1];
        s = std::array::from_fn(|l| s[l].wrapping_mul(jump));
    }
    let rest = rows.into_remainder();
    for (w, &state) in rest.iter_mut().zip(&s) {
        *w = xsl_rr(state);
        last = state;
    }
    // An MCG's state is always odd, so `new` (which sets bit 0) restores it.
    *rng = Pcg64Mcg::new(last);
}

/// The PCG's output of a state (`xsl rr`): (hi ^ lo) rotated right by the
/// top 6 bits.
#[inline(always)]
fn xsl_rr(state: u128) -> u64 {
    (((state >> 64) as u64) ^ (state as u64)).rotate_right((state >> 122) as u32)
}

/// `out[k][l] = scale[l] * w`, `w` deviate `k` of generator `l`: what
/// [`for_each_standard_normal`] gives for each generator, the `K` of them in
/// lock-step.
///
/// Each generator sees exactly the calls it would alone (its words in blocks
/// of [`BLOCK`], then the rare slow cases' draws, in order), so lane `l` is
/// bitwise `for_each_standard_normal(&mut rngs[l], ..)`: for a PCG, filling
/// a block of words is `next_u64` once per word. One generator's words come
/// from a serial chain of 128-bit multiplies; `K` chains side by side keep
/// the multiplier busy, and the common case is tested for all lanes at once.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
pub(crate) fn standard_normal_lanes<const K: usize>(rngs: &mut [Pcg64Mcg; K], scale: &[f64; K], out: &mut [[f64; K]]) {
    #[cfg(target_arch = "x86_64")]
    if K.is_multiple_of(8) && std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512dq") {
        // SAFETY: the processor has AVX-512F and DQ, checked just above.
        return unsafe { wide::standard_normal_lanes(rngs, scale, out) };
    }
    let t = tables();
    // The block's rare slow cases, (sample, lane, word), in sample order.
    let mut slow_cases: Vec<(usize, usize, u64)> = Vec::new();
    for chunk in out.chunks_mut(BLOCK) {
        slow_cases.clear();
        for (j, o) in chunk.iter_mut().enumerate() {
            for l in 0..K {
                let bits = rngs[l].next_u64();
                let (i, _, x) = layer_point(t, bits);
                if x.abs() < t.x[i + 1] {
                    o[l] = scale[l] * x;
                } else {
                    slow_cases.push((j, l, bits));
                }
            }
        }
        // After the block's words, as the generator alone draws them.
        for &(j, l, bits) in &slow_cases {
            let (i, u, x) = layer_point(t, bits);
            chunk[j][l] = scale[l] * slow(&mut rngs[l], t, i, u, x);
        }
    }
}

/// [`standard_normal_lanes`] eight generators to a vector: the 128-bit
/// multiply of eight PCG states in AVX-512 integer arithmetic (exact, so
/// bitwise the generator's), and the ziggurat's common case with gathers.
#[cfg(target_arch = "x86_64")]
mod wide {
    use std::arch::x86_64::*;

    use rand_pcg::Pcg64Mcg;

    use super::{for_each_standard_normal, layer_point, pcg_multiplier, slow, tables, BLOCK};

    /// Eight 128-bit states, low and high words.
    struct States {
        lo: __m512i,
        hi: __m512i,
    }

    /// The PCG's multiplier, split for the products below.
    struct Multiplier {
        lo: __m512i,
        hi: __m512i,
        /// Low and high 32 bits of `lo`.
        lo0: __m512i,
        lo1: __m512i,
    }

    impl Multiplier {
        #[target_feature(enable = "avx512f")]
        fn new() -> Self {
            Self::of(pcg_multiplier())
        }

        /// Multiplying by `m` instead (a power of the PCG's multiplier).
        #[target_feature(enable = "avx512f")]
        fn of(m: u128) -> Self {
            let (lo, hi) = (m as u64, (m >> 64) as u64);
            Multiplier {
                lo: _mm512_set1_epi64(lo as i64),
                hi: _mm512_set1_epi64(hi as i64),
                lo0: _mm512_set1_epi64((lo & 0xffff_ffff) as i64),
                lo1: _mm512_set1_epi64((lo >> 32) as i64),
            }
        }
    }

    /// `state * multiplier` mod 2^128 per lane, then the output of the
    /// new state (`xsl rr`): one `next_u64` of each generator.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn step(s: &mut States, m: &Multiplier) -> __m512i {
        let low32 = _mm512_set1_epi64(0xffff_ffff);
        // The full 128-bit product lo * m.lo from 32-bit pieces.
        let a1 = _mm512_srli_epi64::<32>(s.lo);
        let p00 = _mm512_mul_epu32(s.lo, m.lo0);
        let p01 = _mm512_mul_epu32(s.lo, m.lo1);
        let p10 = _mm512_mul_epu32(a1, m.lo0);
        let p11 = _mm512_mul_epu32(a1, m.lo1);
        let mid = _mm512_add_epi64(
            _mm512_add_epi64(_mm512_srli_epi64::<32>(p00), _mm512_and_si512(p01, low32)),
            _mm512_and_si512(p10, low32),
        );
        let carry_hi = _mm512_add_epi64(
            _mm512_add_epi64(p11, _mm512_srli_epi64::<32>(p01)),
            _mm512_add_epi64(_mm512_srli_epi64::<32>(p10), _mm512_srli_epi64::<32>(mid)),
        );
        let lo = _mm512_or_si512(_mm512_slli_epi64::<32>(mid), _mm512_and_si512(p00, low32));
        let hi = _mm512_add_epi64(
            carry_hi,
            _mm512_add_epi64(_mm512_mullo_epi64(s.lo, m.hi), _mm512_mullo_epi64(s.hi, m.lo)),
        );
        *s = States { lo, hi };
        output(s)
    }

    /// The PCG's output of each state (`xsl rr`): (hi ^ lo) rotated right
    /// by the top 6 bits of the state.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn output(s: &States) -> __m512i {
        _mm512_rorv_epi64(_mm512_xor_si512(s.hi, s.lo), _mm512_srli_epi64::<58>(s.hi))
    }

    /// Eight 128-bit states into vectors.
    #[target_feature(enable = "avx512f")]
    fn from_states(st: &[u128]) -> States {
        let lo: [u64; 8] = std::array::from_fn(|i| st[i] as u64);
        let hi: [u64; 8] = std::array::from_fn(|i| (st[i] >> 64) as u64);
        // SAFETY: 8 u64 each, unaligned loads.
        unsafe { States { lo: _mm512_loadu_si512(lo.as_ptr().cast()), hi: _mm512_loadu_si512(hi.as_ptr().cast()) } }
    }

    /// The state in lane `i` of `s`.
    #[target_feature(enable = "avx512f")]
    fn state_of(s: &States, i: usize) -> u128 {
        let (mut lo, mut hi) = ([0u64; 8], [0u64; 8]);
        // SAFETY: 8 u64 each, unaligned stores.
        unsafe {
            _mm512_storeu_si512(lo.as_mut_ptr().cast(), s.lo);
            _mm512_storeu_si512(hi.as_mut_ptr().cast(), s.hi);
        }
        (u128::from(hi[i]) << 64) | u128::from(lo[i])
    }

    /// Lanes `g..g + 8` of `rngs` into and out of vectors.
    #[target_feature(enable = "avx512f")]
    fn load(rngs: &[Pcg64Mcg], g: usize) -> States {
        let st: [u128; 8] = std::array::from_fn(|i| rngs[g + i].state());
        from_states(&st)
    }

    #[target_feature(enable = "avx512f")]
    fn store(s: &States, rngs: &mut [Pcg64Mcg], g: usize) {
        for i in 0..8 {
            // An MCG's state is always odd, so `new` (which sets bit 0) restores it.
            rngs[g + i] = Pcg64Mcg::new(state_of(s, i));
        }
    }

    /// Vectors of eight generators stepped side by side: enough independent
    /// multiply chains to cover their latency (`K` up to 32).
    const GROUPS: usize = 4;

    /// See [`super::standard_normal_lanes`]; `K` a multiple of 8.
    #[target_feature(enable = "avx512f,avx512dq")]
    pub(super) fn standard_normal_lanes<const K: usize>(rngs: &mut [Pcg64Mcg; K], scale: &[f64; K], out: &mut [[f64; K]]) {
        assert!(K.is_multiple_of(8) && K <= 8 * GROUPS, "K = {K}: a multiple of 8 up to {}", 8 * GROUPS);
        let t = tables();
        let m = Multiplier::new();
        let mut words = [[0u64; K]; BLOCK];
        // The block's slow cases, (sample, first lane of the group, the
        // group's fast mask), in sample order: at most one per sample and
        // group.
        let mut slow_cases = [(0u16, 0u8, 0u8); BLOCK * GROUPS];
        let mut n_slow;
        for chunk in out.chunks_mut(BLOCK) {
            let mut s: [States; GROUPS] = std::array::from_fn(|q| load(rngs, 8 * (q % (K / 8))));
            for w in &mut words[..chunk.len()] {
                for (q, sq) in s.iter_mut().enumerate().take(K / 8) {
                    // SAFETY: 8 u64 into lanes 8q..8q + 8 of K, unaligned store.
                    unsafe { _mm512_storeu_si512(w.as_mut_ptr().add(8 * q).cast(), step(sq, &m)) };
                }
            }
            for (q, sq) in s.iter().enumerate().take(K / 8) {
                store(sq, rngs, 8 * q);
            }
            n_slow = 0;
            for (j, (o, w)) in chunk.iter_mut().zip(&words).enumerate() {
                for g in (0..K).step_by(8) {
                    // SAFETY: 8 u64 loaded from and 8 f64 stored to lanes
                    // g..g + 8 of K.
                    unsafe {
                        let (x, fast) = candidates(t, _mm512_loadu_si512(w.as_ptr().add(g).cast()));
                        _mm512_storeu_pd(o.as_mut_ptr().add(g), _mm512_mul_pd(_mm512_loadu_pd(scale.as_ptr().add(g)), x));
                        // Written always, kept when a lane is slow: a
                        // branch here would be mispredicted for one group
                        // in nine.
                        slow_cases[n_slow] = (j as u16, g as u8, fast);
                        n_slow += usize::from(fast != 0xff);
                    }
                }
            }
            // After the block's words, as each generator alone draws them
            // (a lane's cases in sample order).
            for &(j, g, fast) in &slow_cases[..n_slow] {
                let (j, mut slow_lanes) = (usize::from(j), !fast);
                while slow_lanes != 0 {
                    let l = usize::from(g) + slow_lanes.trailing_zeros() as usize;
                    slow_lanes &= slow_lanes - 1;
                    let (layer, u, x) = layer_point(t, words[j][l]);
                    chunk[j][l] = scale[l] * slow(&mut rngs[l], t, layer, u, x);
                }
            }
        }
    }

    /// The ziggurat's common case for eight words (as [`layer_point`] and
    /// the test of [`super::for_each_standard_normal`]): the candidate
    /// deviates, and the mask of those that are final (below their layer's
    /// next edge).
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn candidates(t: &super::Tables, bits: __m512i) -> (__m512d, u8) {
        let u = _mm512_sub_pd(
            _mm512_castsi512_pd(_mm512_or_si512(_mm512_srli_epi64::<12>(bits), _mm512_set1_epi64(0x4000_0000_0000_0000))),
            _mm512_set1_pd(3.0),
        );
        let i = _mm512_and_si512(bits, _mm512_set1_epi64(0xff));
        // SAFETY: the gather indices are 0..=255 (and 1..=256 for the next
        // edge) of the 257 edges.
        let (x, fast) = unsafe {
            let x = _mm512_mul_pd(u, _mm512_i64gather_pd::<8>(i, t.x.as_ptr()));
            (x, _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_abs_pd(x), _mm512_i64gather_pd::<8>(i, t.x.as_ptr().add(1))))
        };
        (x, fast)
    }

    /// Words of one generator made at once: two vectors of eight states.
    const AHEAD: usize = 16;

    /// See [`super::fill_standard_normals`].
    #[target_feature(enable = "avx512f,avx512dq")]
    pub(super) fn fill_standard_normals(rng: &mut Pcg64Mcg, scale: f64, out: &mut [f64]) {
        let t = tables();
        let m = pcg_multiplier();
        // powers[l] = M^(l + 1).
        let mut powers = [m; AHEAD];
        for l in 1..AHEAD {
            powers[l] = powers[l - 1].wrapping_mul(m);
        }
        let jump = Multiplier::of(powers[AHEAD - 1]);
        let mut words = [0u64; BLOCK];
        let mut slow_cases = [(0u8, 0u8); BLOCK / 8];
        let full = out.len() - out.len() % BLOCK;
        let (blocks, rest) = out.split_at_mut(full);
        for chunk in blocks.chunks_exact_mut(BLOCK) {
            // Word 16 r + 8 q + i of the block from lane i of vector q: its
            // state is the generator's times M^(8 q + i + 1 + 16 r).
            let s0 = rng.state();
            let ahead: [u128; AHEAD] = std::array::from_fn(|l| s0.wrapping_mul(powers[l]));
            let mut s = [from_states(&ahead[..8]), from_states(&ahead[8..])];
            for (r, row) in words.chunks_exact_mut(AHEAD).enumerate() {
                for (q, sq) in s.iter_mut().enumerate() {
                    let bits = if r == 0 { output(sq) } else { step(sq, &jump) };
                    // SAFETY: 8 u64 into row[8 q..8 q + 8], unaligned store.
                    unsafe { _mm512_storeu_si512(row.as_mut_ptr().add(8 * q).cast(), bits) };
                }
            }
            // The last word's state: the generator's after the block.
            *rng = Pcg64Mcg::new(state_of(&s[1], 7));
            let mut n_slow = 0;
            for (v, (o, w)) in chunk.chunks_exact_mut(8).zip(words.chunks_exact(8)).enumerate() {
                // SAFETY: 8 u64 loaded from w and 8 f64 stored to o.
                unsafe {
                    let (x, fast) = candidates(t, _mm512_loadu_si512(w.as_ptr().cast()));
                    _mm512_storeu_pd(o.as_mut_ptr(), _mm512_mul_pd(_mm512_set1_pd(scale), x));
                    slow_cases[n_slow] = (v as u8, fast);
                    n_slow += usize::from(fast != 0xff);
                }
            }
            // After the block's words, in sample order, as the generator
            // alone draws them.
            for &(v, fast) in &slow_cases[..n_slow] {
                let mut slow_lanes = !fast;
                while slow_lanes != 0 {
                    let k = 8 * usize::from(v) + slow_lanes.trailing_zeros() as usize;
                    slow_lanes &= slow_lanes - 1;
                    let (layer, u, x) = layer_point(t, words[k]);
                    chunk[k] = scale * slow(rng, t, layer, u, x);
                }
            }
        }
        // The last, partial block as the generator alone draws it.
        for_each_standard_normal(rng, rest.len(), |k, w| rest[k] = scale * w);
    }

}

/// The layer (low 8 bits), a uniform on [-1, 1) (high 52 bits as a
/// mantissa: [2, 4) - 3) and the candidate deviate.
#[inline(always)]
fn layer_point(t: &Tables, bits: u64) -> (usize, f64, f64) {
    let i = (bits & 0xff) as usize;
    let u = f64::from_bits((bits >> 12) | 0x4000_0000_0000_0000) - 3.0;
    (i, u, u * t.x[i])
}

/// The rare cases: the base layer's tail beyond R, or a point in a layer's
/// wedge, kept if under the density, else a fresh deviate.
#[cold]
fn slow<R: Rng>(rng: &mut R, t: &Tables, i: usize, u: f64, x: f64) -> f64 {
    if i == 0 {
        return tail(rng, u);
    }
    if wedge_accepts(rng, t, i, x) {
        return x;
    }
    loop {
        let (i, u, x) = layer_point(t, rng.next_u64());
        if x.abs() < t.x[i + 1] {
            return x;
        }
        if i == 0 {
            return tail(rng, u);
        }
        if wedge_accepts(rng, t, i, x) {
            return x;
        }
    }
}

fn wedge_accepts<R: Rng>(rng: &mut R, t: &Tables, i: usize, x: f64) -> bool {
    t.f[i + 1] + (t.f[i] - t.f[i + 1]) * rng.random::<f64>() < density(x)
}

/// Marsaglia's method for the tail beyond R, on the side of `u`'s sign.
fn tail<R: Rng>(rng: &mut R, u: f64) -> f64 {
    loop {
        let a = -(1.0 - rng.random::<f64>()).ln() / R;
        let b = -(1.0 - rng.random::<f64>()).ln();
        if 2.0 * b > a * a {
            return if u < 0.0 { -(R + a) } else { R + a };
        }
    }
}

/// White noise of standard deviation `sd` into `out`, one deviate per
/// slot, from the run's next noise generator ([`noise_rng`]); zeros, and
/// nothing drawn, when `sd` is 0, so a noiseless sensor leaves the stream
/// of the other untouched. Every reading path draws its white noise here.
pub(crate) fn white_noise(sd: f64, rng: &mut ChaCha8Rng, out: &mut [f64]) {
    if sd > 0.0 {
        fill_standard_normals(&mut noise_rng(rng), sd, out);
    } else {
        out.fill(0.0);
    }
}

/// [`white_noise`] into lane `lane` of `buf`: the same deviates, the same
/// draws from `rng`.
pub(crate) fn fill_noise<const K: usize>(sd: f64, rng: &mut ChaCha8Rng, buf: &mut [[f64; K]], lane: usize) {
    if sd > 0.0 && K == 1 {
        fill_standard_normals(&mut noise_rng(rng), sd, buf.as_flattened_mut());
    } else if sd > 0.0 {
        for_each_standard_normal(&mut noise_rng(rng), buf.len(), |k, w| buf[k][lane] = sd * w);
    } else {
        buf.iter_mut().for_each(|v| v[lane] = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Abramowitz and Stegun 26.2.17 (|error| < 7.5e-8): an independent
    /// normal distribution function for the test.
    fn normal_cdf(x: f64) -> f64 {
        let t = 1.0 / (1.0 + 0.231_641_9 * x.abs());
        let poly = t * (0.319_381_530 + t * (-0.356_563_782 + t * (1.781_477_937 + t * (-1.821_255_978 + t * 1.330_274_429))));
        let tail = density(x) / (2.0 * std::f64::consts::PI).sqrt() * poly;
        if x >= 0.0 { 1.0 - tail } else { tail }
    }

    #[test]
    fn layers_close_at_zero_with_equal_areas() {
        let t = tables();
        // The top layer, from x[255] to 0, has area V as well.
        let top = t.x[255] * (1.0 - t.f[255]);
        assert!((top - V).abs() < 1e-9 * V, "{top}");
        assert!(t.x.windows(2).all(|w| w[0] > w[1]));
    }

    #[test]
    fn deviates_follow_the_normal_distribution() {
        let n = 2_000_000;
        let mut v = vec![0.0; n];
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for_each_standard_normal(&mut rng, n, |k, w| v[k] = w);
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let kurt = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64 / (var * var);
        let se = 1.0 / (n as f64).sqrt();
        assert!(mean.abs() < 5.0 * se, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 2f64.sqrt() * se, "variance {var}");
        assert!((kurt - 3.0).abs() < 5.0 * 24f64.sqrt() * se, "kurtosis {kurt}");
        // Kolmogorov-Smirnov distance, including the tail beyond R.
        v.sort_by(f64::total_cmp);
        let d = v
            .iter()
            .enumerate()
            .map(|(k, &x)| {
                let c = normal_cdf(x);
                (c - k as f64 / n as f64).abs().max(((k + 1) as f64 / n as f64 - c).abs())
            })
            .fold(0.0, f64::max);
        // 1.63 / sqrt(n) is the 1 % critical value.
        assert!(d < 1.63 * se, "KS distance {d}");
        let beyond_r = v.iter().filter(|x| x.abs() > R).count() as f64 / n as f64;
        let expected = 2.0 * normal_cdf(-R);
        assert!((beyond_r - expected).abs() < 5.0 * (expected / n as f64).sqrt(), "{beyond_r} vs {expected}");
    }

    /// Lanes of `standard_normal_lanes` against each generator alone.
    fn check_lanes<const K: usize>() {
        // Enough deviates for several blocks and many slow cases (about 1 %).
        let n = 3 * BLOCK + 77;
        let seeds: [u128; K] = std::array::from_fn(|l| match l {
            0 => 1,
            1 => u128::MAX,
            _ => (l as u128 * 0x9e37_79b9_7f4a_7c15) << (l % 64),
        });
        let mut rngs = seeds.map(Pcg64Mcg::new);
        let scale: [f64; K] = std::array::from_fn(|l| 0.5 + l as f64);
        let mut lanes = vec![[0.0; K]; n];
        standard_normal_lanes(&mut rngs, &scale, &mut lanes);
        for (l, &seed) in seeds.iter().enumerate() {
            let mut alone = Pcg64Mcg::new(seed);
            let mut v = vec![0.0; n];
            for_each_standard_normal(&mut alone, n, |k, w| v[k] = scale[l] * w);
            assert!(v.iter().zip(&lanes).all(|(a, b)| a.to_bits() == b[l].to_bits()), "lane {l} of {K}");
            // The generator is left where it would be alone.
            assert_eq!(alone.next_u64(), rngs[l].next_u64(), "lane {l} of {K}");
        }
    }

    #[test]
    fn lanes_are_bitwise_the_generators_alone() {
        // 5: the portable loop; 8 and 16: eight to a vector where the
        // processor has AVX-512.
        check_lanes::<5>();
        check_lanes::<8>();
        check_lanes::<16>();
    }

    #[test]
    fn one_generator_filled_at_once_is_bitwise_its_deviates_one_by_one() {
        for n in [0, 1, 15, 255, 256, 257, 1000, 3 * BLOCK + 77, 20 * BLOCK] {
            for seed in [1u128, u128::MAX, 0x9e37_79b9_7f4a_7c15_f39c_c060_5ced_c834] {
                let (mut filled, mut alone) = (Pcg64Mcg::new(seed), Pcg64Mcg::new(seed));
                let mut v = vec![f64::NAN; n];
                fill_standard_normals(&mut filled, 0.25, &mut v);
                let mut w = vec![f64::NAN; n];
                for_each_standard_normal(&mut alone, n, |k, x| w[k] = 0.25 * x);
                assert!(v.iter().zip(&w).all(|(a, b)| a.to_bits() == b.to_bits()), "{n} deviates, seed {seed}");
                assert_eq!(filled.next_u64(), alone.next_u64(), "{n} deviates, seed {seed}: the generator is left where it would be");
            }
        }
    }

    #[test]
    fn deviates_depend_on_the_stream_alone() {
        let draw = |seed: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut v = vec![0.0; 1000];
            for_each_standard_normal(&mut rng, 1000, |k, w| v[k] = w);
            v
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
    }
}
