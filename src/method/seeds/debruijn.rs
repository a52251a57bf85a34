//! Random quaternary de Bruijn sequences, as random Eulerian circuits of the de Bruijn
//! graph (linear time, iterative Hierholzer).

use super::rng::Rng;

/// A quaternary de Bruijn sequence of order `order` (`order >= 1`, caller checks the
/// upper bound): `4^order` digits in `0..4` in which every cyclic window of `order`
/// digits occurs exactly once.
///
/// The de Bruijn graph has the `4^(order-1)` words of `order - 1` digits as nodes and
/// the `4^order` words of `order` digits as edges (`x -> (4x + c) mod 4^(order-1)`,
/// labelled by the appended digit `c`). Each node's four out-edges are shuffled with
/// the generator, the start node is random, and Hierholzer's algorithm walks an
/// Eulerian circuit; the appended digits along the circuit form the sequence. For
/// `order = 1` there is one node with four loops, so the result is a random permutation
/// of `0..4`. Different generator states give (very likely) different sequences.
pub(crate) fn random_de_bruijn(order: u32, rng: &mut Rng) -> Vec<u8> {
    let nodes = 1usize << (2 * (order - 1));
    let edges = nodes * 4;
    let mask = nodes - 1;
    // Out-edge order per node: a shuffled permutation of the digits.
    let mut out: Vec<[u8; 4]> = Vec::with_capacity(nodes);
    for _ in 0..nodes {
        let mut p = [0u8, 1, 2, 3];
        rng.shuffle(&mut p);
        out.push(p);
    }
    let mut used = vec![0u8; nodes];
    let start = rng.below(nodes as u32) as usize;

    let mut node_stack: Vec<usize> = Vec::with_capacity(edges + 1);
    let mut digit_stack: Vec<u8> = Vec::with_capacity(edges);
    let mut circuit: Vec<u8> = Vec::with_capacity(edges);
    node_stack.push(start);
    while let Some(&v) = node_stack.last() {
        let k = used[v] as usize;
        if k < 4 {
            used[v] += 1;
            let c = out[v][k];
            node_stack.push(((v << 2) | c as usize) & mask);
            digit_stack.push(c);
        } else {
            node_stack.pop();
            if let Some(c) = digit_stack.pop() {
                circuit.push(c);
            }
        }
    }
    circuit.reverse();
    debug_assert_eq!(circuit.len(), edges);
    circuit
}

/// Whether `digits` (base-4, length `4^order`) is a de Bruijn sequence of `order`:
/// every cyclic window of `order` digits occurs exactly once.
pub(crate) fn is_de_bruijn(digits: &[u8], order: u32) -> bool {
    let n = digits.len();
    if order == 0 || n != 1usize << (2 * order) || digits.iter().any(|&d| d > 3) {
        return false;
    }
    let mut seen = vec![false; n];
    for i in 0..n {
        let mut w = 0usize;
        for k in 0..order as usize {
            w = (w << 2) | digits[(i + k) % n] as usize;
        }
        if seen[w] {
            return false;
        }
        seen[w] = true;
    }
    true
}
