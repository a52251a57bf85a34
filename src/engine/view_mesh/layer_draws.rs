//! The hatching draws of a view mesh, split by how many layers each cluster's
//! tone can reach: the view mesh's triangles come in runs of one cluster each
//! ([`ClusterRuns`], recorded while the mesh is emitted), and consecutive runs
//! whose clusters reach the same number of the frame's listed layers make one
//! draw with that [`LayerDraw::layer_limit`]. The draws keep the mesh's order (one
//! draw of the whole index list and these draws rasterize the same triangles in
//! the same order, so ties of the depth test go the same way), and each limit is
//! exact: the frame's layer list ascends in where the layers' tone ranges start
//! ([`crate::method::reach::shaded_layers`]), a cluster reaches a prefix of it (the
//! layers that start below its tone bound, [`bounded_tone`] of its own vertex
//! bounds), and the shader's loop stops at the first listed layer a pixel's tone
//! does not reach, so it would stop at the limit anyway.
//!
//! The view mesh's vertices interpolate the model's within its triangles, so a
//! cluster's bounds (over the model's vertices drawn shared) hold for its clipped
//! and cut pieces too, as the whole mesh's bounds hold for every view mesh.

use glam::DMat4;

use super::WorldMesh;
use crate::method::calibration::Calibration;
use crate::method::reach::{bounded_tone, Reach};
use crate::method::settings::HatchSettings;
use crate::method::style::Style;
use crate::passes::hatch::LayerDraw;
use crate::scene::clusters::Clusters;

/// Where each cluster's triangles start in a view mesh's index list: runs of
/// consecutive triangles from one cluster, in the list's order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ClusterRuns {
    /// `(cluster, first index)` per run, first indices ascending; a run ends where
    /// the next begins (the last at the end of the list).
    runs: Vec<(u32, u32)>,
    /// The cluster of the last run and its triangles `first..end`.
    current: Option<(u32, u32, u32)>,
}

impl ClusterRuns {
    /// Notes that world triangle `t` (numbered as [`WorldMesh::triangles`], whose
    /// runs `clusters` are) emits its triangles from index `first_index` on, and
    /// returns its cluster (`None` where no cluster holds it).
    pub(super) fn enter(&mut self, clusters: &Clusters, t: u32, first_index: usize) -> Option<u32> {
        if let Some((k, first, end)) = self.current {
            if (first..end).contains(&t) {
                return Some(k);
            }
        }
        let k = clusters
            .list
            .partition_point(|c| c.first <= t)
            .saturating_sub(1);
        let c = clusters.list.get(k)?;
        let k = k as u32;
        self.current = Some((k, c.first, c.first + c.count));
        let first_index = first_index as u32;
        match self.runs.last_mut() {
            // The last run emitted nothing: this one replaces it.
            Some(last) if last.1 == first_index => *last = (k, first_index),
            _ => self.runs.push((k, first_index)),
        }
        Some(k)
    }

    /// The runs: `(cluster, first index)`.
    pub fn runs(&self) -> &[(u32, u32)] {
        &self.runs
    }

    /// The bytes its list holds on the heap (its capacity).
    pub fn heap_bytes(&self) -> usize {
        self.runs.capacity() * std::mem::size_of::<(u32, u32)>()
    }
}

/// The draws of one frame ([`WorldMesh::layer_draws`]) and what they skip.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LayerDraws {
    /// The draws, in the index list's order, covering it (reported by their
    /// count, `draw_count`).
    #[serde(skip)]
    pub draws: Vec<LayerDraw>,
    /// How many draws.
    pub draw_count: usize,
    /// The layers the frame lists (the whole mesh's bound): a draw with this
    /// limit skips nothing.
    pub frame_layers: u32,
    /// Entry `n`: the view mesh's triangles drawn with limit `n`.
    pub triangles_by_limit: Vec<usize>,
    /// Triangles times the listed layers their limit cuts: the layer
    /// evaluations no fragment of them makes (per fragment drawn, at most that
    /// many fewer; the shader's loop may have stopped earlier by itself).
    pub triangle_layers_skipped: usize,
}

impl WorldMesh {
    /// The hatching draws of its view mesh whose triangles start in `runs` and
    /// which holds `index_count` indices, for a frame that lists the layers of
    /// `frame` ([`Reach`] of the whole mesh's bound) with `style`, its
    /// `calibration` and `settings` (`textured`: the draw has a base colour
    /// texture): each cluster's limit is how many of those layers its own bound
    /// reaches, and `limit_offset` is added to it (a test's negative control: -1
    /// is a limit one too low; 0 otherwise).
    #[allow(clippy::too_many_arguments)]
    pub fn layer_draws(
        &self,
        runs: &ClusterRuns,
        index_count: u32,
        style: &Style,
        calibration: &Calibration,
        settings: &HatchSettings,
        textured: bool,
        frame: Reach,
        limit_offset: i32,
    ) -> LayerDraws {
        let frame_layers = frame.count();
        let mut out = LayerDraws {
            frame_layers,
            triangles_by_limit: vec![0; frame_layers as usize + 1],
            ..LayerDraws::default()
        };
        let limit_of = |cluster: u32| {
            let c = &self.clusters.list[cluster as usize];
            let tone = bounded_tone(c.bounds.as_ref(), DMat4::IDENTITY, textured, settings);
            let reached = Reach::of(style, calibration, tone).layers & frame.layers;
            reached
                .count_ones()
                .saturating_add_signed(limit_offset)
                .min(frame_layers)
        };
        let r = runs.runs();
        let mut push = |first: u32, end: u32, limit: u32| match out.draws.last_mut() {
            Some(last) if last.layer_limit == limit => last.index_count = end - last.first_index,
            _ => out.draws.push(LayerDraw {
                first_index: first,
                index_count: end - first,
                layer_limit: limit,
            }),
        };
        // Indices before the first run (none: every triangle enters its run
        // before it is emitted) would be drawn with every layer.
        let mut start = 0;
        for (k, &(cluster, first)) in r.iter().enumerate() {
            let end = r
                .get(k + 1)
                .map_or(index_count, |next| next.1)
                .min(index_count);
            if first > start {
                push(start, first.min(index_count), frame_layers);
            }
            if end > first {
                push(first, end, limit_of(cluster));
            }
            start = start.max(end);
        }
        if start < index_count {
            push(start, index_count, frame_layers);
        }
        out.draw_count = out.draws.len();
        for d in &out.draws {
            let triangles = d.index_count as usize / 3;
            out.triangles_by_limit[d.layer_limit as usize] += triangles;
            out.triangle_layers_skipped += triangles * (frame_layers - d.layer_limit) as usize;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::method::reach::shaded_layers;
    use crate::scene::camera::{Camera, Lens};
    use crate::scene::model::teapot::teapot;

    /// The draws cover the view mesh's index list once, in order; each run's
    /// cluster is the one whose triangles it holds; each draw's limit is the
    /// number of listed layers its clusters' bounds reach (a prefix of the list),
    /// and the teapot seen whole has draws with fewer layers than the frame (its
    /// lit side). A close view (clipped pieces, clusters culled) holds the same.
    #[test]
    fn draws_cover_the_mesh_in_order_with_each_clusters_limit() {
        let world = WorldMesh::new(&teapot(8).unwrap(), DMat4::IDENTITY).unwrap();
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let calibration = Calibration::raw(4);
        let settings = HatchSettings::default();
        let lens = Lens {
            fov_y: 0.8,
            near: 0.05,
            far: 20.0,
        };
        let tone = |c: u32| {
            let c = &world.clusters.list[c as usize];
            bounded_tone(c.bounds.as_ref(), DMat4::IDENTITY, false, &settings)
        };
        let frame = Reach::of(
            &style,
            &calibration,
            bounded_tone(world.bounds.as_ref(), DMat4::IDENTITY, false, &settings),
        );
        assert_eq!(frame.count(), 4, "the whole teapot reaches every layer");
        let list = shaded_layers(&style, frame.layers);
        for (k, eye) in [DVec3::new(0.0, 1.0, 6.0), DVec3::new(0.3, 0.8, 1.6)]
            .into_iter()
            .enumerate()
        {
            let camera = Camera::look_at(eye, DVec3::new(0.0, 0.7, 0.0), DVec3::Y, &lens, 96, 64);
            let view = world.view_mesh(&camera, &style, settings.level_limit);
            let n = view.mesh.indices.len() as u32;
            let d = world.layer_draws(
                &view.runs,
                n,
                &style,
                &calibration,
                &settings,
                false,
                frame,
                0,
            );
            let mut next = 0;
            for draw in &d.draws {
                assert_eq!(draw.first_index, next, "view {k}");
                assert!(draw.index_count > 0 && draw.index_count % 3 == 0);
                next += draw.index_count;
            }
            assert_eq!(next, n, "view {k}: the draws cover the list");
            let limit_at = |index: u32| {
                d.draws
                    .iter()
                    .find(|x| (x.first_index..x.first_index + x.index_count).contains(&index))
                    .unwrap()
                    .layer_limit
            };
            let runs = view.runs.runs();
            assert!(runs.len() > 1);
            for (r, &(cluster, first)) in runs.iter().enumerate() {
                let end = runs.get(r + 1).map_or(n, |x| x.1);
                assert!(first < end, "view {k}: run {r} is empty");
                let reached = Reach::of(&style, &calibration, tone(cluster)).layers;
                // A prefix of the frame's list: the layers it reaches come first.
                let limit = limit_at(first);
                for (e, &l) in list.iter().enumerate() {
                    assert_eq!(
                        reached >> l & 1 == 1,
                        e < limit as usize,
                        "view {k}, run {r}"
                    );
                }
                assert!((first..end).all(|i| limit_at(i) == limit));
            }
            let fewer: usize = d.triangles_by_limit[..4].iter().sum();
            assert!(d.triangle_layers_skipped >= fewer, "view {k}: {d:?}");
            // Seen whole, the lit side reaches fewer layers (the close view sees
            // the shadowed side).
            assert!(k == 1 || fewer > 0, "view {k}: {d:?}");
            assert_eq!(d.triangles_by_limit.iter().sum::<usize>() as u32, n / 3);
            assert_eq!(d.draw_count, d.draws.len());
            // Fewer draws than runs: neighbouring clusters often reach as many.
            assert!(d.draws.len() < runs.len(), "view {k}");
            assert!(k == 0 || view.clipped > 0, "the close view clips");
            // The negative control's offset lowers every limit by one, to 0.
            let low = world.layer_draws(
                &view.runs,
                n,
                &style,
                &calibration,
                &settings,
                false,
                frame,
                -1,
            );
            let cut = |x: &LayerDraws| -> usize { x.triangle_layers_skipped };
            assert!(cut(&low) > cut(&d));
        }
    }
}
