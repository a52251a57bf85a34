//! The seed sets of a style packed for the GPU buffers: the u and v bit strings of
//! every layer one after another, and the table of exact seed coordinates.

use crate::gpu::layout::SeedStrings;

use super::{window_to_f32, SeedSet};

/// The u and v strings of every layer, packed one after another.
#[derive(Clone, Debug, PartialEq)]
pub struct PackedSeeds {
    /// All words, layer after layer: u words then v words.
    pub words: Vec<u32>,
    /// Where each layer's strings are in `words`.
    pub layers: Vec<SeedStrings>,
    /// Per seed of every layer, in order: (x, y, survivor u, survivor v), exactly
    /// what `seed_position` and `seed_survivor` in seeds.glsl reconstruct. The
    /// hatching pass reads this (one load per seed); layer l starts at
    /// [`PackedSeeds::table_offset`]`(l)`.
    pub table: Vec<[f32; 4]>,
}

impl PackedSeeds {
    /// Packs the strings of `sets` (one per layer).
    pub fn new(sets: &[SeedSet]) -> Self {
        let mut words = Vec::new();
        let mut layers = Vec::with_capacity(sets.len());
        let mut table = Vec::new();
        for set in sets {
            for i in 0..set.len() {
                let w = set.window32(i);
                let surv = set.survivor_bits(i);
                table.push([
                    window_to_f32(w[0]),
                    window_to_f32(w[1]),
                    f32::from(surv[0]),
                    f32::from(surv[1]),
                ]);
            }
            let (u, v) = set.packed_words();
            let u_offset = words.len() as u32;
            words.extend_from_slice(&u);
            let v_offset = words.len() as u32;
            words.extend_from_slice(&v);
            layers.push(SeedStrings {
                seed_count: set.len() as u32,
                word_count: u.len() as u32,
                u_offset,
                v_offset,
            });
        }
        Self {
            words,
            layers,
            table,
        }
    }

    /// Index of layer `l`'s first seed in [`PackedSeeds::table`].
    pub fn table_offset(&self, l: usize) -> u32 {
        self.layers[..l].iter().map(|s| s.seed_count).sum()
    }
}
