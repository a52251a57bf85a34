//! CPU mirror of both coverage passes.
//!
//! The footprint test repeats the shader's f32 operations in the same order (the
//! shader marks them `precise`, so neither side fuses or reorders them), hence the
//! masks agree bit for bit. The compaction is plain integer work.

use crate::gpu::layout::{CoverageLayer, CoverageStats};
use crate::method::coverage::{CoverageData, CoveragePlan};
use crate::method::seeds::window_to_f32;

/// The shader's `footprint_overlaps_texel`, in f32.
fn overlaps(layer: &CoverageLayer, c: [f32; 2], cell: [i32; 2], inv_res: f32) -> bool {
    let p = [
        (cell[0] as f32 + 0.5) * inv_res,
        (cell[1] as f32 + 0.5) * inv_res,
    ];
    let q = [p[0] - c[0], p[1] - c[1]];
    let h = 0.5 * inv_res;
    let limit_x = layer.aabb_half[0] + h;
    let limit_y = layer.aabb_half[1] + h;
    if q[0].abs() > limit_x || q[1].abs() > limit_y {
        return false;
    }
    let d = layer.dir;
    let along = q[0] * d[0] + q[1] * d[1];
    let across = q[1] * d[0] - q[0] * d[1];
    let reach = h * (d[0].abs() + d[1].abs());
    along.abs() <= layer.half_size[0] + reach && across.abs() <= layer.half_size[1] + reach
}

/// Pass 1 on the CPU: the bitmasks of every layer.
pub fn build_masks(plan: &CoveragePlan, sets: &[crate::method::seeds::SeedSet]) -> Vec<u32> {
    let res = plan.desc.resolution;
    let (resf, inv_res) = (res as f32, 1.0 / res as f32);
    let wrap = res as i32 - 1;
    let mut masks = vec![0u32; plan.mask_words as usize];
    for (layer, set) in plan.layers.iter().zip(sets) {
        for seed in 0..set.len() {
            let w = set.window32(seed);
            let c = [window_to_f32(w[0]), window_to_f32(w[1])];
            let lo = [
                ((c[0] - layer.aabb_half[0]) * resf).floor() as i32,
                ((c[1] - layer.aabb_half[1]) * resf).floor() as i32,
            ];
            let hi = [
                ((c[0] + layer.aabb_half[0]) * resf).floor() as i32,
                ((c[1] + layer.aabb_half[1]) * resf).floor() as i32,
            ];
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    if overlaps(layer, c, [x, y], inv_res) {
                        let texel = ((y & wrap) as u32 * res + (x & wrap) as u32) as usize;
                        let index = layer.mask_offset as usize
                            + texel * layer.words_per_texel as usize
                            + seed / 32;
                        masks[index] |= 1 << (seed % 32);
                    }
                }
            }
        }
    }
    masks
}

/// Pass 2 on the CPU: lists and statistics from the masks.
pub fn compact(plan: &CoveragePlan, masks: &[u32]) -> (Vec<u32>, Vec<CoverageStats>) {
    let res = plan.desc.resolution as usize;
    let list_words = plan.desc.list_words as usize;
    let capacity = plan.desc.list_capacity();
    let mut lists = vec![0u32; plan.list_words as usize];
    let mut stats = vec![CoverageStats::default(); plan.layers.len()];
    for (l, layer) in plan.layers.iter().enumerate() {
        let wpt = layer.words_per_texel as usize;
        for texel in 0..res * res {
            let m = &masks[layer.mask_offset as usize + texel * wpt..][..wpt];
            let ids: Vec<u32> = (0..wpt)
                .flat_map(|w| {
                    (0..32u32)
                        .filter(move |&b| m[w] >> b & 1 == 1)
                        .map(move |b| w as u32 * 32 + b)
                })
                .collect();
            let count = ids.len() as u32;
            let out = &mut lists[layer.list_offset as usize + texel * list_words..][..list_words];
            out[0] = count;
            if count <= capacity {
                for (k, id) in ids.iter().enumerate() {
                    out[1 + k / 2] |= id << (16 * (k % 2));
                }
            } else {
                stats[l].overflow_texels += 1;
            }
            stats[l].total_ids += count;
            stats[l].max_ids = stats[l].max_ids.max(count);
            stats[l].empty_texels += u32::from(count == 0);
        }
    }
    (lists, stats)
}

/// Both passes on the CPU.
pub fn build(plan: &CoveragePlan, sets: &[crate::method::seeds::SeedSet]) -> CoverageData {
    let masks = build_masks(plan, sets);
    let (lists, stats) = compact(plan, &masks);
    CoverageData {
        masks,
        lists,
        stats,
    }
}
