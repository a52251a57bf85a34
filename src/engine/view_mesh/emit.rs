//! The view mesh's output lists: shared model vertices once each, pieces as fans.

use glam::DVec3;

use super::frame::Piece;
use super::WorldMesh;
use crate::scene::mesh::{Mesh, Vertex};

/// Collects the output mesh.
pub(super) struct Emitter {
    pub(super) mesh: Mesh,
    /// Output index of each model vertex drawn shared, `u32::MAX` if none yet.
    pub(super) shared: Vec<u32>,
    /// The positions' scale ([`drawn_scale`](super::build::drawn_scale)).
    pub(super) scale: f64,
}

impl Emitter {
    pub(super) fn shared_triangle(&mut self, tri: &[u32; 3], rel: &[DVec3; 3], mesh: &WorldMesh) {
        // Unrolled: this runs for most triangles in view, in every frame.
        self.shared_vertex(tri[0], rel[0], mesh);
        self.shared_vertex(tri[1], rel[1], mesh);
        self.shared_vertex(tri[2], rel[2], mesh);
    }

    fn shared_vertex(&mut self, i: u32, rel: DVec3, mesh: &WorldMesh) {
        let i = i as usize;
        let rel = rel * self.scale;
        if self.shared[i] == u32::MAX {
            self.shared[i] = self.mesh.vertices.len() as u32;
            self.mesh.vertices.push(Vertex {
                position: [rel.x as f32, rel.y as f32, rel.z as f32],
                ..mesh.shared_vertex(i as u32)
            });
        }
        self.mesh.indices.push(self.shared[i]);
    }

    pub(super) fn piece(&mut self, piece: &Piece) {
        let base = self.mesh.vertices.len() as u32;
        self.mesh.vertices.extend_from_slice(&piece.vertices);
        for k in 1..piece.vertices.len() as u32 - 1 {
            self.mesh.indices.extend([base, base + k, base + k + 1]);
        }
    }
}
