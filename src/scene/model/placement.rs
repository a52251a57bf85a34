//! Node transforms in f64 from the file's own numbers, composed so that a model far
//! from the origin keeps its precision.
//!
//! The gltf crate reads a node's `matrix`, `translation`, `rotation` and `scale` as
//! f32: a translation of 6.4e6 (Earth-centred coordinates) would be rounded to half
//! a unit before any vertex is placed. Here they are read from the JSON as doubles.
//! A node's placement is its linear part (rotation and scale, a product of f64
//! matrices) and its translation as a double-double (hi + lo, about 106 bits), so
//! that adding a child's offset to a parent's large one loses nothing. A model is
//! then placed relative to an anchor, the translation of its first mesh node: the
//! vertices are `linear * p + ((hi - anchor) + lo)`, small next to the anchor, and
//! the anchor (the model frame's origin in the file's world) is kept apart.

use glam::{DMat3, DMat4, DQuat, DVec3};

/// A node's own transform, from the JSON's doubles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LocalTransform {
    linear: DMat3,
    translation: DVec3,
}

impl Default for LocalTransform {
    fn default() -> Self {
        Self {
            linear: DMat3::IDENTITY,
            translation: DVec3::ZERO,
        }
    }
}

/// Each node of the JSON's `nodes` array: its transform as the JSON states it (`matrix`, or `translation`,
/// `rotation`, `scale`), in f64, indexed as the nodes. Runs after the schema is
/// validated (so the members, where present, are arrays of numbers of the right
/// length); anything else reads as NaN, which the loader refuses as a transform
/// that is not finite. A rotation is normalized (glTF requires a unit quaternion;
/// the JSON's decimal digits leave it off by rounding).
#[cfg(test)]
pub(super) fn local_transforms(nodes: &serde_json::Value) -> Vec<LocalTransform> {
    local_transforms_of(&node_transforms(nodes))
}

/// [`local_transforms`] of what [`node_transforms`] read.
pub(super) fn local_transforms_of(nodes: &[NodeTransform]) -> Vec<LocalTransform> {
    nodes
        .iter()
        .map(|t| match *t {
            NodeTransform::Matrix(m) => m,
            NodeTransform::Trs { t, r, s } => LocalTransform::from_trs(t, r, s),
        })
        .collect()
}

/// A node's transform as the JSON states it: a matrix, or the translation,
/// rotation (normalized) and scale that an animation may replace one by one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum NodeTransform {
    /// `matrix` (which no animation targets).
    Matrix(LocalTransform),
    /// `translation`, `rotation` and `scale` (their defaults where absent).
    Trs {
        /// The translation.
        t: DVec3,
        /// The unit rotation (NaN where the JSON's has length zero or is not finite).
        r: DQuat,
        /// The scale.
        s: DVec3,
    },
}

/// [`local_transforms`] before the TRS are multiplied out.
pub(super) fn node_transforms(nodes: &serde_json::Value) -> Vec<NodeTransform> {
    let Some(nodes) = nodes.as_array() else {
        return Vec::new();
    };
    let numbers = |node: &serde_json::Value, key: &str, len: usize| -> Option<Vec<f64>> {
        let array = node.get(key)?;
        let values: Vec<f64> = match array.as_array() {
            Some(a) if a.len() == len => a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect(),
            _ => vec![f64::NAN; len],
        };
        Some(values)
    };
    nodes
        .iter()
        .map(|node| {
            if let Some(m) = numbers(node, "matrix", 16) {
                return NodeTransform::Matrix(LocalTransform {
                    linear: DMat3::from_cols(
                        DVec3::new(m[0], m[1], m[2]),
                        DVec3::new(m[4], m[5], m[6]),
                        DVec3::new(m[8], m[9], m[10]),
                    ),
                    translation: DVec3::new(m[12], m[13], m[14]),
                });
            }
            let t = numbers(node, "translation", 3).map_or(DVec3::ZERO, |t| DVec3::from_slice(&t));
            let s = numbers(node, "scale", 3).map_or(DVec3::ONE, |s| DVec3::from_slice(&s));
            let r = numbers(node, "rotation", 4).map_or(DQuat::IDENTITY, |r| {
                unit_quat(DQuat::from_xyzw(r[0], r[1], r[2], r[3]))
            });
            NodeTransform::Trs { t, r, s }
        })
        .collect()
}

/// `q` normalized (glTF requires a unit quaternion; decimal digits and quantized
/// animation outputs leave it off by rounding); NaN if it has no direction.
pub(super) fn unit_quat(q: DQuat) -> DQuat {
    let len = q.length();
    if len > 0.0 && len.is_finite() {
        q / len
    } else {
        DQuat::from_xyzw(f64::NAN, f64::NAN, f64::NAN, f64::NAN)
    }
}

impl LocalTransform {
    /// The transform of a translation, rotation and scale: `T * R * S`.
    pub(super) fn from_trs(t: DVec3, r: DQuat, s: DVec3) -> Self {
        Self {
            linear: DMat3::from_quat(r) * DMat3::from_diagonal(s),
            translation: t,
        }
    }
}

/// `a + b` exactly: the rounded sum and its error.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// A double-double `x + y`.
fn dd_add(x: (f64, f64), y: (f64, f64)) -> (f64, f64) {
    let (s, e) = two_sum(x.0, y.0);
    let e = e + x.1 + y.1;
    let hi = s + e;
    (hi, e - (hi - s))
}

/// `a b` exactly: the rounded product and its error (by a fused multiply-add).
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// A node's placement in the file's world: its linear part and its translation as
/// a double-double (`hi + lo`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Placement {
    linear: DMat3,
    hi: DVec3,
    lo: DVec3,
}

impl Placement {
    /// The scene's root.
    pub(super) const IDENTITY: Self = Self {
        linear: DMat3::IDENTITY,
        hi: DVec3::ZERO,
        lo: DVec3::ZERO,
    };

    /// A child with transform `local` under this placement: `self * local`, the
    /// translation `self.t + self.linear * local.t` in double-double.
    pub(super) fn then(&self, local: &LocalTransform) -> Self {
        let mut hi = DVec3::ZERO;
        let mut lo = DVec3::ZERO;
        for i in 0..3 {
            let mut acc = (self.hi[i], self.lo[i]);
            for j in 0..3 {
                acc = dd_add(acc, two_prod(self.linear.col(j)[i], local.translation[j]));
            }
            (hi[i], lo[i]) = acc;
        }
        Self {
            linear: self.linear * local.linear,
            hi,
            lo,
        }
    }

    /// Whether every number is finite.
    pub(super) fn is_finite(&self) -> bool {
        self.linear.is_finite() && self.hi.is_finite() && self.lo.is_finite()
    }

    /// The translation, rounded to f64: the anchor a model's first mesh node gives.
    pub(super) fn translation(&self) -> DVec3 {
        self.hi
    }

    /// The transform relative to `anchor`: this placement followed by a move by
    /// `-anchor`, its translation `(hi - anchor) + lo` (exact where `hi` is near
    /// the anchor).
    pub(super) fn relative_to(&self, anchor: DVec3) -> DMat4 {
        let t = (self.hi - anchor) + self.lo;
        DMat4::from_cols(
            self.linear.x_axis.extend(0.0),
            self.linear.y_axis.extend(0.0),
            self.linear.z_axis.extend(0.0),
            t.extend(1.0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn local(json: serde_json::Value) -> LocalTransform {
        local_transforms(&serde_json::json!([json]))[0]
    }

    #[test]
    fn transforms_read_as_doubles() {
        // 6.4e6 + 0.3 is not an f32 (the nearest is 6400000.5).
        let t = local(serde_json::json!({"translation": [6400000.3, 0.0, -1e12]}));
        assert_eq!(t.translation, DVec3::new(6400000.3, 0.0, -1e12));
        let m = local(serde_json::json!({"matrix": [
            2.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 4.0, 0.0, 1e8 + 0.125, 5.0, 6.0, 1.0
        ]}));
        assert_eq!(m.linear, DMat3::from_diagonal(DVec3::new(2.0, 3.0, 4.0)));
        assert_eq!(m.translation, DVec3::new(1e8 + 0.125, 5.0, 6.0));
        let r =
            local(serde_json::json!({"rotation": [0.0, 0.0, 2.0, 0.0], "scale": [1.0, 2.0, 1.0]}));
        // Half a turn about z (normalized from length 2), then the scale.
        let p = r.linear * DVec3::new(1.0, 1.0, 1.0);
        assert!((p - DVec3::new(-1.0, -2.0, 1.0)).length() < 1e-15, "{p}");
        assert!(local(serde_json::json!({"rotation": [0.0, 0.0, 0.0, 0.0]}))
            .linear
            .is_nan());
        assert_eq!(local(serde_json::json!({})), LocalTransform::default());
    }

    #[test]
    fn large_offsets_compose_without_loss() {
        // A root at 1e12 + 1, a child at 1e-6 further: f64 alone rounds the
        // child's world translation to 1e12 + 1 (its spacing there is 1.2e-4).
        let root = local(serde_json::json!({"translation": [1e12 + 1.0, 0.0, 0.0]}));
        let child =
            local(serde_json::json!({"translation": [1e-6, 0.0, 0.0], "scale": [0.5, 0.5, 0.5]}));
        let grandchild = local(serde_json::json!({"translation": [2e-6, 0.0, 0.0]}));
        let a = Placement::IDENTITY.then(&root).then(&child);
        let b = a.then(&grandchild);
        assert_eq!(a.translation().x, 1e12 + 1.0);
        let anchor = a.translation();
        assert_eq!(a.relative_to(anchor).w_axis.x, 1e-6);
        // 1e-6 + 0.5 * 2e-6, to f64's rounding of the small numbers.
        assert!((b.relative_to(anchor).w_axis.x - 2e-6).abs() < 1e-21);
        // Negative control: plain f64 matrices lose the small offsets.
        let plain = |l: &LocalTransform| {
            DMat4::from_translation(l.translation) * DMat4::from_mat3(l.linear)
        };
        let product = plain(&root) * plain(&child) * plain(&grandchild);
        assert_eq!(product.w_axis.x - anchor.x, 0.0);
    }
}
