//! Exact property tests of the seed sets (every order, several generator seeds).

use std::cmp::Ordering;
use std::collections::{HashMap, HashSet};

use super::*;

const RNG_SEEDS: [u64; 4] = [0, 1, 0xDEAD_BEEF, 12_345_678_901];

fn all_sets() -> Vec<SeedSet> {
    let mut v = Vec::new();
    for k in MIN_ORDER..=MAX_ORDER {
        for &s in &RNG_SEEDS {
            v.push(SeedSet::random_de_bruijn(k, s).unwrap());
        }
    }
    v
}

// ---- a tiny unsigned big integer (little-endian u64 limbs), for exact rationals ----

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Big(Vec<u64>);

impl Big {
    fn norm(mut self) -> Big {
        while self.0.last() == Some(&0) {
            self.0.pop();
        }
        self
    }
    fn from_u64(x: u64) -> Big {
        Big(vec![x]).norm()
    }
    /// The integer whose binary digits (MSB first) are `bits`.
    fn from_bits(bits: impl Iterator<Item = u8>) -> Big {
        let bits: Vec<u8> = bits.collect();
        let n = bits.len();
        let mut limbs = vec![0u64; n.div_ceil(64).max(1)];
        for (k, &b) in bits.iter().enumerate() {
            if b != 0 {
                let pos = n - 1 - k;
                limbs[pos / 64] |= 1 << (pos % 64);
            }
        }
        Big(limbs).norm()
    }
    /// `2^n - 1`.
    fn ones(n: usize) -> Big {
        Big::from_bits(std::iter::repeat_n(1u8, n))
    }
    fn shl(&self, s: usize) -> Big {
        let (w, b) = (s / 64, s % 64);
        let mut out = vec![0u64; self.0.len() + w + 1];
        for (i, &x) in self.0.iter().enumerate() {
            out[i + w] |= x << b;
            if b > 0 {
                out[i + w + 1] |= x >> (64 - b);
            }
        }
        Big(out).norm()
    }
    fn add(&self, o: &Big) -> Big {
        let n = self.0.len().max(o.0.len()) + 1;
        let mut out = vec![0u64; n];
        let mut carry = 0u64;
        for (i, slot) in out.iter_mut().enumerate() {
            let a = *self.0.get(i).unwrap_or(&0);
            let b = *o.0.get(i).unwrap_or(&0);
            let (s1, c1) = a.overflowing_add(b);
            let (s2, c2) = s1.overflowing_add(carry);
            *slot = s2;
            carry = u64::from(c1) + u64::from(c2);
        }
        Big(out).norm()
    }
    /// `self - o`, requires `self >= o`.
    fn sub(&self, o: &Big) -> Big {
        assert!(self.cmp_big(o) != Ordering::Less);
        let mut out = self.0.clone();
        let mut borrow = 0u64;
        for (i, slot) in out.iter_mut().enumerate() {
            let b = *o.0.get(i).unwrap_or(&0);
            let (s1, c1) = slot.overflowing_sub(b);
            let (s2, c2) = s1.overflowing_sub(borrow);
            *slot = s2;
            borrow = u64::from(c1) + u64::from(c2);
        }
        assert_eq!(borrow, 0);
        Big(out).norm()
    }
    fn cmp_big(&self, o: &Big) -> Ordering {
        let (a, b) = (&self.0, &o.0);
        if a.len() != b.len() {
            return a.len().cmp(&b.len());
        }
        for i in (0..a.len()).rev() {
            if a[i] != b[i] {
                return a[i].cmp(&b[i]);
            }
        }
        Ordering::Equal
    }
    fn is_even(&self) -> bool {
        self.0.first().is_none_or(|x| x & 1 == 0)
    }
    fn shr1(&self) -> Big {
        let mut out = self.0.clone();
        for i in 0..out.len() {
            let hi = if i + 1 < out.len() {
                out[i + 1] << 63
            } else {
                0
            };
            out[i] = (out[i] >> 1) | hi;
        }
        Big(out).norm()
    }
    /// `self * k` for a small k.
    fn mul_small(&self, k: u64) -> Big {
        let mut acc = Big(vec![]);
        for _ in 0..k {
            acc = acc.add(self);
        }
        acc
    }
}

/// `U_i` of string `bits` rotated left by i, as a big integer.
fn rotated(bits: &[u8], i: usize) -> Big {
    let n = bits.len();
    Big::from_bits((0..n).map(|k| bits[(i + k) % n]))
}

/// Decodes a finite positive float into `(M, E)` with value `M * 2^E` and `M` the full
/// significand (`2^(p-1) <= M < 2^p` for normals), plus whether it is a normal power of
/// two (then the gap below is half the gap above).
fn decode_f64(x: f64) -> (u64, i32, bool) {
    let b = x.to_bits();
    let exp = ((b >> 52) & 0x7FF) as i32;
    let frac = b & ((1 << 52) - 1);
    if exp == 0 {
        (frac, -1074, false)
    } else {
        (frac | (1 << 52), exp - 1075, frac == 0 && exp > 1)
    }
}

fn decode_f32(x: f32) -> (u64, i32, bool) {
    let b = x.to_bits();
    let exp = ((b >> 23) & 0xFF) as i32;
    let frac = u64::from(b & ((1 << 23) - 1));
    if exp == 0 {
        (frac, -149, false)
    } else {
        (frac | (1 << 23), exp - 150, frac == 0 && exp > 1)
    }
}

/// Asserts that `f = M 2^E` is the correctly rounded value of `x = U / D`,
/// `D = 2^n - 1`, exactly: `|f - x|` below half the gap to the neighbour on that side
/// (ties are impossible, D being odd and > 1).
fn assert_correctly_rounded(decoded: (u64, i32, bool), u: &Big, n: usize, min_exp: i32) {
    let (m, e, pow2) = decoded;
    let d = Big::ones(n);
    if m == 0 {
        // f = 0: x must be below half the smallest subnormal: 2 U 2^-min_exp < D.
        assert!(u.shl((1 - min_exp) as usize).cmp_big(&d) == Ordering::Less);
        return;
    }
    // Scale by D * 2^-E (E < 0 always here since f <= 1): A = M D, B = U 2^-E.
    assert!(e < 0);
    let a = Big::from_u64(m).shl(n).sub(&Big::from_u64(m));
    let b = u.shl((-e) as usize);
    match a.cmp_big(&b) {
        Ordering::Equal => panic!("f equals x exactly, impossible for non-dyadic x"),
        Ordering::Less => {
            // f < x: x - f < gap_above / 2  <=>  2 (B - A) < D.
            assert!(b.sub(&a).shl(1).cmp_big(&d) == Ordering::Less);
        }
        Ordering::Greater => {
            let k = if pow2 { 2 } else { 1 };
            assert!(a.sub(&b).shl(k).cmp_big(&d) == Ordering::Less);
        }
    }
}

fn check_rounding_all_seeds(set: &SeedSet) {
    let n = set.len();
    for i in 0..n {
        let f = set.seed_f64(i);
        let g = set.seed_f32(i);
        for (c, bits) in [set.u_bits(), set.v_bits()].iter().enumerate() {
            let u = rotated(bits, i);
            if u == Big::ones(n) {
                assert_eq!(f[c], 1.0);
                assert_eq!(g[c], 1.0);
                continue;
            }
            assert_correctly_rounded(decode_f64(f[c]), &u, n, -1074);
            assert_correctly_rounded(decode_f32(g[c]), &u, n, -149);
        }
    }
}

// ---- tests ----

#[test]
fn de_bruijn_property_every_order() {
    for set in all_sets() {
        assert!(set.is_de_bruijn(), "order {}", set.order());
        assert_eq!(set.len(), 1 << (2 * set.order()));
        assert!(set.digits().iter().all(|&d| d < 4));
        for j in 0..set.len() {
            assert_eq!(set.digits()[j], 2 * set.u_bit(j) + set.v_bit(j));
        }
    }
}

#[test]
fn deterministic_and_distinct() {
    for k in MIN_ORDER..=MAX_ORDER {
        let a = SeedSet::random_de_bruijn(k, 42).unwrap();
        let b = SeedSet::random_de_bruijn(k, 42).unwrap();
        assert_eq!(a, b);
        if k >= 2 {
            let seqs: HashSet<Vec<u8>> = (0..8u64)
                .map(|s| SeedSet::random_de_bruijn(k, s).unwrap().digits().to_vec())
                .collect();
            assert_eq!(seqs.len(), 8, "order {k}");
        }
    }
    // K = 1 is a permutation of 0..4.
    let mut d = SeedSet::random_de_bruijn(1, 9).unwrap().digits().to_vec();
    d.sort_unstable();
    assert_eq!(d, vec![0, 1, 2, 3]);
}

#[test]
fn magnification_shifts_index_exactly() {
    // D s = frac(2 s): on U / D that is 2U mod D (U < D here, de Bruijn strings are
    // never all ones). D s_i = s_{i+1}, and D s_{N-1} = s_0.
    for set in all_sets() {
        let n = set.len();
        let d = Big::ones(n);
        for bits in [set.u_bits(), set.v_bits()] {
            for i in 0..n {
                let ui = rotated(bits, i);
                let mut two = ui.shl(1);
                if two.cmp_big(&d) != Ordering::Less {
                    two = two.sub(&d);
                }
                assert_eq!(two, rotated(bits, (i + 1) % n), "N {n} i {i}");
                // Bit form: D drops the first bit of the expansion.
                for k in 0..n {
                    assert_eq!(bits[(i + 1 + k) % n], bits[((i + 1) % n + k) % n]);
                }
            }
        }
    }
}

#[test]
fn one_seed_per_cell() {
    for set in all_sets() {
        let g = 1u32 << set.order();
        let mut seen = vec![false; (g * g) as usize];
        for i in 0..set.len() {
            let [cu, cv] = set.cell(i);
            assert!(cu < g && cv < g);
            let idx = (cu * g + cv) as usize;
            assert!(!seen[idx], "two seeds in one cell");
            seen[idx] = true;
            // The cell is floor(2^K s) of the exact coordinate.
            let f = set.seed_f64(i);
            let fl = |x: f64| (x * f64::from(g)).floor() as u32;
            assert_eq!([fl(f[0]), fl(f[1])], [cu, cv]);
        }
        assert!(seen.iter().all(|&s| s));
    }
}

#[test]
fn nesting_of_figure_2() {
    // Seed i lies in quadrant (u_i, v_i) and equals (s_{i+1} + (u_i, v_i)) / 2 exactly:
    // 2 U_i = U_{i+1} + u_i D. And for each quadrant q, the half-scaled copy
    // {(s_j + q) / 2} meets the set exactly in the seeds whose first bits are q.
    for set in all_sets() {
        let n = set.len();
        let d = Big::ones(n);
        let key = |i: usize| (rotated(set.u_bits(), i), rotated(set.v_bits(), i));
        let seeds: HashMap<(Big, Big), usize> = (0..n).map(|i| (key(i), i)).collect();
        assert_eq!(seeds.len(), n);
        for i in 0..n {
            let (ui, vi) = key(i);
            let (un, vn) = key((i + 1) % n);
            let (bu, bv) = (set.u_bit(i), set.v_bit(i));
            let f = set.seed_f64(i);
            assert_eq!([(f[0] >= 0.5) as u8, (f[1] >= 0.5) as u8], [bu, bv]);
            assert_eq!(ui.shl(1), un.add(&d.mul_small(u64::from(bu))));
            assert_eq!(vi.shl(1), vn.add(&d.mul_small(u64::from(bv))));
        }
        for qu in 0..2u64 {
            for qv in 0..2u64 {
                let mut hit = HashSet::new();
                for j in 0..n {
                    let (uj, vj) = key(j);
                    let tu = uj.add(&d.mul_small(qu));
                    let tv = vj.add(&d.mul_small(qv));
                    // (s_j + q) / 2 = (U_j + q D) / (2 D) is a seed iff U_j + q D is even
                    // and its half is some U_i.
                    if tu.is_even() && tv.is_even() {
                        if let Some(&i) = seeds.get(&(tu.shr1(), tv.shr1())) {
                            hit.insert(i);
                        }
                    }
                }
                let expect: HashSet<usize> = (0..n)
                    .filter(|&i| u64::from(set.u_bit(i)) == qu && u64::from(set.v_bit(i)) == qv)
                    .collect();
                assert_eq!(hit, expect);
                assert_eq!(expect.len(), n / 4);
            }
        }
    }
}

#[test]
fn persistence_rule_matches_subset_relation() {
    // Dense instance of seed i at tile w sits at w + s_i in dense seed space, i.e. at
    // (w + s_i) / 2 in sparse seed space. It coincides with a sparse instance w' + s_k
    // iff w D + U_i = 2 (w' D + U_k) (per coordinate, exact integers). Brute force over
    // tiles w in 0..6 (the rule is 2-periodic, so nonnegative tiles suffice) and all k.
    for set in all_sets() {
        let n = set.len();
        let d = Big::ones(n);
        let key = |i: usize| (rotated(set.u_bits(), i), rotated(set.v_bits(), i));
        let seeds: HashMap<(Big, Big), usize> = (0..n).map(|i| (key(i), i)).collect();
        // Split 2 (w' D + U_k) / 2 = T / 2 into w' and U_k: quotient and remainder by D.
        let divmod = |t: &Big| -> (u64, Big) {
            let mut q = 0;
            let mut r = t.clone();
            while r.cmp_big(&d) != Ordering::Less {
                r = r.sub(&d);
                q += 1;
            }
            (q, r)
        };
        let stride = if n >= 256 { 7 } else { 1 };
        for i in (0..n).step_by(stride) {
            let (ui, vi) = key(i);
            for wu in 0..6u64 {
                for wv in 0..6u64 {
                    let tu = d.mul_small(wu).add(&ui);
                    let tv = d.mul_small(wv).add(&vi);
                    let mut found = None;
                    if tu.is_even() && tv.is_even() {
                        let (qu, ru) = divmod(&tu.shr1());
                        let (qv, rv) = divmod(&tv.shr1());
                        if let Some(&k) = seeds.get(&(ru, rv)) {
                            found = Some((k, qu, qv));
                        }
                    }
                    let sb = set.survivor_bits(i);
                    let survives = [(wu % 2) as u8, (wv % 2) as u8] == sb;
                    assert_eq!(found.is_some(), survives, "N {n} i {i} w ({wu},{wv})");
                    if let Some((k, qu, qv)) = found {
                        assert_eq!(k, (i + n - 1) % n);
                        assert_eq!(qu, (wu - u64::from(sb[0])) / 2);
                        assert_eq!(qv, (wv - u64::from(sb[1])) / 2);
                    }
                }
            }
        }
    }
}

#[test]
fn coordinates_small_n_match_division() {
    // For N <= 16 both operands are exact and IEEE division is correctly rounded.
    for k in 1..=2 {
        for &s in &RNG_SEEDS {
            let set = SeedSet::random_de_bruijn(k, s).unwrap();
            let n = set.len();
            let dd = ((1u64 << n) - 1) as f64;
            for i in 0..n {
                let ui = (0..n).fold(0u64, |a, t| (a << 1) | u64::from(set.u_bit(i + t)));
                let vi = (0..n).fold(0u64, |a, t| (a << 1) | u64::from(set.v_bit(i + t)));
                assert_eq!(set.seed_f64(i), [ui as f64 / dd, vi as f64 / dd]);
                let df = ((1u64 << n) - 1) as f32;
                assert_eq!(set.seed_f32(i), [ui as f32 / df, vi as f32 / df]);
            }
        }
    }
}

/// Correct rounding of `u / (2^64 - 1)` to `mant` bits by u128 long division.
fn long_division_round(u: u64, mant: u32) -> (u64, i32) {
    let d: u128 = u64::MAX as u128;
    let mut r = u as u128;
    let mut q: u64 = 0;
    let mut qbits = 0u32;
    let mut pos = 0i32; // bits produced after the point
    while qbits < mant {
        r <<= 1;
        pos += 1;
        let bit = r >= d;
        if bit {
            r -= d;
        }
        if q != 0 || bit {
            q = (q << 1) | u64::from(bit);
            qbits += 1;
        }
    }
    // Remainder r / d is the rest, in units of the last bit: round up iff 2r > d
    // (2r == d impossible: d odd).
    if 2 * r > d {
        q += 1;
    }
    (q, -pos)
}

#[test]
fn coordinates_n64_match_long_division() {
    for &s in &RNG_SEEDS {
        let set = SeedSet::random_de_bruijn(3, s).unwrap();
        for i in 0..64 {
            for (c, bits) in [set.u_bits(), set.v_bits()].iter().enumerate() {
                let u = (0..64).fold(0u64, |a, t| (a << 1) | u64::from(bits[(i + t) % 64]));
                let (m, e) = long_division_round(u, 53);
                let want = m as f64 * 2f64.powi(e);
                assert_eq!(set.seed_f64(i)[c], want);
                let (m, e) = long_division_round(u, 24);
                let want = m as f32 * 2f32.powi(e);
                assert_eq!(set.seed_f32(i)[c], want);
            }
        }
    }
}

#[test]
fn coordinates_correctly_rounded_every_order() {
    for set in all_sets() {
        check_rounding_all_seeds(&set);
    }
}

#[test]
fn coordinates_extreme_strings() {
    // Not de Bruijn: long zero runs (subnormal results for N = 1024) and all ones.
    for n in [4usize, 16, 64, 256, 1024] {
        let mut digits = vec![0u8; n];
        digits[n - 1] = 3;
        let set = SeedSet::from_digits(digits).unwrap();
        assert!(!set.is_de_bruijn());
        check_rounding_all_seeds(&set);
        let mut digits = vec![3u8; n];
        digits[0] = 1;
        let set = SeedSet::from_digits(digits).unwrap();
        check_rounding_all_seeds(&set);
        let set = SeedSet::from_digits(vec![2u8; n]).unwrap();
        assert_eq!(set.seed_f64(0), [1.0, 0.0]);
        assert_eq!(set.seed_f32(3), [1.0, 0.0]);
    }
    // x = 2^-1024 (1 - 2^-1024)^-1: below f32 range, a double subnormal.
    let mut digits = vec![0u8; 1024];
    digits[1023] = 2;
    let set = SeedSet::from_digits(digits).unwrap();
    assert_eq!(set.seed_f32(0)[0], 0.0);
    assert!(set.seed_f64(0)[0] > 0.0 && !set.seed_f64(0)[0].is_normal());
}

#[test]
fn packed_words_and_windows() {
    for set in all_sets() {
        let n = set.len();
        let (pu, pv) = set.packed_words();
        let w = (n / 32).max(1);
        assert_eq!(pu.len(), w);
        assert_eq!(pv.len(), w);
        assert_eq!(set.packed_period(), 32 * w);
        for j in 0..32 * w {
            assert_eq!(((pu[j / 32] >> (31 - j % 32)) & 1) as u8, set.u_bit(j));
            assert_eq!(((pv[j / 32] >> (31 - j % 32)) & 1) as u8, set.v_bit(j));
        }
        for i in 0..3 * n.max(32) {
            let [wu, wv] = set.window32(i);
            for k in 0..32 {
                assert_eq!(((wu >> (31 - k)) & 1) as u8, set.u_bit(i + k));
                assert_eq!(((wv >> (31 - k)) & 1) as u8, set.v_bit(i + k));
            }
        }
        let bound = 2f64.powi(-24);
        for i in 0..n {
            let [wu, wv] = set.window32(i);
            let f = set.seed_f64(i);
            for (x, wd) in [(f[0], wu), (f[1], wv)] {
                let g = f64::from(window_to_f32(wd));
                assert!(g <= x && x - g <= bound, "N {n} i {i}: {g} vs {x}");
            }
        }
    }
}

#[test]
fn survivor_bits_and_cells_small_example() {
    let set = SeedSet::from_digits(vec![0, 1, 2, 3]).unwrap();
    // u = 0011, v = 0101.
    assert_eq!(set.u_bits(), &[0, 0, 1, 1]);
    assert_eq!(set.v_bits(), &[0, 1, 0, 1]);
    assert_eq!(set.survivor_bits(0), [1, 1]);
    assert_eq!(set.survivor_bits(1), [0, 0]);
    assert_eq!(set.cell(2), [1, 0]);
    // s_1: u = 0.011(0) = 6/15 = 0.4, v = 0.101(0) = 10/15.
    assert_eq!(set.seed_f64(1), [6.0 / 15.0, 10.0 / 15.0]);
    assert!(set.is_de_bruijn());
}

#[test]
fn errors_are_reported() {
    assert_eq!(order_for_count(4), Ok(1));
    assert_eq!(order_for_count(1024), Ok(5));
    let e = order_for_count(60).unwrap_err();
    assert_eq!(
        e.to_string(),
        "seed count 60 is not a power of 4 (expected 4, 16, 64, 256 or 1024)"
    );
    assert!(matches!(
        order_for_count(0),
        Err(SeedError::NotPowerOfFour { .. })
    ));
    assert!(matches!(
        order_for_count(32),
        Err(SeedError::NotPowerOfFour { .. })
    ));
    assert!(matches!(
        order_for_count(1),
        Err(SeedError::CountOutOfRange { .. })
    ));
    assert!(matches!(
        order_for_count(4096),
        Err(SeedError::CountOutOfRange { .. })
    ));
    assert_eq!(
        SeedSet::random_de_bruijn(6, 0),
        Err(SeedError::OrderOutOfRange { order: 6 })
    );
    assert!(SeedSet::random_de_bruijn(0, 0).is_err());
    assert_eq!(
        SeedSet::from_digits(vec![0, 1, 4, 3]),
        Err(SeedError::BadDigit { index: 2, digit: 4 })
    );
    assert_eq!(
        SeedSet::from_digits(vec![0; 5]),
        Err(SeedError::BadDigitCount { len: 5 })
    );
    assert_eq!(
        SeedSet::from_digits(vec![]),
        Err(SeedError::BadDigitCount { len: 0 })
    );
    assert_eq!(select_best(2, 0, 1).unwrap_err(), SeedError::ZeroCandidates);
    assert_eq!(layer_sets(0, 2, 1, 1).unwrap_err(), SeedError::ZeroLayers);
    assert!(comparison_table(&[2], 0, 1).is_err());
    assert!(comparison_table(&[9], 1, 1).is_err());
    for e in [
        SeedError::OrderOutOfRange { order: 9 },
        SeedError::ZeroLayers,
        SeedError::ZeroCandidates,
        SeedError::BadDigit { index: 3, digit: 7 },
    ] {
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn quality_measures() {
    // A perfect square lattice of 16 points: min distance 1/4, isotropic by symmetry.
    let lattice: Vec<[f64; 2]> = (0..16)
        .map(|i| [f64::from(i % 4) / 4.0, f64::from(i / 4) / 4.0])
        .collect();
    let q = quality(&lattice);
    let hex = (2.0 / (3f64.sqrt() * 16.0)).sqrt();
    assert!((q.min_dist - 0.25 / hex).abs() < 1e-12);
    // The lattice is nested too (its 2x2 copy contains it).
    assert!((q.min_dist_dense - q.min_dist).abs() < 1e-12);
    assert!(q.direction_bias < 1e-9);
    // All nearest neighbours horizontal: bias 1.
    let rows: Vec<[f64; 2]> = (0..8).map(|i| [f64::from(i) / 8.0, 0.0]).collect();
    assert!((quality(&rows).direction_bias - 1.0).abs() < 1e-12);
    // De Bruijn sets are nested: min_dist_dense equals min_dist (same set, halved).
    for set in all_sets().into_iter().filter(|s| s.order() <= 3) {
        let q = quality(&set.points_f64());
        assert!((q.min_dist - q.min_dist_dense).abs() < 1e-9);
        assert!(q.min_dist > 0.0 && q.min_dist <= 1.0 + 1e-12);
        assert!((0.0..=1.0 + 1e-12).contains(&q.direction_bias));
        assert!(
            (q.score - (q.min_dist.min(q.min_dist_dense) - 0.5 * q.direction_bias)).abs() < 1e-15
        );
    }
    // Random sets are not nested: their dense transition set is worse.
    let r = quality(&uniform_random(64, 3));
    assert!(r.min_dist_dense < 0.5);
    assert_eq!(uniform_random(10, 5), uniform_random(10, 5));
    assert_ne!(uniform_random(10, 5), uniform_random(10, 6));
    assert_eq!(
        halton(4),
        vec![
            [0.0, 0.0],
            [0.5, 1.0 / 3.0],
            [0.25, 2.0 / 3.0],
            [0.75, 1.0 / 9.0]
        ]
    );
}

#[test]
fn selection_is_deterministic_and_best() {
    let (a, qa) = select_best(3, 8, 77).unwrap();
    let (b, qb) = select_best(3, 8, 77).unwrap();
    assert_eq!(a, b);
    assert_eq!(qa, qb);
    assert!(a.is_de_bruijn());
    let (_, q1) = select_best(3, 1, 77).unwrap();
    assert!(qa.score >= q1.score);
    let layers = layer_sets(4, 2, 4, 5).unwrap();
    assert_eq!(layers.len(), 4);
    assert_eq!(layers, layer_sets(4, 2, 4, 5).unwrap());
    let distinct: HashSet<Vec<u8>> = layers.iter().map(|s| s.digits().to_vec()).collect();
    assert_eq!(distinct.len(), 4);
}

#[test]
fn comparison_table_shape() {
    let t = comparison_table(&[1, 2], 4, 3).unwrap();
    let lines: Vec<&str> = t.lines().collect();
    assert_eq!(lines.len(), 2 + 2 * 4);
    assert!(lines[0].starts_with("| N |"));
    assert!(t.contains("Halton"));
}

#[test]
fn json_format() {
    let sets = vec![
        SeedSet::random_de_bruijn(2, 1).unwrap(),
        SeedSet::random_de_bruijn(1, 2).unwrap(),
    ];
    let j = to_json(&sets);
    assert_eq!(j["format"], FORMAT_NAME);
    assert_eq!(j["version"], FORMAT_VERSION);
    let l0 = &j["layers"][0];
    assert_eq!(l0["order"], 2);
    assert_eq!(l0["count"], 16);
    assert_eq!(l0["de_bruijn"], true);
    let digits = l0["digits"].as_str().unwrap();
    assert_eq!(digits.len(), 16);
    let ub = l0["u_bits"].as_str().unwrap().as_bytes();
    let vb = l0["v_bits"].as_str().unwrap().as_bytes();
    for (k, c) in digits.bytes().enumerate() {
        assert_eq!(c - b'0', 2 * (ub[k] - b'0') + (vb[k] - b'0'));
    }
    assert_eq!(l0["packed_u"].as_array().unwrap().len(), 1);
    let seeds = l0["seeds"].as_array().unwrap();
    assert_eq!(seeds.len(), 16);
    for (i, s) in seeds.iter().enumerate() {
        assert_eq!(s["index"], i);
        let f = sets[0].seed_f64(i);
        assert_eq!(s["u"].as_f64().unwrap(), f[0]);
        assert_eq!(s["v"].as_f64().unwrap(), f[1]);
        let sb = sets[0].survivor_bits(i);
        assert_eq!(s["survivor"][0], sb[0]);
        assert_eq!(s["cell"][1], sets[0].cell(i)[1]);
    }
    // The printed decimals read back (with a correctly rounding parser such as Rust's
    // `str::parse`) to exactly the same doubles.
    let text = serde_json::to_string(&j).unwrap();
    for set in &sets {
        for i in 0..set.len() {
            for x in set.seed_f64(i) {
                let t = serde_json::to_string(&x).unwrap();
                assert!(text.contains(&t));
                assert_eq!(t.parse::<f64>().unwrap(), x);
            }
        }
    }
}

#[test]
fn figure_is_drawn() {
    for k in [1, 3, 5] {
        let set = SeedSet::random_de_bruijn(k, 4).unwrap();
        let img = figure_png(&set, 512);
        assert_eq!(img.dimensions(), (512, 512));
        let non_white = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(non_white > 1000);
    }
    assert_eq!(
        figure_png(&SeedSet::random_de_bruijn(2, 0).unwrap(), 0).width(),
        64
    );
}
