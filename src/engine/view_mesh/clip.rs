//! Clipping a piece by one plane, watertight across shared edges.

use super::frame::Corner;

/// Sutherland-Hodgman: the part of `polygon` where `side(corner) <= 0`. A new
/// corner on an edge is computed from the edge's ends in a fixed order (by
/// position), so both triangles sharing the edge get the same point.
pub(super) fn clip(polygon: &[Corner], side: impl Fn(&Corner) -> f64) -> Vec<Corner> {
    let mut out = Vec::with_capacity(polygon.len() + 2);
    for (i, p) in polygon.iter().enumerate() {
        let q = &polygon[(i + 1) % polygon.len()];
        let (sp, sq) = (side(p), side(q));
        if sp <= 0.0 {
            out.push(*p);
        }
        if (sp <= 0.0) != (sq <= 0.0) {
            let ((a, sa), (b, sb)) = if p.rel.to_array() < q.rel.to_array() {
                ((p, sp), (q, sq))
            } else {
                ((q, sq), (p, sp))
            };
            let t = sa / (sa - sb);
            out.push(Corner {
                rel: a.rel + (b.rel - a.rel) * t,
                bary: a.bary + (b.bary - a.bary) * t,
            });
        }
    }
    out
}
