//! Animations, skins and morph targets of a glTF model, evaluated in f64 on the CPU.
//!
//! The loader keeps, next to the rest pose it bakes into [`Model`](super::Model), a
//! [`Rig`]: each node's own transform (TRS or matrix) and children, each drawn
//! primitive instance's vertices before any transform (with its morph target
//! offsets, joints and weights), the skins' joints and inverse bind matrices, and the
//! animations' samplers. [`Rig::pose`] evaluates an animation at a time and returns
//! every vertex's position (in the model frame, relative to `Model::origin`),
//! normal and tangent frame, in f64:
//!
//! 1. the animated nodes' translation, rotation and scale, and morph weights, from
//!    their samplers (STEP; LINEAR, rotations by shortest-path slerp; CUBICSPLINE,
//!    the Hermite spline of the specification, rotations normalized after); before
//!    the first key the first value, after the last the last;
//! 2. the node placements composed from the roots exactly as the loader does
//!    (double-double translations, then relative to the model frame's origin), so a
//!    model far from the file's origin keeps its precision when it moves;
//! 3. per instance: the morph targets added with their weights, then either the
//!    node's placement (a rigid instance) or the skin (per vertex the weighted sum of
//!    `joint placement * inverse bind matrix`; the node's own transform is ignored,
//!    as the specification says); normals by the inverse transpose (the cofactor
//!    matrix) of the same linear map, or face normals where the file has none;
//! 4. the tangent frame (dP/du, dP/dv) solved again from the posed positions and
//!    the instance's fixed UVs: the stroke parameterization moves with the surface
//!    and its level of detail follows the deformed geometry.

use std::sync::Arc;

use glam::{DMat3, DMat4, DQuat, DVec2, DVec3};

use super::gltf_load::{normals_or_faces, tangent_frame};
use super::placement::{unit_quat, LocalTransform, NodeTransform, Placement};
use crate::scene::mesh::{Mesh, Vertex};

/// Most joints of one skin.
pub const MAX_JOINTS: usize = 1024;
/// Most morph targets of one primitive.
pub const MAX_MORPH_TARGETS: usize = 64;
/// Most `JOINTS_n`/`WEIGHTS_n` pairs of one primitive (4 influences each).
pub const MAX_INFLUENCE_SETS: usize = 4;
/// Most animations of a file.
pub const MAX_ANIMATIONS: usize = 1024;
/// Most channels of all animations together.
pub const MAX_CHANNELS: usize = 65_536;
/// Most keyframes of all samplers together.
pub const MAX_KEYFRAMES: usize = 1 << 22;

/// How a sampler interpolates between keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Interpolation {
    Step,
    Linear,
    CubicSpline,
}

/// What a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Property {
    Translation,
    Rotation,
    Scale,
    Weights,
}

/// One sampler: strictly increasing key times and `width` values per key (three
/// groups per key for CUBICSPLINE: in-tangent, value, out-tangent).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Sampler {
    pub(super) times: Vec<f64>,
    pub(super) values: Vec<f64>,
    pub(super) width: usize,
    pub(super) interpolation: Interpolation,
}

impl Sampler {
    /// The `width` values of key `k` (the value group for CUBICSPLINE).
    fn value(&self, k: usize) -> &[f64] {
        let w = self.width;
        match self.interpolation {
            Interpolation::CubicSpline => &self.values[(3 * k + 1) * w..(3 * k + 2) * w],
            _ => &self.values[k * w..(k + 1) * w],
        }
    }

    /// The sampler's value at `time` into `out` (`width` values); `rotation` makes
    /// LINEAR a slerp and normalizes the result.
    fn sample(&self, time: f64, rotation: bool, out: &mut [f64]) {
        let n = self.times.len();
        let w = self.width;
        if n == 1 || time <= self.times[0] {
            out.copy_from_slice(self.value(0));
        } else if time >= self.times[n - 1] {
            out.copy_from_slice(self.value(n - 1));
        } else {
            // times[k] <= time < times[k + 1].
            let k = self.times.partition_point(|&x| x <= time) - 1;
            let dt = self.times[k + 1] - self.times[k];
            let s = (time - self.times[k]) / dt;
            match self.interpolation {
                Interpolation::Step => out.copy_from_slice(self.value(k)),
                Interpolation::Linear if rotation => {
                    let q = |v: &[f64]| DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
                    let r = q(self.value(k)).slerp(q(self.value(k + 1)), s);
                    out.copy_from_slice(&r.to_array());
                }
                Interpolation::Linear => {
                    let (a, b) = (self.value(k), self.value(k + 1));
                    for c in 0..w {
                        out[c] = a[c] + (b[c] - a[c]) * s;
                    }
                }
                Interpolation::CubicSpline => {
                    let v0 = self.value(k);
                    let v1 = self.value(k + 1);
                    let out_tangent = &self.values[(3 * k + 2) * w..(3 * k + 3) * w];
                    let in_tangent = &self.values[(3 * (k + 1)) * w..(3 * (k + 1) + 1) * w];
                    let (s2, s3) = (s * s, s * s * s);
                    for c in 0..w {
                        out[c] = (2.0 * s3 - 3.0 * s2 + 1.0) * v0[c]
                            + (s3 - 2.0 * s2 + s) * dt * out_tangent[c]
                            + (-2.0 * s3 + 3.0 * s2) * v1[c]
                            + (s3 - s2) * dt * in_tangent[c];
                    }
                }
            }
        }
        if rotation {
            let q = unit_quat(DQuat::from_xyzw(out[0], out[1], out[2], out[3]));
            out.copy_from_slice(&q.to_array());
        }
    }
}

/// One channel: a node's property driven by a sampler.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Channel {
    pub(super) node: usize,
    pub(super) property: Property,
    pub(super) sampler: Arc<Sampler>,
}

/// One animation of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// Its `name`, if the file gives one.
    pub name: Option<String>,
    /// The first key time of its samplers, in seconds.
    pub start: f64,
    /// The last key time of its samplers, in seconds.
    pub end: f64,
    pub(super) channels: Vec<Channel>,
}

/// A node as the rig sees it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct RigNode {
    pub(super) rest: NodeTransform,
    pub(super) children: Vec<usize>,
    /// Its mesh's morph weights at rest (the node's `weights`, else the mesh's).
    pub(super) weights: Vec<f64>,
}

/// A skin: its joint nodes and their inverse bind matrices.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Skin {
    pub(super) joints: Vec<usize>,
    pub(super) inverse_bind: Vec<DMat4>,
}

/// A morph target's offsets (absent attributes are zero).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct MorphTarget {
    pub(super) positions: Option<Vec<DVec3>>,
    pub(super) normals: Option<Vec<DVec3>>,
}

/// One drawn primitive of one node, as the loader read it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Instance {
    pub(super) node: usize,
    pub(super) skin: Option<usize>,
    /// Its first vertex in the model's mesh.
    pub(super) base: usize,
    /// The accessor's positions and normals, before any transform.
    pub(super) positions: Vec<DVec3>,
    pub(super) normals: Option<Vec<DVec3>>,
    pub(super) targets: Vec<MorphTarget>,
    /// Per vertex `influences` (joint, weight) pairs (weights normalized to sum 1).
    pub(super) joints: Vec<u32>,
    pub(super) weights: Vec<f64>,
    pub(super) influences: usize,
    /// The triangles before chart splitting (for face normals).
    pub(super) faces: Vec<[usize; 3]>,
    /// Per drawn vertex its accessor vertex (`None`: the same), the drawn UVs and
    /// triangles (after chart splitting, for the tangent frame).
    pub(super) source: Option<Vec<usize>>,
    pub(super) uvs: Vec<DVec2>,
    pub(super) triangles: Vec<[usize; 3]>,
}

/// What poses a model: see the [module documentation](self).
#[derive(Clone, PartialEq)]
pub struct Rig {
    pub(super) nodes: Vec<RigNode>,
    /// The scenes' root nodes, in the loader's order.
    pub(super) roots: Vec<usize>,
    pub(super) instances: Vec<Instance>,
    pub(super) skins: Vec<Skin>,
    pub(super) animations: Vec<Animation>,
    /// The model frame's origin in the file's world (`Model::origin`, y up).
    pub(super) anchor: DVec3,
    /// Whether poses are turned to +z up ([`Model::y_up_to_z_up`](super::Model::y_up_to_z_up)).
    pub(super) z_up: bool,
    pub(super) vertex_count: usize,
}

impl std::fmt::Debug for Rig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rig")
            .field("nodes", &self.nodes.len())
            .field("instances", &self.instances.len())
            .field("skins", &self.skins.len())
            .field("animations", &self.animations)
            .finish()
    }
}

/// Every vertex of a posed model: positions in the model frame (relative to
/// `Model::origin`), unit normals and the unnormalized tangent frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Positions, model frame.
    pub positions: Vec<DVec3>,
    /// Unit normals.
    pub normals: Vec<DVec3>,
    /// dP/du.
    pub tangent_u: Vec<DVec3>,
    /// dP/dv.
    pub tangent_v: Vec<DVec3>,
}

impl Pose {
    /// `rest` with this pose's positions (rounded to f32), normals and tangents;
    /// UVs, colours and indices unchanged.
    pub fn mesh(&self, rest: &Mesh) -> Mesh {
        let f3 = |v: DVec3| {
            let f = v.as_vec3();
            if f.is_finite() {
                f.to_array()
            } else {
                [0.0; 3]
            }
        };
        Mesh {
            vertices: rest
                .vertices
                .iter()
                .enumerate()
                .map(|(k, v)| Vertex {
                    position: f3(self.positions[k]),
                    normal: f3(self.normals[k]),
                    tangent_u: f3(self.tangent_u[k]),
                    tangent_v: f3(self.tangent_v[k]),
                    ..*v
                })
                .collect(),
            indices: rest.indices.clone(),
        }
    }

    /// The axis-aligned bounds `(min, max)` of the positions.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &p in &self.positions {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo.to_array(), hi.to_array())
    }
}

impl Rig {
    /// The file's animations, in file order.
    pub fn animations(&self) -> &[Animation] {
        &self.animations
    }

    /// The animation named `key`, or else the one at index `key`; `Err` lists
    /// what there is.
    pub fn find(&self, key: &str) -> Result<usize, String> {
        if let Some(k) = self
            .animations
            .iter()
            .position(|a| a.name.as_deref() == Some(key))
        {
            return Ok(k);
        }
        if let Ok(k) = key.trim().parse::<usize>() {
            if k < self.animations.len() {
                return Ok(k);
            }
        }
        let names: Vec<String> = self
            .animations
            .iter()
            .enumerate()
            .map(|(k, a)| match &a.name {
                Some(n) => format!("{k} ({})", crate::util::error::quote(n)),
                None => k.to_string(),
            })
            .collect();
        Err(if names.is_empty() {
            "the model has no animations".to_string()
        } else {
            format!(
                "no animation is named or numbered {}; the model has {}",
                crate::util::error::quote(key),
                names.join(", ")
            )
        })
    }

    /// Every vertex at `time` seconds of `animation` (an index into
    /// [`Self::animations`]; `None`, or an index past them: the rest pose, the
    /// nodes' own transforms and morph weights).
    pub fn pose(&self, animation: Option<usize>, time: f64) -> Pose {
        let mut local: Vec<NodeTransform> = self.nodes.iter().map(|n| n.rest).collect();
        let mut weights: Vec<Vec<f64>> = self.nodes.iter().map(|n| n.weights.clone()).collect();
        if let Some(a) = animation.and_then(|a| self.animations.get(a)) {
            let mut value = [0.0f64; 4];
            for ch in &a.channels {
                let rotation = ch.property == Property::Rotation;
                if ch.property == Property::Weights {
                    let w = &mut weights[ch.node];
                    w.resize(ch.sampler.width, 0.0);
                    ch.sampler.sample(time, false, w);
                    continue;
                }
                let v = &mut value[..ch.sampler.width];
                ch.sampler.sample(time, rotation, v);
                if let NodeTransform::Trs { t, r, s } = &mut local[ch.node] {
                    match ch.property {
                        Property::Translation => *t = DVec3::from_slice(v),
                        Property::Rotation => *r = DQuat::from_slice(v),
                        Property::Scale => *s = DVec3::from_slice(v),
                        Property::Weights => {}
                    }
                }
            }
        }
        let placed = self.placements(&local);
        let mut pose = Pose {
            positions: vec![DVec3::ZERO; self.vertex_count],
            normals: vec![DVec3::Z; self.vertex_count],
            tangent_u: vec![DVec3::ZERO; self.vertex_count],
            tangent_v: vec![DVec3::ZERO; self.vertex_count],
        };
        for inst in &self.instances {
            self.pose_instance(inst, &placed, &weights[inst.node], &mut pose);
        }
        if self.z_up {
            let r = |v: &mut DVec3| *v = DVec3::new(v.x, -v.z, v.y);
            for list in [
                &mut pose.positions,
                &mut pose.normals,
                &mut pose.tangent_u,
                &mut pose.tangent_v,
            ] {
                list.iter_mut().for_each(r);
            }
        }
        pose
    }

    /// Each node's placement in the file's world from its local transform,
    /// composed from the roots as the loader composes them.
    fn placements(&self, local: &[NodeTransform]) -> Vec<Placement> {
        let mut placed = vec![Placement::IDENTITY; self.nodes.len()];
        let mut stack: Vec<(usize, Placement)> = self
            .roots
            .iter()
            .map(|&n| (n, Placement::IDENTITY))
            .collect();
        while let Some((node, parent)) = stack.pop() {
            let l = match local[node] {
                NodeTransform::Matrix(m) => m,
                NodeTransform::Trs { t, r, s } => LocalTransform::from_trs(t, r, s),
            };
            let world = parent.then(&l);
            placed[node] = world;
            stack.extend(self.nodes[node].children.iter().map(|&c| (c, world)));
        }
        placed
    }

    fn pose_instance(
        &self,
        inst: &Instance,
        placed: &[Placement],
        weights: &[f64],
        pose: &mut Pose,
    ) {
        let count = inst.positions.len();
        let mut positions = inst.positions.clone();
        let mut normals = inst.normals.clone();
        for (target, &w) in inst.targets.iter().zip(weights) {
            if w == 0.0 {
                continue;
            }
            if let Some(d) = &target.positions {
                positions.iter_mut().zip(d).for_each(|(p, d)| *p += w * *d);
            }
            if let (Some(n), Some(d)) = (&mut normals, &target.normals) {
                n.iter_mut().zip(d).for_each(|(n, d)| *n += w * *d);
            }
        }
        // Per vertex (or for all) the linear map to the model frame.
        let (positions, normals, orientation): (Vec<DVec3>, Option<Vec<DVec3>>, f64) =
            match inst.skin {
                None => {
                    let world = placed[inst.node].relative_to(self.anchor);
                    let linear = DMat3::from_mat4(world);
                    let det = linear.determinant();
                    let normal_matrix = (det.abs() > 1e-300)
                        .then(|| linear.inverse().transpose())
                        .filter(|m| m.is_finite());
                    let p = positions
                        .iter()
                        .map(|&p| world.transform_point3(p))
                        .collect();
                    let n = match (normals, normal_matrix) {
                        (Some(n), Some(m)) => Some(n.iter().map(|&x| m * x).collect()),
                        _ => None,
                    };
                    (p, n, det.signum())
                }
                Some(s) => {
                    let skin = &self.skins[s];
                    let joint_matrices: Vec<DMat4> = skin
                        .joints
                        .iter()
                        .zip(&skin.inverse_bind)
                        .map(|(&j, ibm)| placed[j].relative_to(self.anchor) * *ibm)
                        .collect();
                    let mut p = Vec::with_capacity(count);
                    let mut n = normals.as_ref().map(|_| Vec::with_capacity(count));
                    for k in 0..count {
                        let mut m = DMat4::ZERO;
                        for i in 0..inst.influences {
                            let at = k * inst.influences + i;
                            let w = inst.weights[at];
                            if w != 0.0 {
                                m += joint_matrices[inst.joints[at] as usize] * w;
                            }
                        }
                        p.push(m.transform_point3(positions[k]));
                        if let (Some(n), Some(src)) = (&mut n, &normals) {
                            let l = DMat3::from_mat4(m);
                            // The cofactor matrix: the inverse transpose times det,
                            // defined also where the blend is singular.
                            let cofactor = DMat3::from_cols(
                                l.y_axis.cross(l.z_axis),
                                l.z_axis.cross(l.x_axis),
                                l.x_axis.cross(l.y_axis),
                            );
                            n.push(cofactor * src[k]);
                        }
                    }
                    (p, n, 1.0)
                }
            };
        let normals = normals_or_faces(normals, &positions, &inst.faces, orientation);
        let pick = |v: &[DVec3]| -> Vec<DVec3> {
            match &inst.source {
                Some(s) => s.iter().map(|&k| v[k]).collect(),
                None => v.to_vec(),
            }
        };
        let positions = pick(&positions);
        let normals = pick(&normals);
        let (tu, tv) = tangent_frame(&positions, &inst.uvs, &inst.triangles);
        let b = inst.base;
        for k in 0..positions.len() {
            pose.positions[b + k] = positions[k];
            pose.normals[b + k] = normals[k].try_normalize().unwrap_or(DVec3::Z);
            pose.tangent_u[b + k] = tu[k];
            pose.tangent_v[b + k] = tv[k];
        }
    }
}
