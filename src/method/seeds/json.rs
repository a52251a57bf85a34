//! JSON export of seed sets, in a format other tools can check independently (the
//! format is described in `docs/seeds.md`).

use serde::Serialize;

use super::quality::{quality, Quality};
use super::SeedSet;

/// The `format` field of the JSON document.
pub const FORMAT_NAME: &str = "rptam-seeds";
/// The `version` field of the JSON document.
pub const FORMAT_VERSION: u32 = 1;

#[derive(Serialize)]
struct Document {
    format: &'static str,
    version: u32,
    layers: Vec<Layer>,
}

#[derive(Serialize)]
struct Layer {
    layer: usize,
    order: u32,
    count: usize,
    de_bruijn: bool,
    digits: String,
    u_bits: String,
    v_bits: String,
    packed_period: usize,
    packed_u: Vec<u32>,
    packed_v: Vec<u32>,
    quality: Quality,
    seeds: Vec<Seed>,
}

#[derive(Serialize)]
struct Seed {
    index: usize,
    u: f64,
    v: f64,
    cell: [u32; 2],
    survivor: [u8; 2],
}

fn bit_string(bits: &[u8]) -> String {
    bits.iter().map(|&b| char::from(b'0' + b)).collect()
}

/// The JSON document for `sets` (one entry per hatching layer, in order):
///
/// ```text
/// { "format": "rptam-seeds", "version": 1,
///   "layers": [ { "layer", "order", "count", "de_bruijn", "digits", "u_bits",
///                 "v_bits", "packed_period", "packed_u", "packed_v", "quality",
///                 "seeds": [ { "index", "u", "v", "cell", "survivor" } ] } ] }
/// ```
///
/// `u` and `v` are the correctly rounded doubles ([`SeedSet::seed_f64`]); serde_json
/// prints the shortest decimal that reads back to the same double.
pub fn to_json(sets: &[SeedSet]) -> serde_json::Value {
    let layers = sets
        .iter()
        .enumerate()
        .map(|(layer, set)| {
            let (packed_u, packed_v) = set.packed_words();
            let points = set.points_f64();
            Layer {
                layer,
                order: set.order(),
                count: set.len(),
                de_bruijn: set.is_de_bruijn(),
                digits: bit_string(set.digits()),
                u_bits: bit_string(set.u_bits()),
                v_bits: bit_string(set.v_bits()),
                packed_period: set.packed_period(),
                packed_u,
                packed_v,
                quality: quality(&points),
                seeds: points
                    .iter()
                    .enumerate()
                    .map(|(index, p)| Seed {
                        index,
                        u: p[0],
                        v: p[1],
                        cell: set.cell(index),
                        survivor: set.survivor_bits(index),
                    })
                    .collect(),
            }
        })
        .collect();
    let doc = Document {
        format: FORMAT_NAME,
        version: FORMAT_VERSION,
        layers,
    };
    // Serialising plain structs of numbers and strings cannot fail; the fallback
    // keeps library code free of panics all the same.
    serde_json::to_value(doc).unwrap_or(serde_json::Value::Null)
}
