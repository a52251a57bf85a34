//! What a coverage texture is, without a GPU: how to build it ([`CoverageDesc`]),
//! where everything of it lives for a style ([`CoveragePlan`]) and its contents
//! ([`CoverageData`], what the GPU passes write and the CPU reference computes).

use crate::gpu::layout::{CoverageLayer, CoverageParams, CoverageStats};
use crate::method::seeds::PackedSeeds;
use crate::method::style::{stroke_fit, StrokeFit, Style};
use crate::util::error::{Error, Result};

pub use crate::method::style::FOOTPRINT_MARGIN;

/// How to build a coverage texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoverageDesc {
    /// Texels per side, a power of two in 8..=1024.
    pub resolution: u32,
    /// Words per texel of the ID lists (one count word, then two IDs per word), >= 2.
    pub list_words: u32,
}

impl Default for CoverageDesc {
    /// 128 x 128 texels with lists of 14 IDs (8 words), chosen by measurement:
    /// see BENCHMARKS.md.
    fn default() -> Self {
        Self {
            resolution: 128,
            list_words: 8,
        }
    }
}

impl CoverageDesc {
    /// IDs that fit in one list.
    pub fn list_capacity(&self) -> u32 {
        2 * (self.list_words - 1)
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        let max = crate::gpu::layout::COVERAGE_MAX_RESOLUTION;
        if !self.resolution.is_power_of_two() || !(8..=max).contains(&self.resolution) {
            return Err(Error::invalid(
                "coverage resolution",
                format!("{} is not a power of two in 8..={max}", self.resolution),
            ));
        }
        if !(2..=513).contains(&self.list_words) {
            return Err(Error::invalid(
                "coverage list words",
                format!(
                    "{} is outside 2..=513 (one count word plus two IDs per word)",
                    self.list_words
                ),
            ));
        }
        Ok(())
    }
}

/// Where everything of a coverage texture lives, derived from a style.
#[derive(Clone, Debug, PartialEq)]
pub struct CoveragePlan {
    /// Build parameters.
    pub desc: CoverageDesc,
    /// Per-layer footprint geometry and buffer offsets.
    pub layers: Vec<CoverageLayer>,
    /// Seed strings of all layers.
    pub seeds: PackedSeeds,
    /// Total mask words (all layers).
    pub mask_words: u64,
    /// Total list words (all layers).
    pub list_words: u64,
}

impl CoveragePlan {
    /// Computes footprints and offsets; refuses strokes that do not fit in a tile.
    pub fn new(style: &Style, desc: &CoverageDesc) -> Result<Self> {
        style.validate()?;
        desc.validate()?;
        let texels = u64::from(desc.resolution) * u64::from(desc.resolution);
        let mut layers = Vec::with_capacity(style.layers.len());
        let (mut mask_words, mut list_words) = (0u64, 0u64);
        for (i, layer) in style.layers.iter().enumerate() {
            let StrokeFit { dir, half, aabb } =
                stroke_fit(i, style.density, layer.stroke_px, layer.angle_deg)?;
            let words_per_texel = (layer.seeds.len() as u32 / 32).max(1);
            layers.push(CoverageLayer {
                dir: [dir[0] as f32, dir[1] as f32],
                half_size: [
                    (half[0] + FOOTPRINT_MARGIN) as f32,
                    (half[1] + FOOTPRINT_MARGIN) as f32,
                ],
                aabb_half: [aabb[0] as f32, aabb[1] as f32],
                mask_offset: u32::try_from(mask_words)
                    .map_err(|_| Error::invalid("coverage size", "masks exceed 2^32 words"))?,
                words_per_texel,
                list_offset: u32::try_from(list_words)
                    .map_err(|_| Error::invalid("coverage size", "lists exceed 2^32 words"))?,
                ..Default::default()
            });
            mask_words += texels * u64::from(words_per_texel);
            list_words += texels * u64::from(desc.list_words);
        }
        if mask_words > u64::from(u32::MAX) || list_words > u64::from(u32::MAX) {
            return Err(Error::invalid(
                "coverage size",
                "buffers exceed 2^32 words; lower the resolution",
            ));
        }
        let sets: Vec<_> = style.layers.iter().map(|l| l.seeds.clone()).collect();
        Ok(Self {
            desc: *desc,
            layers,
            seeds: PackedSeeds::new(&sets),
            mask_words,
            list_words,
        })
    }

    /// Push constants of both passes.
    pub fn params(&self) -> CoverageParams {
        CoverageParams {
            resolution: self.desc.resolution,
            list_words: self.desc.list_words,
            layer_count: self.layers.len() as u32,
            _pad0: 0,
        }
    }

    /// Largest seed count of any layer.
    pub fn max_seeds(&self) -> u32 {
        self.seeds
            .layers
            .iter()
            .map(|s| s.seed_count)
            .max()
            .unwrap_or(0)
    }

    /// Bytes of GPU memory for masks and lists.
    pub fn memory_bytes(&self) -> u64 {
        4 * (self.mask_words + self.list_words)
    }
}

/// The CPU result of both passes, in the GPU buffers' layout.
#[derive(Clone, Debug, PartialEq)]
pub struct CoverageData {
    /// All layers' bitmasks.
    pub masks: Vec<u32>,
    /// All layers' ID lists.
    pub lists: Vec<u32>,
    /// Per-layer statistics.
    pub stats: Vec<CoverageStats>,
}
