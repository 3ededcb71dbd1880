//! A TF2 buffer without DDS: [`TfBuffer`] stores the transforms of `/tf` and `/tf_static`
//! (`tf2_msgs/TFMessage`) with their stamps and answers "where is frame `source` in frame
//! `target` at time `t`" ([`TfBuffer::lookup`]), as tf2's `BufferCore` does.
//!
//! How a lookup works:
//! 1. both frames are walked up to the root of their tree; the first common ancestor joins
//!    them (edges above it are not needed, so they need not be known at `t`);
//! 2. each edge `parent ← child` gives its transform at `t`: a static edge (`/tf_static`) at
//!    any time; a dynamic one interpolated between the two samples around `t` (translation
//!    linearly, rotation by slerp) — no extrapolation: a `t` up to `tolerance` after the
//!    newest sample (or before the oldest) takes that sample, further is
//!    [`TfError::TooOld`] (the publisher stalled or lags) or [`TfError::BeforeHistory`];
//! 3. the edges compose into `T_target_source`, which maps points in `source` to `target`.
//!
//! [`TfBuffer::frame_velocity`] adds what a moving frame contributes to the velocity of a
//! point fixed in it (central difference of two lookups), so that a velocity measured in a
//! moving frame can be expressed in a fixed one. Samples older than [`CACHE_TIME`] before an
//! edge's newest are dropped, as tf2's 10 s cache. Frame ids lose a leading `/` (ROS 1
//! style). Nothing here panics on input: a NaN or zero-length rotation is refused on insert.

use std::collections::{HashMap, VecDeque};

use crate::ros::msgs::geometry_msgs::{Transform, TransformStamped};
use crate::ros::secs_from_time;

/// How long an edge keeps its samples behind its newest one, s (tf2's default cache).
pub const CACHE_TIME: f64 = 10.0;

/// The time span of [`TfBuffer::frame_velocity`]'s central difference, s.
pub const VELOCITY_WINDOW: f64 = 0.1;

/// Longest parent chain walked before a loop is assumed.
const MAX_DEPTH: usize = 100;

/// A rigid transform: rotation `q` (unit quaternion `[x, y, z, w]`), then translation `t` (m).
/// As a frame's pose in its parent, it maps child coordinates to parent coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isometry {
    /// Translation, m.
    pub t: [f64; 3],
    /// Rotation as a unit quaternion `[x, y, z, w]`.
    pub q: [f64; 4],
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn qdot(a: [f64; 4], b: [f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Spherical interpolation from `a` to `b` at `s ∈ [0, 1]` (shortest arc).
fn slerp(a: [f64; 4], b: [f64; 4], s: f64) -> [f64; 4] {
    let mut d = qdot(a, b);
    let b = if d < 0.0 {
        d = -d;
        [-b[0], -b[1], -b[2], -b[3]]
    } else {
        b
    };
    let (wa, wb) = if d > 0.9995 {
        (1.0 - s, s)
    } else {
        let theta = d.min(1.0).acos();
        let sin = theta.sin();
        (((1.0 - s) * theta).sin() / sin, (s * theta).sin() / sin)
    };
    let q = [
        wa * a[0] + wb * b[0],
        wa * a[1] + wb * b[1],
        wa * a[2] + wb * b[2],
        wa * a[3] + wb * b[3],
    ];
    let n = qdot(q, q).sqrt();
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

impl Isometry {
    /// The identity.
    pub const IDENTITY: Isometry = Isometry {
        t: [0.0; 3],
        q: [0.0, 0.0, 0.0, 1.0],
    };

    /// A planar transform: translation `(x, y)` (m) and a rotation by `yaw` (rad) about z.
    pub fn planar(x: f64, y: f64, yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Isometry {
            t: [x, y, 0.0],
            q: [0.0, 0.0, s, c],
        }
    }

    /// From a `geometry_msgs/Transform`; `None` when a value is not finite or the rotation
    /// has (almost) no length. The rotation is normalised.
    pub fn from_msg(m: &Transform) -> Option<Self> {
        let t = [m.translation.x, m.translation.y, m.translation.z];
        let q = [m.rotation.x, m.rotation.y, m.rotation.z, m.rotation.w];
        let n = qdot(q, q).sqrt();
        let finite = t.iter().chain(q.iter()).all(|v| v.is_finite());
        (finite && n > 1e-9).then(|| Isometry {
            t,
            q: [q[0] / n, q[1] / n, q[2] / n, q[3] / n],
        })
    }

    /// `v` rotated by this transform's rotation (no translation).
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        // v' = v + 2w (u × v) + 2 u × (u × v), u the vector part of q.
        let u = [self.q[0], self.q[1], self.q[2]];
        let uv = cross(u, v);
        let uuv = cross(u, uv);
        add(v, add(scale(uv, 2.0 * self.q[3]), scale(uuv, 2.0)))
    }

    /// The point `p` mapped by this transform.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        add(self.rotate(p), self.t)
    }

    /// `self ∘ other`: first `other`, then `self`.
    pub fn then_from(&self, other: &Isometry) -> Isometry {
        Isometry {
            t: self.apply(other.t),
            q: qmul(self.q, other.q),
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Isometry {
        let q = [-self.q[0], -self.q[1], -self.q[2], self.q[3]];
        let inv = Isometry { t: [0.0; 3], q };
        Isometry {
            t: scale(inv.rotate(self.t), -1.0),
            q,
        }
    }

    /// The rotation's angle about z, rad (exact for planar rotations).
    pub fn yaw(&self) -> f64 {
        let [x, y, z, w] = self.q;
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
    }

    fn lerp(a: &Isometry, b: &Isometry, s: f64) -> Isometry {
        Isometry {
            t: add(scale(a.t, 1.0 - s), scale(b.t, s)),
            q: slerp(a.q, b.q, s),
        }
    }
}

/// Why a transform cannot be stored or looked up; each names the frames.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TfError {
    /// No transform has ever been received for this frame (as a child), and it is not the
    /// other frame's ancestor.
    #[error("frame `{frame}` does not exist (no transform received)")]
    UnknownFrame {
        /// The frame.
        frame: String,
    },
    /// Both frames exist but in different trees.
    #[error("frames `{target}` and `{from}` are not connected")]
    NotConnected {
        /// The target frame.
        target: String,
        /// The source frame.
        from: String,
    },
    /// The newest transform of an edge is older than the lookup time by more than the
    /// tolerance: its publisher stalled or lags.
    #[error("transform `{parent}` ← `{child}` is too old: newest at {newest:.3} s, {behind:.3} s before the lookup time {at:.3} s (tolerance {tolerance:.3} s)")]
    TooOld {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// The lookup time, s.
        at: f64,
        /// The edge's newest stamp, s.
        newest: f64,
        /// `at − newest`, s.
        behind: f64,
        /// The tolerance it exceeded, s.
        tolerance: f64,
    },
    /// The lookup time is before the oldest sample kept for an edge.
    #[error("transform `{parent}` ← `{child}` at {at:.3} s is before the buffer's oldest, {oldest:.3} s")]
    BeforeHistory {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// The lookup time, s.
        at: f64,
        /// The edge's oldest stamp, s.
        oldest: f64,
    },
    /// A parent chain longer than 100 frames: a loop in the tree.
    #[error("the parents of frame `{frame}` form a loop")]
    Loop {
        /// Where the walk started.
        frame: String,
    },
    /// A transform with a non-finite value, a zero rotation, a non-finite stamp or an empty or
    /// self-referencing frame id; not stored.
    #[error("invalid transform `{parent}` ← `{child}`: {reason}")]
    Invalid {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// What is wrong.
        reason: &'static str,
    },
}

/// One edge's samples.
#[derive(Clone, Debug)]
struct Edge {
    parent: String,
    is_static: bool,
    /// `(stamp s, pose of the child in the parent)`, by stamp.
    samples: VecDeque<(f64, Isometry)>,
}

impl Edge {
    fn at(&self, child: &str, at: f64, tolerance: f64) -> Result<Isometry, TfError> {
        let (Some(&(oldest, first)), Some(&(newest, last))) =
            (self.samples.front(), self.samples.back())
        else {
            return Err(TfError::UnknownFrame {
                frame: child.to_string(),
            });
        };
        if self.is_static {
            return Ok(last);
        }
        if at >= newest {
            return if at - newest <= tolerance {
                Ok(last)
            } else {
                Err(TfError::TooOld {
                    parent: self.parent.clone(),
                    child: child.to_string(),
                    at,
                    newest,
                    behind: at - newest,
                    tolerance,
                })
            };
        }
        if at <= oldest {
            return if oldest - at <= tolerance {
                Ok(first)
            } else {
                Err(TfError::BeforeHistory {
                    parent: self.parent.clone(),
                    child: child.to_string(),
                    at,
                    oldest,
                })
            };
        }
        // oldest < at < newest: there is a sample after `at`, and one before it.
        let i = self.samples.partition_point(|(s, _)| *s <= at);
        match (self.samples.get(i - 1), self.samples.get(i)) {
            (Some(&(s0, a)), Some(&(s1, b))) => Ok(Isometry::lerp(&a, &b, (at - s0) / (s1 - s0))),
            _ => Ok(last),
        }
    }
}

/// Which frames a lookup's chain passes through: `(child, edge)` from each end up to the
/// common ancestor.
type Chain<'a> = (Vec<(&'a str, &'a Edge)>, Vec<(&'a str, &'a Edge)>);

/// The TF buffer (module docs). Cheap to clone for tests; one per node.
#[derive(Clone, Debug, Default)]
pub struct TfBuffer {
    /// Edge of each child frame (a frame has at most one parent).
    edges: HashMap<String, Edge>,
}

fn frame_id(name: &str) -> &str {
    name.strip_prefix('/').unwrap_or(name)
}

impl TfBuffer {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores `parent ← child` at `stamp` (s): the pose of `child` in `parent`. A static
    /// transform (`/tf_static`) replaces the edge's samples and holds at any time; a dynamic
    /// one is added in stamp order (a repeated stamp replaces its sample) and samples more
    /// than [`CACHE_TIME`] older than the newest are dropped. A new parent replaces the
    /// edge (tf2 re-parents too).
    pub fn insert(
        &mut self,
        parent: &str,
        child: &str,
        stamp: f64,
        pose: Isometry,
        is_static: bool,
    ) -> Result<(), TfError> {
        let (parent, child) = (frame_id(parent), frame_id(child));
        let invalid = |reason| TfError::Invalid {
            parent: parent.to_string(),
            child: child.to_string(),
            reason,
        };
        if parent.is_empty() || child.is_empty() {
            return Err(invalid("empty frame id"));
        }
        if parent == child {
            return Err(invalid("a frame cannot be its own parent"));
        }
        if !stamp.is_finite() {
            return Err(invalid("non-finite stamp"));
        }
        let pose = Isometry::from_msg(&to_msg(&pose))
            .ok_or(invalid("non-finite value or zero rotation"))?;
        let edge = self.edges.entry(child.to_string()).or_insert_with(|| Edge {
            parent: parent.to_string(),
            is_static,
            samples: VecDeque::new(),
        });
        if edge.parent != parent || edge.is_static != is_static || is_static {
            edge.parent = parent.to_string();
            edge.is_static = is_static;
            edge.samples.clear();
        }
        let i = edge.samples.partition_point(|(s, _)| *s < stamp);
        match edge.samples.get_mut(i) {
            Some(sample) if sample.0 == stamp => *sample = (stamp, pose),
            _ => edge.samples.insert(i, (stamp, pose)),
        }
        if let Some(&(newest, _)) = edge.samples.back() {
            while edge
                .samples
                .front()
                .is_some_and(|(s, _)| *s < newest - CACHE_TIME)
            {
                edge.samples.pop_front();
            }
        }
        Ok(())
    }

    /// Stores every transform of a `TFMessage` (`/tf` or, with `is_static`, `/tf_static`);
    /// returns the errors of those refused (the others are stored).
    pub fn insert_msgs(
        &mut self,
        transforms: &[TransformStamped],
        is_static: bool,
    ) -> Vec<TfError> {
        transforms
            .iter()
            .filter_map(|t| {
                let pose = Isometry::from_msg(&t.transform).ok_or_else(|| TfError::Invalid {
                    parent: t.header.frame_id.clone(),
                    child: t.child_frame_id.clone(),
                    reason: "non-finite value or zero rotation",
                });
                pose.and_then(|p| {
                    self.insert(
                        &t.header.frame_id,
                        &t.child_frame_id,
                        secs_from_time(t.header.stamp),
                        p,
                        is_static,
                    )
                })
                .err()
            })
            .collect()
    }

    /// Whether any transform names `frame` as its child or parent.
    pub fn has_frame(&self, frame: &str) -> bool {
        let frame = frame_id(frame);
        self.edges.contains_key(frame) || self.edges.values().any(|e| e.parent == frame)
    }

    /// `frame` and its ancestors, each with the edge to its parent.
    fn ancestors<'a>(&'a self, frame: &'a str) -> Result<Vec<(&'a str, &'a Edge)>, TfError> {
        let mut out = Vec::new();
        let mut current = frame;
        while let Some((child, edge)) = self.edges.get_key_value(current) {
            if out.len() >= MAX_DEPTH {
                return Err(TfError::Loop {
                    frame: frame.to_string(),
                });
            }
            out.push((child.as_str(), edge));
            current = edge.parent.as_str();
        }
        Ok(out)
    }

    /// The edges from `source` and from `target` up to their common ancestor.
    fn chain<'a>(&'a self, target: &'a str, source: &'a str) -> Result<Chain<'a>, TfError> {
        for f in [target, source] {
            if !self.has_frame(f) {
                return Err(TfError::UnknownFrame {
                    frame: f.to_string(),
                });
            }
        }
        let up_s = self.ancestors(source)?;
        let up_t = self.ancestors(target)?;
        // Frames on each path, the root (a parent without an edge) included.
        let path = |start: &'a str, up: &[(&'a str, &'a Edge)]| -> Vec<&'a str> {
            let mut p = vec![start];
            p.extend(up.iter().map(|(_, e)| e.parent.as_str()));
            p
        };
        let (path_s, path_t) = (path(source, &up_s), path(target, &up_t));
        let Some((i, j)) = path_s
            .iter()
            .enumerate()
            .find_map(|(i, f)| path_t.iter().position(|g| g == f).map(|j| (i, j)))
        else {
            return Err(TfError::NotConnected {
                target: target.to_string(),
                from: source.to_string(),
            });
        };
        Ok((up_s[..i].to_vec(), up_t[..j].to_vec()))
    }

    /// `T_target_source` at `at` (s): maps a point in `source` to `target` (module docs for
    /// interpolation and `tolerance`, s). Equal frames give the identity.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        at: f64,
        tolerance: f64,
    ) -> Result<Isometry, TfError> {
        let (target, source) = (frame_id(target), frame_id(source));
        if target == source {
            return Ok(Isometry::IDENTITY);
        }
        let (from_source, from_target) = self.chain(target, source)?;
        // T_common_x = E_1 ∘ E_2 ∘ … (the edge nearest the common ancestor first).
        let up = |edges: &[(&str, &Edge)]| -> Result<Isometry, TfError> {
            edges
                .iter()
                .try_fold(Isometry::IDENTITY, |acc, (child, edge)| {
                    Ok(edge.at(child, at, tolerance)?.then_from(&acc))
                })
        };
        let common_source = up(&from_source)?;
        let common_target = up(&from_target)?;
        Ok(common_target.inverse().then_from(&common_source))
    }

    /// The velocity in `target` (m/s) of a point fixed at `point` in `source` at time `at`:
    /// what the frames' relative motion adds to a velocity measured in `source`. A central
    /// difference over [`VELOCITY_WINDOW`] of two lookups, the window clamped to the times
    /// all dynamic edges of the chain cover (after their newest sample the frame counts as
    /// moving as over its last window); zero for a static chain or a single sample.
    pub fn frame_velocity(
        &self,
        target: &str,
        source: &str,
        at: f64,
        tolerance: f64,
        point: [f64; 3],
    ) -> Result<[f64; 3], TfError> {
        let (target, source) = (frame_id(target), frame_id(source));
        if target == source {
            return Ok([0.0; 3]);
        }
        let (a, b) = self.chain(target, source)?;
        let dynamic = a.iter().chain(b.iter()).filter(|(_, e)| !e.is_static);
        let (mut oldest, mut newest) = (f64::NEG_INFINITY, f64::INFINITY);
        for (_, e) in dynamic {
            if let (Some(f), Some(l)) = (e.samples.front(), e.samples.back()) {
                oldest = oldest.max(f.0);
                newest = newest.min(l.0);
            }
        }
        if !(oldest.is_finite() && newest.is_finite()) || newest - oldest < 1e-9 {
            return Ok([0.0; 3]);
        }
        let half = 0.5 * VELOCITY_WINDOW.min(newest - oldest);
        let mid = at.clamp(oldest + half, newest - half);
        let (t0, t1) = (mid - half, mid + half);
        let p0 = self.lookup(target, source, t0, tolerance)?.apply(point);
        let p1 = self.lookup(target, source, t1, tolerance)?.apply(point);
        Ok(scale(add(p1, scale(p0, -1.0)), 1.0 / (t1 - t0)))
    }
}

fn to_msg(p: &Isometry) -> Transform {
    use crate::ros::msgs::geometry_msgs::{Quaternion, Vector3};
    Transform {
        translation: Vector3::new(p.t[0], p.t[1], p.t[2]),
        rotation: Quaternion {
            x: p.q[0],
            y: p.q[1],
            z: p.q[2],
            w: p.q[3],
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn close(a: [f64; 3], b: [f64; 3], eps: f64) -> bool {
        a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() < eps)
    }

    #[test]
    fn isometries_compose_invert_and_rotate_as_rigid_motions() {
        let a = Isometry::planar(1.0, 2.0, FRAC_PI_2);
        assert!(close(a.apply([1.0, 0.0, 0.0]), [1.0, 3.0, 0.0], 1e-12));
        assert!(close(
            a.inverse().apply(a.apply([0.3, -0.7, 0.2])),
            [0.3, -0.7, 0.2],
            1e-12
        ));
        let b = Isometry::planar(-1.0, 0.5, -0.3);
        let p = [0.2, 0.4, 0.0];
        assert!(close(a.then_from(&b).apply(p), a.apply(b.apply(p)), 1e-12));
        assert!((a.then_from(&b).yaw() - (FRAC_PI_2 - 0.3)).abs() < 1e-12);
        assert!(Isometry::from_msg(&to_msg(&Isometry {
            t: [0.0; 3],
            q: [0.0; 4]
        }))
        .is_none());
    }

    /// `map → odom` static at (10, 0) turned by 90°; `odom → base_link` moving along x at
    /// 1 m/s (samples every 0.1 s); `base_link → camera` static 0.5 m ahead.
    fn robot() -> TfBuffer {
        let mut tf = TfBuffer::new();
        tf.insert(
            "map",
            "odom",
            0.0,
            Isometry::planar(10.0, 0.0, FRAC_PI_2),
            true,
        )
        .unwrap();
        for k in 0..=20 {
            let t = 0.1 * k as f64;
            tf.insert("odom", "base_link", t, Isometry::planar(t, 0.0, 0.0), false)
                .unwrap();
        }
        tf.insert(
            "/base_link",
            "camera",
            0.0,
            Isometry::planar(0.5, 0.0, 0.0),
            true,
        )
        .unwrap();
        tf
    }

    #[test]
    fn lookups_chain_interpolate_and_know_the_answer() {
        let tf = robot();
        // A point 1 m ahead of the camera at t = 1.05: base at x = 1.05 (interpolated).
        let t = tf.lookup("odom", "camera", 1.05, 0.1).unwrap();
        assert!(close(t.apply([1.0, 0.0, 0.0]), [2.55, 0.0, 0.0], 1e-12));
        // In map: odom's x axis is map's y, offset (10, 0).
        let t = tf.lookup("map", "camera", 1.05, 0.1).unwrap();
        assert!(close(t.apply([1.0, 0.0, 0.0]), [10.0, 2.55, 0.0], 1e-12));
        // And back: a goal at map (10, 3) is odom (3, 0); from base_link at 2.0: 1 m ahead.
        let t = tf.lookup("base_link", "map", 2.0, 0.1).unwrap();
        assert!(close(t.apply([10.0, 3.0, 0.0]), [1.0, 0.0, 0.0], 1e-12));
        // Static-only chains hold at any time; the same frame is the identity.
        assert!(tf.lookup("odom", "map", -50.0, 0.0).is_ok());
        assert_eq!(
            tf.lookup("camera", "/camera", 7.0, 0.0),
            Ok(Isometry::IDENTITY)
        );
    }

    #[test]
    fn missing_old_and_unconnected_transforms_name_the_frames() {
        let mut tf = robot();
        // Within the tolerance after the newest (2.0): the newest; beyond: too old.
        let t = tf.lookup("odom", "base_link", 2.05, 0.1).unwrap();
        assert!(close(t.t, [2.0, 0.0, 0.0], 1e-12));
        let e = tf.lookup("odom", "camera", 2.5, 0.1).unwrap_err();
        assert!(
            matches!(&e, TfError::TooOld { parent, child, .. } if parent == "odom" && child == "base_link"),
            "{e}"
        );
        assert!(
            e.to_string().contains("`odom` ← `base_link` is too old"),
            "{e}"
        );
        assert!(matches!(
            tf.lookup("odom", "base_link", -1.0, 0.1),
            Err(TfError::BeforeHistory { .. })
        ));
        assert_eq!(
            tf.lookup("odom", "laser", 1.0, 0.1),
            Err(TfError::UnknownFrame {
                frame: "laser".into()
            })
        );
        tf.insert("world", "elsewhere", 0.0, Isometry::IDENTITY, true)
            .unwrap();
        assert!(matches!(
            tf.lookup("odom", "elsewhere", 1.0, 0.1),
            Err(TfError::NotConnected { .. })
        ));
        // A loop: map's parent is camera, whose chain leads back to map.
        tf.insert("camera", "map", 0.0, Isometry::IDENTITY, true)
            .unwrap();
        assert!(matches!(
            tf.lookup("odom", "laser_x", 1.0, 0.1),
            Err(TfError::UnknownFrame { .. })
        ));
        assert!(matches!(
            tf.lookup("elsewhere", "odom", 1.0, 0.1),
            Err(TfError::Loop { .. })
        ));
    }

    #[test]
    fn bad_transforms_are_refused_and_old_samples_pruned() {
        let mut tf = TfBuffer::new();
        let nan = Isometry {
            t: [f64::NAN, 0.0, 0.0],
            q: [0.0, 0.0, 0.0, 1.0],
        };
        assert!(tf.insert("odom", "base_link", 0.0, nan, false).is_err());
        assert!(tf
            .insert("odom", "odom", 0.0, Isometry::IDENTITY, false)
            .is_err());
        assert!(tf
            .insert("odom", "", 0.0, Isometry::IDENTITY, false)
            .is_err());
        assert!(tf
            .insert("odom", "b", f64::NAN, Isometry::IDENTITY, false)
            .is_err());
        for k in 0..200 {
            let t = 0.1 * k as f64;
            tf.insert("odom", "b", t, Isometry::planar(t, 0.0, 0.0), false)
                .unwrap();
        }
        // Kept: the last 10 s only.
        assert!(tf.lookup("odom", "b", 10.0, 0.0).is_ok());
        assert!(matches!(
            tf.lookup("odom", "b", 9.0, 0.0),
            Err(TfError::BeforeHistory { .. })
        ));
        // Out of order and repeated stamps land in place.
        tf.insert("odom", "b", 15.05, Isometry::planar(100.0, 0.0, 0.0), false)
            .unwrap();
        let t = tf.lookup("odom", "b", 15.05, 0.0).unwrap();
        assert!(close(t.t, [100.0, 0.0, 0.0], 1e-12));
    }

    #[test]
    fn frame_velocity_of_translating_and_rotating_frames() {
        // A frame moving at 1 m/s along x: a point fixed in it moves at (1, 0) in odom.
        let tf = robot();
        let v = tf
            .frame_velocity("odom", "camera", 1.0, 0.1, [2.0, 1.0, 0.0])
            .unwrap();
        assert!(close(v, [1.0, 0.0, 0.0], 1e-9), "{v:?}");
        // After the newest sample (within the tolerance) the last window's motion.
        let v = tf
            .frame_velocity("odom", "camera", 2.05, 0.1, [0.0; 3])
            .unwrap();
        assert!(close(v, [1.0, 0.0, 0.0], 1e-9), "{v:?}");
        // Static chain: no motion.
        let v = tf
            .frame_velocity("map", "odom", 1.0, 0.1, [1.0, 1.0, 0.0])
            .unwrap();
        assert!(close(v, [0.0; 3], 1e-12));
        // A frame turning at ω = 0.5 rad/s about the origin: a point at (2, 0) in it moves
        // at ω × r = (0, 1) at t = 0, (−1, 0)·… in general ω ẑ × R(ωt) r.
        let mut spin = TfBuffer::new();
        for k in 0..=40 {
            let t = 0.05 * k as f64;
            spin.insert(
                "odom",
                "turntable",
                t,
                Isometry::planar(0.0, 0.0, 0.5 * t),
                false,
            )
            .unwrap();
        }
        let at = 1.0;
        let v = spin
            .frame_velocity("odom", "turntable", at, 0.1, [2.0, 0.0, 0.0])
            .unwrap();
        let (s, c) = (0.5 * at).sin_cos();
        let want = [-0.5 * 2.0 * s, 0.5 * 2.0 * c, 0.0];
        assert!(close(v, want, 1e-3), "{v:?} vs {want:?}");
    }
}
