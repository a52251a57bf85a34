//! A bounding volume hierarchy over triangles in f64, for the CPU references: a
//! binned surface-area-heuristic build and an iterative nearest-hit traversal with
//! Möller–Trumbore ray/triangle intersection.

use glam::DVec3;

/// A triangle `a, a + e1, a + e2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// First corner.
    pub a: DVec3,
    /// Second corner minus the first.
    pub e1: DVec3,
    /// Third corner minus the first.
    pub e2: DVec3,
}

/// Where a line meets a triangle's plane: the line parameter and the barycentric
/// coordinates of the point, `p = (1 - u - v) a + u b + v c`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneHit {
    /// Line parameter: `p = origin + t dir`.
    pub t: f64,
    /// Weight of the second corner.
    pub u: f64,
    /// Weight of the third corner.
    pub v: f64,
}

/// The nearest triangle along a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the triangle in the list the hierarchy was built from.
    pub triangle: u32,
    /// Where the ray meets it.
    pub at: PlaneHit,
}

impl Triangle {
    /// The triangle with corners `a`, `b`, `c`.
    pub fn new(a: DVec3, b: DVec3, c: DVec3) -> Self {
        Self {
            a,
            e1: b - a,
            e2: c - a,
        }
    }

    /// Where the line `origin + t dir` (any `t`) meets the triangle's plane, inside
    /// the triangle or not (Möller–Trumbore without the range tests); `None` for a
    /// line parallel to the plane or a degenerate triangle.
    pub fn line_hit(&self, origin: DVec3, dir: DVec3) -> Option<PlaneHit> {
        let q = dir.cross(self.e2);
        let det = self.e1.dot(q);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = 1.0 / det;
        let s = origin - self.a;
        let r = s.cross(self.e1);
        let hit = PlaneHit {
            t: self.e2.dot(r) * inv,
            u: s.dot(q) * inv,
            v: dir.dot(r) * inv,
        };
        (hit.t.is_finite() && hit.u.is_finite() && hit.v.is_finite()).then_some(hit)
    }

    /// Where the ray meets the triangle (edges included) with `0 <= t < t_max`.
    pub fn ray_hit(&self, origin: DVec3, dir: DVec3, t_max: f64) -> Option<PlaneHit> {
        self.line_hit(origin, dir)
            .filter(|h| h.u >= 0.0 && h.v >= 0.0 && h.u + h.v <= 1.0 && h.t >= 0.0 && h.t < t_max)
    }

    fn bounds(&self) -> Aabb {
        let (b, c) = (self.a + self.e1, self.a + self.e2);
        Aabb {
            lo: self.a.min(b).min(c),
            hi: self.a.max(b).max(c),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

impl Aabb {
    const EMPTY: Self = Self {
        lo: DVec3::INFINITY,
        hi: DVec3::NEG_INFINITY,
    };

    fn grow(&mut self, other: &Aabb) {
        self.lo = self.lo.min(other.lo);
        self.hi = self.hi.max(other.hi);
    }

    fn grow_point(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    fn half_area(&self) -> f64 {
        let d = (self.hi - self.lo).max(DVec3::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }

    /// Entry distance of the ray into the box, if it enters before `t_max`.
    /// An axis where the origin lies on a face of a box the ray runs parallel to
    /// gives NaN, which `min`/`max` ignore: the test is inclusive there.
    fn entry(&self, origin: DVec3, inv_dir: DVec3, t_max: f64) -> Option<f64> {
        let t1 = (self.lo - origin) * inv_dir;
        let t2 = (self.hi - origin) * inv_dir;
        let near = t1.min(t2);
        let far = t1.max(t2);
        let t0 = near.x.max(near.y).max(near.z).max(0.0);
        let t1 = far.x.min(far.y).min(far.z).min(t_max);
        (t0 <= t1).then_some(t0)
    }
}

/// A node: a leaf (`count > 0`) holds `order[first..first + count]`; an interior
/// node (`count == 0`) has its children at `first` and `first + 1`.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    first: u32,
    count: u32,
}

/// A [`Node`] as a [`BvhTree`] keeps it: its box relative to the tree's origin in
/// f32, rounded outward (32 bytes, not 56). The tree is built in f64; the boxes
/// only grow, so every cull stays conservative and the tree's shape, and with it
/// the order of visits, is the same.
#[derive(Clone, Copy, Debug)]
struct PackedNode {
    lo: [f32; 3],
    hi: [f32; 3],
    first: u32,
    count: u32,
}

/// `x` rounded to an f32 at most (`up` false) or at least (`up` true) `x`.
fn f32_outward(x: f64, up: bool) -> f32 {
    let f = x as f32;
    let (beyond, step) = if up {
        (f64::from(f) < x, 1.0f32)
    } else {
        (f64::from(f) > x, -1.0f32)
    };
    if !beyond {
        return f;
    }
    // The next f32 towards `step` (f is finite here: an infinite one is beyond
    // any finite `x` in the outward direction).
    if f == 0.0 {
        return step * f32::from_bits(1);
    }
    let bits = f.to_bits();
    if (f > 0.0) == up {
        f32::from_bits(bits + 1)
    } else {
        f32::from_bits(bits - 1)
    }
}

impl PackedNode {
    /// `node` with its box relative to `origin`, rounded outward: beyond the f64
    /// subtraction's rounding too (`2^-52` of the magnitudes, more than it).
    fn new(node: &Node, origin: DVec3) -> Self {
        let err = (node.bounds.lo.abs().max(node.bounds.hi.abs()) + origin.abs()) * f64::EPSILON;
        let (lo, hi) = (node.bounds.lo - origin - err, node.bounds.hi - origin + err);
        Self {
            lo: lo.to_array().map(|x| f32_outward(x, false)),
            hi: hi.to_array().map(|x| f32_outward(x, true)),
            first: node.first,
            count: node.count,
        }
    }

    /// Its box, relative to the tree's origin.
    fn bounds(&self) -> Aabb {
        Aabb {
            lo: DVec3::new(
                f64::from(self.lo[0]),
                f64::from(self.lo[1]),
                f64::from(self.lo[2]),
            ),
            hi: DVec3::new(
                f64::from(self.hi[0]),
                f64::from(self.hi[1]),
                f64::from(self.hi[2]),
            ),
        }
    }
}

/// Triangles per leaf below which a node is not split.
const LEAF_SIZE: usize = 2;
/// Triangles per leaf above which a node is always split.
const MAX_LEAF: usize = 8;
/// Bins of the SAH split search, per axis.
const BINS: usize = 12;
/// Cost of visiting a node relative to one triangle test.
const TRAVERSAL_COST: f64 = 1.0;

/// A bounding volume hierarchy over a triangle list.
#[derive(Clone, Debug)]
pub struct Bvh {
    triangles: Vec<Triangle>,
    tree: BvhTree,
}

/// The hierarchy of a [`Bvh`] without the triangles, for an owner that keeps
/// their corners itself and passes each triangle to the queries as they need it
/// (the camera-relative mesh's f64 positions and indices, 72 bytes a triangle
/// fewer than a copy of them).
#[derive(Clone, Debug)]
pub struct BvhTree {
    nodes: Vec<PackedNode>,
    /// The point the nodes' boxes are relative to: the root box's centre.
    origin: DVec3,
    /// The triangles of the leaves, in leaf order: a leaf holds
    /// `order[first..first + count]`, or `first..first + count` where the list is
    /// empty (after [`BvhTree::in_leaf_order`] the order is the identity, not
    /// stored).
    order: Vec<u32>,
    /// Triangles in the hierarchy.
    len: usize,
}

/// The shape of a [`BvhTree`], counted from its nodes: the work its build did and
/// a query may do, not timed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct BvhStats {
    /// Nodes (inner and leaves): at most `2 n - 1` over `n` triangles, every leaf
    /// holding at least one.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Most triangles in a leaf.
    pub largest_leaf: usize,
    /// Edges from the root to the deepest leaf.
    pub depth: usize,
    /// The build's work: over every node, the triangles below it (each is read
    /// once for the node's boxes, once per axis for its bins and once for its
    /// partition), so the sum over the triangles of their leaf's depth plus one.
    /// `n (log2(n / leaf size) + 1)` for a balanced tree; a tree that splits off a
    /// few triangles at a time makes it quadratic.
    pub build_work: u64,
}

impl Bvh {
    /// Builds the hierarchy over `triangles` (binned SAH; the triangles keep their
    /// indices in [`Hit::triangle`], until [`Bvh::in_leaf_order`] renumbers them).
    pub fn new(triangles: Vec<Triangle>) -> Self {
        let tree = BvhTree::new(&triangles);
        Self { triangles, tree }
    }

    /// The bytes it holds on the heap: its triangles, nodes and order (capacity,
    /// counted).
    pub fn heap_bytes(&self) -> usize {
        self.triangles.capacity() * std::mem::size_of::<Triangle>() + self.tree.heap_bytes()
    }

    /// The triangles, in the order given to [`Bvh::new`] (or after
    /// [`Bvh::in_leaf_order`], in leaf order).
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The same hierarchy with its triangles renumbered in the order its leaves
    /// hold them, and for each new index the old one. A caller that renumbers its
    /// own per-triangle data alike then reads that data in memory order while it
    /// visits the leaves ([`Bvh::visit_inside`]), not scattered over it.
    pub fn in_leaf_order(self) -> (Self, Vec<u32>) {
        let (tree, old) = self.tree.in_leaf_order();
        let triangles = old.iter().map(|&i| self.triangles[i as usize]).collect();
        (Self { triangles, tree }, old)
    }

    /// The nearest triangle along the ray `origin + t dir` with `0 <= t < t_max`
    /// (ties: whichever the traversal meets first).
    pub fn nearest(&self, origin: DVec3, dir: DVec3, t_max: f64) -> Option<Hit> {
        self.tree
            .nearest(|i| self.triangles[i as usize], origin, dir, t_max)
    }

    /// [`BvhTree::visit_inside`] of its hierarchy.
    pub fn visit_inside(
        &self,
        planes: &[(DVec3, f64)],
        inner: &[(DVec3, f64)],
        f: impl FnMut(u32, bool),
    ) {
        self.tree.visit_inside(planes, inner, f);
    }
}

impl BvhTree {
    /// Builds the hierarchy over `triangles` as [`Bvh::new`] does (the same
    /// nodes), keeping only the nodes and the order.
    pub fn new(triangles: &[Triangle]) -> Self {
        Self::from_bounds(triangles.iter().map(Triangle::bounds).collect())
    }

    /// [`BvhTree::new`] over the `count` triangles `triangle(0..count)`, without a
    /// list of them.
    pub fn over(count: u32, triangle: impl Fn(u32) -> Triangle) -> Self {
        Self::from_bounds((0..count).map(|i| triangle(i).bounds()).collect())
    }

    /// The hierarchy over the indexed triangles of `indices` (three a triangle)
    /// at `positions`, in leaf order: the tree with its triangles renumbered
    /// ([`BvhTree::in_leaf_order`]) and the triangles' corners in that order.
    pub fn over_indexed(indices: &[u32], positions: &[DVec3]) -> (Self, Vec<[u32; 3]>) {
        let triangles: Vec<[u32; 3]> = indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        let tree = Self::over(triangles.len() as u32, |t| {
            let t = triangles[t as usize];
            Triangle::new(
                positions[t[0] as usize],
                positions[t[1] as usize],
                positions[t[2] as usize],
            )
        });
        let (tree, old) = tree.in_leaf_order();
        let in_order = old.iter().map(|&t| triangles[t as usize]).collect();
        (tree, in_order)
    }

    fn from_bounds(bounds: Vec<Aabb>) -> Self {
        let cap = sah_depth_cap(bounds.len());
        Self::build(bounds, cap)
    }

    /// The binned SAH build down to `depth_cap` levels, median splits below.
    fn build(bounds: Vec<Aabb>, depth_cap: usize) -> Self {
        let centres: Vec<DVec3> = bounds.iter().map(|b| (b.lo + b.hi) * 0.5).collect();
        let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
        let mut nodes = vec![Node {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        }];
        // (node, start, end, depth) ranges of `order` still to place.
        let mut pending = vec![(0usize, 0usize, order.len(), 0usize)];
        while let Some((node, start, end, depth)) = pending.pop() {
            let mut node_bounds = Aabb::EMPTY;
            let mut centre_bounds = Aabb::EMPTY;
            for &i in &order[start..end] {
                node_bounds.grow(&bounds[i as usize]);
                centre_bounds.grow_point(centres[i as usize]);
            }
            nodes[node].bounds = pad(node_bounds);
            let count = end - start;
            if depth >= depth_cap {
                // Deep below a chain of lopsided splits: halve at the median
                // centre along the widest axis, so that every leaf is at most
                // log2(n / MAX_LEAF) + 1 levels further down.
                if count <= MAX_LEAF {
                    nodes[node].first = start as u32;
                    nodes[node].count = count as u32;
                    continue;
                }
                let extent = centre_bounds.hi - centre_bounds.lo;
                let axis = if extent.x >= extent.y && extent.x >= extent.z {
                    0
                } else if extent.y >= extent.z {
                    1
                } else {
                    2
                };
                let mid = count / 2;
                order[start..end].select_nth_unstable_by(mid, |&a, &b| {
                    centres[a as usize][axis].total_cmp(&centres[b as usize][axis])
                });
                let left = nodes.len();
                nodes[node].first = left as u32;
                nodes.extend([nodes[node]; 2]);
                pending.push((left, start, start + mid, depth + 1));
                pending.push((left + 1, start + mid, end, depth + 1));
                continue;
            }
            let split = (count > LEAF_SIZE)
                .then(|| {
                    best_split(
                        &order[start..end],
                        &bounds,
                        &centres,
                        &node_bounds,
                        &centre_bounds,
                    )
                })
                .flatten();
            let mid = match split {
                // Large nodes are split even where the SAH prefers a leaf, so that
                // traversal stays bounded.
                Some(s) if s.cost < count as f64 || count > MAX_LEAF => {
                    start
                        + partition(&mut order[start..end], |i| {
                            bin_of(centres[i as usize][s.axis], &centre_bounds, s.axis) < s.bin
                        })
                }
                // All centres coincide: halve the list.
                None if count > MAX_LEAF => start + count / 2,
                _ => {
                    nodes[node].first = start as u32;
                    nodes[node].count = count as u32;
                    continue;
                }
            };
            let left = nodes.len();
            nodes[node].first = left as u32;
            nodes.extend([nodes[node]; 2]);
            pending.push((left, start, mid, depth + 1));
            pending.push((left + 1, mid, end, depth + 1));
        }
        let len = order.len();
        let root = &nodes[0].bounds;
        let origin = if len == 0 {
            DVec3::ZERO
        } else {
            (root.lo + root.hi) * 0.5
        };
        let nodes = nodes.iter().map(|n| PackedNode::new(n, origin)).collect();
        Self {
            nodes,
            origin,
            order,
            len,
        }
    }

    /// The bytes it holds on the heap: its nodes and order (capacity, counted).
    pub fn heap_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<PackedNode>()
            + self.order.capacity() * std::mem::size_of::<u32>()
    }

    /// Its shape and the work its build did ([`BvhStats`]).
    pub fn stats(&self) -> BvhStats {
        let mut stats = BvhStats::default();
        if self.is_empty() {
            return stats;
        }
        // (node, depth); a leaf's triangles each count once per node above it
        // and once for the leaf.
        let mut stack = vec![(0u32, 0usize)];
        while let Some((n, depth)) = stack.pop() {
            let node = &self.nodes[n as usize];
            stats.nodes += 1;
            if node.count > 0 {
                stats.leaves += 1;
                stats.largest_leaf = stats.largest_leaf.max(node.count as usize);
                stats.depth = stats.depth.max(depth);
                stats.build_work += u64::from(node.count) * (depth as u64 + 1);
            } else {
                stack.push((node.first, depth + 1));
                stack.push((node.first + 1, depth + 1));
            }
        }
        stats
    }

    /// The triangles in the hierarchy.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds no triangle.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The same hierarchy with its triangles renumbered in the order its leaves
    /// hold them, and for each new index the old one (see [`Bvh::in_leaf_order`]);
    /// its order, then the identity, is no longer stored.
    pub fn in_leaf_order(self) -> (Self, Vec<u32>) {
        let old = if self.order.is_empty() {
            (0..self.len as u32).collect()
        } else {
            self.order
        };
        let renumbered = Self {
            nodes: self.nodes,
            origin: self.origin,
            order: Vec::new(),
            len: self.len,
        };
        (renumbered, old)
    }

    /// The triangles of a leaf, `first..first + count` in leaf order.
    fn leaf(&self, node: &PackedNode) -> std::ops::Range<usize> {
        node.first as usize..(node.first + node.count) as usize
    }

    /// The nearest triangle along the ray `origin + t dir` with `0 <= t < t_max`
    /// (ties: whichever the traversal meets first), with `triangle(i)` the
    /// triangle numbered `i`.
    pub fn nearest(
        &self,
        triangle: impl Fn(u32) -> Triangle,
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
    ) -> Option<Hit> {
        if self.is_empty() {
            return None;
        }
        let inv_dir = dir.recip();
        // The boxes are relative to the tree's origin (the triangles are not).
        let from = origin - self.origin;
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        // (node, entry distance) still to visit, the nearest on top.
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        if let Some(t) = self.nodes[0].bounds().entry(from, inv_dir, t_best) {
            stack.push((0, t));
        }
        while let Some((n, t_entry)) = stack.pop() {
            if t_entry > t_best {
                continue; // passed by a nearer hit since it was pushed
            }
            let node = &self.nodes[n as usize];
            if node.count > 0 {
                for k in self.leaf(node) {
                    let i = if self.order.is_empty() {
                        k as u32
                    } else {
                        self.order[k]
                    };
                    if let Some(at) = triangle(i).ray_hit(origin, dir, t_best) {
                        t_best = at.t;
                        best = Some(Hit { triangle: i, at });
                    }
                }
                continue;
            }
            let (a, b) = (node.first, node.first + 1);
            let ta = self.nodes[a as usize].bounds().entry(from, inv_dir, t_best);
            let tb = self.nodes[b as usize].bounds().entry(from, inv_dir, t_best);
            // Push the farther child first so that the nearer one is visited next.
            match (ta, tb) {
                (Some(ta), Some(tb)) if ta <= tb => stack.extend([(b, tb), (a, ta)]),
                (Some(ta), Some(tb)) => stack.extend([(a, ta), (b, tb)]),
                (Some(ta), None) => stack.push((a, ta)),
                (None, Some(tb)) => stack.push((b, tb)),
                (None, None) => {}
            }
        }
        best
    }

    /// Calls `f(triangle, inside)` for every triangle whose leaf box is not wholly
    /// outside one of the half-spaces `n . p + d <= 0` in `planes` (a conservative
    /// cull: a triangle outside may be visited, one inside always is). `inside` is
    /// true when a box holding the triangle lies wholly inside every half-space of
    /// `inner` (pass tighter planes than `planes`, or the same): those subtrees
    /// are not tested further, and the caller may skip its own tests.
    pub fn visit_inside(
        &self,
        planes: &[(DVec3, f64)],
        inner: &[(DVec3, f64)],
        mut f: impl FnMut(u32, bool),
    ) {
        if self.is_empty() {
            return;
        }
        // The box corner farthest inside (`towards`) or outside a half-space.
        let corner = |b: &Aabb, n: DVec3, towards: bool| {
            let inward = n.cmpge(DVec3::ZERO);
            if towards {
                DVec3::select(inward, b.lo, b.hi)
            } else {
                DVec3::select(inward, b.hi, b.lo)
            }
        };
        // The planes moved to the tree's origin, `n . (origin + c) + d = n . c + d'`,
        // widened by more than the rounding of `d'` (2^-50 of its terms): loosened
        // for the cull, tightened for the inside test, so both stay conservative.
        let moved = |planes: &[(DVec3, f64)], side: f64| -> Vec<(DVec3, f64)> {
            planes
                .iter()
                .map(|&(n, d)| {
                    let slack = ((n * self.origin).abs().element_sum() + d.abs()) * 2f64.powi(-50);
                    (n, d + n.dot(self.origin) + side * slack)
                })
                .collect()
        };
        let (planes, inner) = (moved(planes, -1.0), moved(inner, 1.0));
        let mut stack = vec![(0u32, false)];
        while let Some((n, known_inside)) = stack.pop() {
            let node = &self.nodes[n as usize];
            let mut inside = known_inside;
            if !inside {
                let b = &node.bounds();
                if planes
                    .iter()
                    .any(|&(n, d)| n.dot(corner(b, n, true)) + d > 0.0)
                {
                    continue;
                }
                inside = inner
                    .iter()
                    .all(|&(n, d)| n.dot(corner(b, n, false)) + d <= 0.0);
            }
            if node.count > 0 {
                // Plain loops: this runs for every triangle in view, in every
                // frame (the dev profile does not inline iterator adapters away).
                let (first, end) = (node.first, node.first + node.count);
                if self.order.is_empty() {
                    let mut i = first;
                    while i < end {
                        f(i, inside);
                        i += 1;
                    }
                } else {
                    for &i in &self.order[first as usize..end as usize] {
                        f(i, inside);
                    }
                }
            } else {
                stack.push((node.first, inside));
                stack.push((node.first + 1, inside));
            }
        }
    }
}

/// The depth below which a build splits by the SAH, over `n` triangles:
/// `2 log2(n) + 8`, past the deepest SAH trees of ordinary meshes (30 for 65k
/// slivers, 17 for the 65k-triangle torus) and far below where a mesh graded by
/// powers of two leads it (binned splits cut off a few of its rings at a time: 1053
/// levels over 64,000 triangles graded down to 2^-1000, and a quadratic build).
/// Below it nodes are halved at the median ([`BvhTree::new`]).
fn sah_depth_cap(n: usize) -> usize {
    2 * (usize::BITS - n.leading_zeros()) as usize + 8
}

/// Grows a box by a little more than the rounding of its corners, so that the slab
/// test never rejects a ray that hits a triangle lying in one of its faces.
fn pad(b: Aabb) -> Aabb {
    let eps = (b.hi - b.lo).max(b.lo.abs()).max(b.hi.abs()) * 1e-12;
    Aabb {
        lo: b.lo - eps,
        hi: b.hi + eps,
    }
}

struct Split {
    axis: usize,
    /// Triangles whose centre falls in a bin below this go left.
    bin: usize,
    /// SAH cost in units of triangle tests.
    cost: f64,
}

fn bin_of(c: f64, centre_bounds: &Aabb, axis: usize) -> usize {
    let (lo, hi) = (centre_bounds.lo[axis], centre_bounds.hi[axis]);
    let b = ((c - lo) / (hi - lo) * BINS as f64) as usize;
    b.min(BINS - 1)
}

/// The cheapest binned SAH split of `items`, if their centres are spread at all.
fn best_split(
    items: &[u32],
    bounds: &[Aabb],
    centres: &[DVec3],
    parent: &Aabb,
    centre_bounds: &Aabb,
) -> Option<Split> {
    let parent_area = parent.half_area().max(f64::MIN_POSITIVE);
    let mut best: Option<Split> = None;
    for axis in [0, 1, 2] {
        if centre_bounds.hi[axis] <= centre_bounds.lo[axis] {
            continue;
        }
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        for &i in items {
            let b = bin_of(centres[i as usize][axis], centre_bounds, axis);
            bins[b].0.grow(&bounds[i as usize]);
            bins[b].1 += 1;
        }
        // Sweep from the right: area and count of bins k..BINS.
        let mut right = [(0.0, 0usize); BINS];
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for k in (1..BINS).rev() {
            acc.grow(&bins[k].0);
            n += bins[k].1;
            right[k] = (acc.half_area(), n);
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for k in 1..BINS {
            acc.grow(&bins[k - 1].0);
            n += bins[k - 1].1;
            let (right_area, right_n) = right[k];
            if n == 0 || right_n == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST
                + (acc.half_area() * n as f64 + right_area * right_n as f64) / parent_area;
            if best.as_ref().is_none_or(|s| cost < s.cost) {
                best = Some(Split { axis, bin: k, cost });
            }
        }
    }
    best
}

/// Moves the items for which `left` holds to the front; returns how many there are.
fn partition(items: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut m = 0;
    for k in 0..items.len() {
        if left(items[k]) {
            items.swap(k, m);
            m += 1;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift64*), uniform in [0, 1).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }

        fn vec(&mut self, scale: f64) -> DVec3 {
            DVec3::new(self.next(), self.next(), self.next()) * 2.0 * scale - scale
        }
    }

    /// The nearest hit by testing every triangle.
    fn nearest_brute_force(bvh: &Bvh, origin: DVec3, dir: DVec3, t_max: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        for (i, tri) in bvh.triangles().iter().enumerate() {
            if let Some(at) = tri.ray_hit(origin, dir, t_best) {
                t_best = at.t;
                best = Some(Hit {
                    triangle: i as u32,
                    at,
                });
            }
        }
        best
    }

    /// The hierarchy finds the same nearest hit as testing every triangle: random
    /// triangles of mixed sizes (some sharing edges, some degenerate), random rays.
    #[test]
    fn nearest_hit_equals_brute_force() {
        nearest_matches_brute_force(DVec3::ZERO, 1.0);
    }

    /// Far from the origin (2^30 units: f32 steps of 64 there) the f32 boxes,
    /// relative to the tree's origin, still cull nothing they must keep.
    #[test]
    fn nearest_hit_equals_brute_force_far_from_the_origin() {
        nearest_matches_brute_force(DVec3::new(1.0, -0.5, 0.25) * 2f64.powi(30), 1.0);
    }

    /// Every triangle inside all of a box of planes is visited, and one reported
    /// inside is, near the origin and far from it.
    #[test]
    fn visits_every_triangle_inside() {
        for (offset, scale) in [(DVec3::ZERO, 1.0), (DVec3::splat(3.0 * 2f64.powi(30)), 1.0)] {
            let mut rng = Rng(0x2545_f491_4f6c_dd1d);
            let triangles: Vec<Triangle> = (0..3000)
                .map(|_| {
                    let c = rng.vec(10.0);
                    let [a, b, d] = [rng.vec(0.3), rng.vec(0.3), rng.vec(0.3)]
                        .map(|e| offset + (c + e) * scale);
                    Triangle::new(a, b, d)
                })
                .collect();
            let bvh = Bvh::new(triangles.clone());
            let planes: Vec<(DVec3, f64)> = [DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Z]
                .iter()
                .map(|&n| (n, -n.dot(offset) - 4.0 * scale))
                .collect();
            let side = |p: DVec3| {
                planes
                    .iter()
                    .map(|&(n, d)| n.dot(p) + d)
                    .fold(f64::MIN, f64::max)
            };
            let mut visited = vec![None; triangles.len()];
            bvh.visit_inside(&planes, &planes, |t, inside| {
                visited[t as usize] = Some(inside)
            });
            let (mut inside_count, mut culled) = (0, 0);
            for (t, tri) in triangles.iter().enumerate() {
                let corners = [tri.a, tri.a + tri.e1, tri.a + tri.e2];
                let worst = corners.map(side).into_iter().fold(f64::MIN, f64::max);
                if worst < 0.0 {
                    inside_count += 1;
                    assert!(visited[t].is_some(), "triangle {t} inside is visited");
                }
                if visited[t] == Some(true) {
                    assert!(
                        worst <= 1e-9 * scale,
                        "triangle {t} reported inside: {worst}"
                    );
                }
                culled += usize::from(visited[t].is_none());
            }
            assert!(
                inside_count > 100 && culled > 100,
                "{inside_count} inside, {culled} culled"
            );
        }
    }

    /// Outward rounding to f32 gives the nearest f32 on the asked side (exact
    /// values kept; zero, tiny, negative and beyond f32's range).
    #[test]
    fn f32_rounded_outward() {
        for x in [
            0.0,
            1.0,
            0.1,
            -0.1,
            1e-50,
            -1e-50,
            3.0e38,
            1e39,
            -1e39,
            2f64.powi(40) + 1.0,
        ] {
            let (lo, hi) = (f32_outward(x, false), f32_outward(x, true));
            assert!(f64::from(lo) <= x && f64::from(hi) >= x, "{x}: {lo} {hi}");
            if f64::from(x as f32) == x {
                assert_eq!((lo, hi), (x as f32, x as f32), "{x}");
            } else if x.abs() < f64::from(f32::MAX) {
                // Neighbours: one f32 step apart (signed zeros are one point).
                let ord = |f: f32| {
                    let b = f.to_bits();
                    if b >> 31 == 1 {
                        -i64::from(b & 0x7fff_ffff)
                    } else {
                        i64::from(b)
                    }
                };
                assert_eq!(ord(hi) - ord(lo), 1, "{x}: {lo} {hi}");
            }
        }
    }

    fn nearest_matches_brute_force(offset: DVec3, scale: f64) {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut triangles = Vec::new();
        for k in 0..600 {
            let centre = rng.vec(10.0);
            let size = if k % 3 == 0 { 3.0 } else { 0.4 };
            let (a, b, c) = (
                centre + rng.vec(size),
                centre + rng.vec(size),
                centre + rng.vec(size),
            );
            let d = b + c - a;
            let [a, b, c, d] = [a, b, c, d].map(|p| offset + p * scale);
            triangles.push(Triangle::new(a, b, c));
            if k % 7 == 0 {
                // A neighbour across the edge b-c, and a degenerate sliver (near the
                // origin only: far from it the sliver's midpoint rounds off its
                // line, and Möller–Trumbore's hits with the tiny determinant are
                // noise the brute force does not reject either).
                triangles.push(Triangle::new(c, b, d));
                if offset == DVec3::ZERO {
                    triangles.push(Triangle::new(a, b, (a + b) * 0.5));
                }
            }
        }
        let bvh = Bvh::new(triangles);
        assert!(bvh.tree.nodes.len() > 100, "the hierarchy is split");
        let mut hits = 0;
        for k in 0..4000 {
            let origin = offset + rng.vec(15.0) * scale;
            // Aim half the rays at triangle corners, so many meet edges and vertices.
            let dir = if k % 2 == 0 {
                let t = &bvh.triangles()[k % bvh.triangles().len()];
                (t.a + t.e1 * 0.5 - origin).normalize()
            } else {
                rng.vec(1.0).normalize()
            };
            let t_max = if k % 5 == 0 {
                8.0 * scale
            } else {
                f64::INFINITY
            };
            let fast = bvh.nearest(origin, dir, t_max);
            let slow = nearest_brute_force(&bvh, origin, dir, t_max);
            assert_eq!(
                fast.map(|h| h.at.t),
                slow.map(|h| h.at.t),
                "ray {k}: {fast:?} vs {slow:?}"
            );
            hits += usize::from(fast.is_some());
        }
        assert!(hits > 1500, "most rays hit something ({hits} of 4000)");
    }

    /// Renumbered in leaf order, the hierarchy visits its triangles as 0, 1, 2, ...
    /// and finds the same hits, under the new numbers (`old` maps them back).
    #[test]
    fn leaf_order_renumbers_consistently() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let triangles: Vec<Triangle> = (0..500)
            .map(|_| {
                let c = rng.vec(10.0);
                Triangle::new(c + rng.vec(0.5), c + rng.vec(0.5), c + rng.vec(0.5))
            })
            .collect();
        let before = Bvh::new(triangles.clone());
        let (after, old) = before.clone().in_leaf_order();
        let mut seen = Vec::new();
        let all = [(DVec3::X, -1e9)];
        after.visit_inside(&all, &all, |t, _| seen.push(t));
        assert_eq!(seen.len(), triangles.len());
        seen.sort_unstable();
        assert!(seen.iter().enumerate().all(|(k, &t)| t as usize == k));
        for (new, &was) in old.iter().enumerate() {
            assert_eq!(after.triangles()[new], triangles[was as usize]);
        }
        for _ in 0..500 {
            let (origin, dir) = (rng.vec(15.0), rng.vec(1.0).normalize());
            let (a, b) = (
                before.nearest(origin, dir, f64::INFINITY),
                after.nearest(origin, dir, f64::INFINITY),
            );
            assert_eq!(a.map(|h| h.at.t), b.map(|h| h.at.t));
            assert_eq!(a.map(|h| h.triangle), b.map(|h| old[h.triangle as usize]));
        }
    }

    /// Triangles graded by powers of two towards the origin: `rings` rings of 32
    /// small triangles, ring `k` at radius `2^-k` (f64 positions, as node
    /// transforms give them).
    fn graded(rings: u32) -> Vec<Aabb> {
        let mut out = Vec::new();
        for k in 0..rings {
            let r = (-f64::from(k)).exp2();
            for j in 0..32 {
                let a = std::f64::consts::TAU * f64::from(j) / 32.0;
                let p = DVec3::new(a.cos(), a.sin(), 0.0) * r;
                let t = Triangle::new(p, p * 1.1, p + DVec3::new(-p.y, p.x, 0.0) * 0.1);
                out.push(t.bounds());
            }
        }
        out
    }

    /// The build's work is near-linear on a mesh graded by powers of two, counted
    /// (issue 27, item 3): binned splits cut off a few of its rings at a time, so
    /// without the depth cap the tree is as deep as the rings are many and the
    /// work quadratic (the negative control: 1000 rings, 800 levels and 250 times
    /// the triangles, 5 times the work of 500 rings); with it, at most the cap
    /// plus a balanced tree below it, and twice the rings take about twice the
    /// work.
    #[test]
    fn graded_mesh_builds_in_near_linear_work() {
        let stats = |rings: u32, cap: usize| BvhTree::build(graded(rings), cap).stats();
        let (half, full) = (stats(500, usize::MAX), stats(1000, usize::MAX));
        assert!(full.depth > 500, "{full:?}");
        assert!(full.build_work > 200 * 32_000, "{full:?}");
        assert!(full.build_work > 3 * half.build_work, "{half:?} {full:?}");
        let (half, full) = (
            stats(500, sah_depth_cap(16_000)),
            stats(1000, sah_depth_cap(32_000)),
        );
        for (s, n) in [(half, 16_000usize), (full, 32_000)] {
            let balanced = (n as f64 / MAX_LEAF as f64).log2().ceil() as usize + 1;
            assert!(s.depth <= sah_depth_cap(n) + balanced, "{s:?}");
            assert!(s.build_work <= (n * (s.depth + 1)) as u64, "{s:?}");
            assert!(s.nodes < 2 * n && s.leaves * MAX_LEAF >= n, "{s:?}");
        }
        assert!(full.build_work < 3 * half.build_work, "{half:?} {full:?}");
        // The default build is the capped one.
        assert_eq!(BvhTree::from_bounds(graded(1000)).stats(), full);
    }

    /// The counts are the tree's: a single leaf, and two triangles far apart.
    #[test]
    fn stats_count_the_tree() {
        let t = |x: f64| Triangle::new(DVec3::X * x, DVec3::X * x + DVec3::Y, DVec3::Z);
        let one = BvhTree::new(&[t(0.0)]).stats();
        assert_eq!(
            (one.nodes, one.leaves, one.depth, one.build_work),
            (1, 1, 0, 1)
        );
        let spread: Vec<Triangle> = (0..16).map(|k| t(f64::from(k) * 10.0)).collect();
        let s = BvhTree::new(&spread).stats();
        assert_eq!(s.nodes, 2 * s.leaves - 1);
        assert!(s.depth >= 2 && s.largest_leaf <= MAX_LEAF, "{s:?}");
        assert!(
            s.build_work >= 16 * 3 && s.build_work <= 16 * (s.depth as u64 + 1),
            "{s:?}"
        );
    }

    #[test]
    fn line_hit_gives_barycentrics_outside_the_triangle() {
        let t = Triangle::new(DVec3::ZERO, DVec3::X, DVec3::Y);
        let h = t.line_hit(DVec3::new(2.0, 3.0, 5.0), DVec3::NEG_Z).unwrap();
        assert_eq!((h.t, h.u, h.v), (5.0, 2.0, 3.0));
        assert!(t
            .ray_hit(DVec3::new(2.0, 3.0, 5.0), DVec3::NEG_Z, 10.0)
            .is_none());
        assert!(t.line_hit(DVec3::Z, DVec3::X).is_none(), "parallel");
        assert!(Bvh::new(Vec::new())
            .nearest(DVec3::ZERO, DVec3::X, 1.0)
            .is_none());
    }
}
