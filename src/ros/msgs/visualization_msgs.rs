//! `visualization_msgs`: [`Marker`] and [`MarkerArray`] for RViz, with Jazzy's texture
//! and mesh fields ([`UVCoordinate`], [`MeshFile`]).

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Duration;
use super::geometry_msgs::{Point, Pose, Vector3};
use super::ros_message;
use super::sensor_msgs::CompressedImage;
use super::std_msgs::{ColorRGBA, Header};

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// Horizontal texture coordinate.
    pub u: f32,
    /// Vertical texture coordinate.
    pub v: f32,
}
ros_message!(UVCoordinate, "visualization_msgs", "UVCoordinate");

/// `visualization_msgs/msg/MeshFile`: a mesh sent inline.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name; its extension tells the format.
    pub filename: String,
    /// The file's bytes.
    pub data: Vec<u8>,
}
ros_message!(MeshFile, "visualization_msgs", "MeshFile");

/// `visualization_msgs/msg/Marker`: one RViz marker (field order of Jazzy).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame of the pose.
    pub header: Header,
    /// Namespace; with `id` it identifies the marker.
    pub ns: String,
    /// Id within `ns`.
    pub id: i32,
    /// Shape, one of [`Marker::ARROW`] … [`Marker::ARROW_STRIP`].
    #[serde(rename = "type")]
    pub type_: i32,
    /// [`Marker::ADD`], [`Marker::DELETE`] or [`Marker::DELETEALL`].
    pub action: i32,
    /// Pose in `header.frame_id`.
    pub pose: Pose,
    /// Size, m (meaning depends on the type).
    pub scale: Vector3,
    /// Colour of the whole marker (when `colors` is empty).
    pub color: ColorRGBA,
    /// How long the marker lives; zero: forever.
    pub lifetime: Duration,
    /// Re-transform into `header.frame_id` every frame.
    pub frame_locked: bool,
    /// Points of list and strip types, m.
    pub points: Vec<Point>,
    /// Per-point colours (empty: use `color`).
    pub colors: Vec<ColorRGBA>,
    /// Texture resource URI.
    pub texture_resource: String,
    /// Texture sent inline.
    pub texture: CompressedImage,
    /// Texture coordinates per point.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text of [`Marker::TEXT_VIEW_FACING`].
    pub text: String,
    /// Mesh resource URI of [`Marker::MESH_RESOURCE`].
    pub mesh_resource: String,
    /// Mesh sent inline.
    pub mesh_file: MeshFile,
    /// Use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}
ros_message!(Marker, "visualization_msgs", "Marker");

impl Marker {
    /// Type: arrow.
    pub const ARROW: i32 = 0;
    /// Type: cube.
    pub const CUBE: i32 = 1;
    /// Type: sphere.
    pub const SPHERE: i32 = 2;
    /// Type: cylinder.
    pub const CYLINDER: i32 = 3;
    /// Type: line strip through `points`.
    pub const LINE_STRIP: i32 = 4;
    /// Type: line segments between pairs of `points`.
    pub const LINE_LIST: i32 = 5;
    /// Type: a cube at each of `points`.
    pub const CUBE_LIST: i32 = 6;
    /// Type: a sphere at each of `points`.
    pub const SPHERE_LIST: i32 = 7;
    /// Type: points.
    pub const POINTS: i32 = 8;
    /// Type: text facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Type: mesh from `mesh_resource` or `mesh_file`.
    pub const MESH_RESOURCE: i32 = 10;
    /// Type: triangles from `points`.
    pub const TRIANGLE_LIST: i32 = 11;
    /// Type: arrow strip through `points`.
    pub const ARROW_STRIP: i32 = 12;
    /// Action: add or modify.
    pub const ADD: i32 = 0;
    /// Action: same as `ADD`.
    pub const MODIFY: i32 = 0;
    /// Action: delete this marker.
    pub const DELETE: i32 = 2;
    /// Action: delete all markers (of this namespace, or all if `ns` is empty).
    pub const DELETEALL: i32 = 3;
}

/// `visualization_msgs/msg/MarkerArray`: markers published together.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}
ros_message!(MarkerArray, "visualization_msgs", "MarkerArray");
