//! The view mesh's output lists: shared model vertices once each, pieces as fans,
//! with the overdraw estimate counted as each triangle is emitted.

use glam::DVec3;

use super::frame::Piece;
use super::moving::drawn_position;
use super::WorldMesh;
use crate::scene::mesh::{Mesh, OverdrawCounter, Vertex};

/// Collects the output mesh.
pub(super) struct Emitter {
    pub(super) mesh: Mesh,
    /// Output index of each model vertex drawn shared, `u32::MAX` if none yet.
    pub(super) shared: Vec<u32>,
    /// The positions' scale ([`drawn_scale`](super::build::drawn_scale)).
    pub(super) scale: f64,
    /// The overdraw estimate of the triangles emitted so far, with the camera the
    /// mesh is drawn with ([`super::ViewMesh::camera`]).
    pub(super) overdraw: OverdrawCounter,
    /// The pixel position of each output vertex ([`OverdrawCounter::project`]),
    /// for the triangles that share it.
    pub(super) screen: Vec<Option<[f64; 2]>>,
}

impl Emitter {
    pub(super) fn shared_triangle(&mut self, tri: &[u32; 3], rel: &[DVec3; 3], mesh: &WorldMesh) {
        // Unrolled: this runs for most triangles in view, in every frame.
        let a = self.shared_vertex(tri[0], rel[0], mesh);
        let b = self.shared_vertex(tri[1], rel[1], mesh);
        let c = self.shared_vertex(tri[2], rel[2], mesh);
        self.overdraw.triangle(a, b, c);
    }

    /// Emits the index of model vertex `i` (and the vertex, the first time);
    /// returns its pixel position.
    fn shared_vertex(&mut self, i: u32, rel: DVec3, mesh: &WorldMesh) -> Option<[f64; 2]> {
        let i = i as usize;
        if self.shared[i] == u32::MAX {
            let position = drawn_position(rel, self.scale);
            self.shared[i] = self.mesh.vertices.len() as u32;
            self.screen.push(self.overdraw.project(position));
            self.mesh.vertices.push(Vertex {
                position,
                ..mesh.shared_vertex(i as u32)
            });
        }
        let k = self.shared[i];
        self.mesh.indices.push(k);
        self.screen[k as usize]
    }

    pub(super) fn piece(&mut self, piece: &Piece) {
        let base = self.mesh.vertices.len() as u32;
        self.mesh.vertices.extend_from_slice(&piece.vertices);
        for v in &piece.vertices {
            self.screen.push(self.overdraw.project(v.position));
        }
        for k in 1..piece.vertices.len() as u32 - 1 {
            self.mesh.indices.extend([base, base + k, base + k + 1]);
            let s = |j: u32| self.screen[(base + j) as usize];
            let (a, b, c) = (s(0), s(k), s(k + 1));
            self.overdraw.triangle(a, b, c);
        }
    }
}
