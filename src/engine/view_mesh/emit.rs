//! The view mesh's output lists in the model's layout: triangles that keep the
//! model's vertices index its shared vertices at their fixed slots, clipped and
//! cut pieces append their own vertices after those, as fans; the overdraw
//! estimate is counted as each triangle is emitted.

use super::frame::Piece;
use crate::scene::mesh::{OverdrawCounter, Vertex};

/// Collects the output lists.
pub(super) struct Emitter<'a> {
    /// Each model vertex's slot in the layout ([`super::WorldMesh::layout_slots`]).
    pub(super) slots: &'a [u32],
    /// The vertices of the clipped and cut pieces, which follow the layout's
    /// `block` shared vertices.
    pub(super) pieces: Vec<Vertex>,
    pub(super) block: usize,
    pub(super) indices: Vec<u32>,
    /// The overdraw estimate of the triangles emitted so far, with the camera the
    /// mesh is drawn with ([`super::ViewMesh::camera`]).
    pub(super) overdraw: OverdrawCounter,
    /// The pixel position of each shared vertex at its slot
    /// ([`OverdrawCounter::project`]).
    pub(super) screen: Vec<Option<[f64; 2]>>,
    /// The same of the vertices of the piece being emitted (a piece's
    /// triangles name its own vertices alone, so nothing proportional to the
    /// pieces is kept).
    pub(super) piece_screen: Vec<Option<[f64; 2]>>,
}

impl Emitter<'_> {
    /// Emits model triangle `tri` with the model's vertices (always inlined, as
    /// [`OverdrawCounter::triangle`]: it runs for most triangles in view).
    #[inline(always)]
    pub(super) fn shared_triangle(&mut self, tri: &[u32; 3]) {
        // Unrolled: this runs for most triangles in view, in every frame.
        let (a, b, c) = (
            self.slots[tri[0] as usize],
            self.slots[tri[1] as usize],
            self.slots[tri[2] as usize],
        );
        self.indices.extend_from_slice(&[a, b, c]);
        let s = &self.screen;
        let (a, b, c) = (s[a as usize], s[b as usize], s[c as usize]);
        self.overdraw.triangle(a, b, c);
    }

    pub(super) fn piece(&mut self, piece: &Piece) {
        let base = (self.block + self.pieces.len()) as u32;
        self.pieces.extend_from_slice(&piece.vertices);
        self.piece_screen.clear();
        for v in &piece.vertices {
            self.piece_screen.push(self.overdraw.project(v.position));
        }
        for k in 1..piece.vertices.len() as u32 - 1 {
            self.indices.extend([base, base + k, base + k + 1]);
            let s = |j: u32| self.piece_screen[j as usize];
            let (a, b, c) = (s(0), s(k), s(k + 1));
            self.overdraw.triangle(a, b, c);
        }
    }
}
