//! View-frustum culling of a MuJoCo scene before it is drawn.
//!
//! MuJoCo draws every geom of the scene, whatever the camera looks at; on a software
//! rasteriser (llvmpipe) the vertex work of the geoms behind and beside a camera is most
//! of a frame. Before drawing, the geoms whose bounding sphere lies wholly outside the
//! camera's view frustum are dropped from the scene. A geom outside the frustum cannot
//! cover a pixel, so the images are unchanged, as long as nothing is drawn from elsewhere:
//! shadows and reflections are, so culling is only used without them (the fast preset).
//!
//! Geoms wholly under an opaque, level ground plane (the towns' inactive actors wait 50 m
//! underground) are dropped too when the camera is above it: every line of sight to them
//! passes through the plane first, as long as camera and geom are both over its extent.

use mujoco_rs::mujoco_c::{mjvGLCamera, mjvGeom, mjvScene};
use mujoco_rs::prelude::MjtGeom;

/// A perspective view frustum: the eye, its axes and the extents at the near plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frustum {
    eye: [f32; 3],
    forward: [f32; 3],
    up: [f32; 3],
    right: [f32; 3],
    /// Horizontal extents at the near plane (left, right), along `right`.
    left_x: f32,
    right_x: f32,
    /// Vertical extents at the near plane (bottom, top), along `up`.
    bottom_y: f32,
    top_y: f32,
    near: f32,
    far: f32,
}

impl Frustum {
    /// The frustum MuJoCo's `mjr_render` draws `camera` with into a viewport of the given
    /// aspect ratio (width / height): its half-width is `aspect × (top − bottom) / 2` unless
    /// the camera fixes `frustum_width`. `None` for orthographic or degenerate cameras.
    pub fn of_camera(camera: &mjvGLCamera, aspect: f32) -> Option<Self> {
        let near = camera.frustum_near;
        let far = camera.frustum_far;
        if camera.orthographic != 0 || !(near > 0.0 && far > near) || !aspect.is_finite() {
            return None;
        }
        let forward = normalized(camera.forward)?;
        let up = normalized(camera.up)?;
        let right = normalized(cross(forward, up))?;
        let half_width = if camera.frustum_width > 0.0 {
            camera.frustum_width
        } else {
            0.5 * aspect * (camera.frustum_top - camera.frustum_bottom)
        };
        Some(Self {
            eye: camera.pos,
            forward,
            up,
            right,
            left_x: camera.frustum_center - half_width,
            right_x: camera.frustum_center + half_width,
            bottom_y: camera.frustum_bottom,
            top_y: camera.frustum_top,
            near,
            far,
        })
    }

    /// The depth of a point along the view direction, from the eye.
    pub fn depth_of(&self, point: [f32; 3]) -> f32 {
        dot(sub(point, self.eye), self.forward)
    }

    /// The near plane's distance.
    pub fn near(&self) -> f32 {
        self.near
    }

    /// The near plane's height, over its distance: the vertical extent per unit of depth.
    pub fn vertical_extent_per_depth(&self) -> f32 {
        (self.top_y - self.bottom_y) / self.near
    }

    /// The tangent of the view's widest angle from its axis, horizontally or vertically.
    pub fn widest_tangent(&self) -> f32 {
        [self.left_x, self.right_x, self.bottom_y, self.top_y]
            .iter()
            .fold(0.0f32, |m, v| m.max(v.abs()))
            / self.near
    }

    /// Whether a sphere lies wholly outside the frustum (conservative: `false` when in doubt).
    pub fn excludes_sphere(&self, center: [f32; 3], radius: f32) -> bool {
        let d = sub(center, self.eye);
        let (x, y, z) = (dot(d, self.right), dot(d, self.up), dot(d, self.forward));
        if z + radius < self.near || z - radius > self.far {
            return true;
        }
        // Each side plane passes through the eye; (a, b) is its normal in the (x|y, z) plane,
        // pointing out of the frustum.
        let n = self.near;
        let outside = |u: f32, a: f32, b: f32| {
            let len = (a * a + b * b).sqrt();
            (u * a + z * b) / len > radius
        };
        outside(x, n, -self.right_x)
            || outside(x, -n, self.left_x)
            || outside(y, n, -self.top_y)
            || outside(y, -n, self.bottom_y)
    }
}

/// Drops from `scene` the geoms wholly outside the frustum of its first camera or wholly
/// under its ground plane (camera above it), keeping the order of the others, and renumbers
/// their segmentation ids (`segid`, which MuJoCo sets to the geom's index in the scene and the
/// segmentation pass encodes) to their new index; returns how many were dropped, and why.
/// Geoms without a bounding radius (planes, and decorations MuJoCo adds) are always kept.
///
/// # Safety
/// `scene` must be a scene MuJoCo has updated: `geoms` points at `ngeom` valid geoms.
pub unsafe fn cull_scene(scene: &mut mjvScene, aspect: f32) -> Culled {
    let Some(frustum) = Frustum::of_camera(&scene.camera[0], aspect) else {
        return Culled::default();
    };
    // SAFETY: the caller guarantees `geoms` holds `ngeom` initialised geoms.
    let geoms = unsafe { scene_geoms(scene) };
    let count = geoms.len();
    if count == 0 {
        return Culled::default();
    }
    let ground = Ground::of_scene(geoms).filter(|g| g.is_seen_from(frustum.eye));
    let mut kept = 0;
    let mut culled = Culled::default();
    for i in 0..count {
        if ground.is_some_and(|g| g.hides(&geoms[i])) {
            culled.under_ground += 1;
        } else if is_culled(&geoms[i], &frustum) {
            culled.outside_view += 1;
        } else {
            geoms.swap(kept, i);
            if geoms[kept].segid >= 0 {
                geoms[kept].segid = kept as i32;
            }
            kept += 1;
        }
    }
    scene.ngeom = kept as i32;
    culled
}

/// The scene's geoms, to filter or change before drawing (culling here, levels of detail in
/// `super::lod`); empty when the scene has none.
///
/// # Safety
/// `scene` must be a scene MuJoCo has updated: `geoms` points at `ngeom` valid geoms.
pub(crate) unsafe fn scene_geoms(scene: &mut mjvScene) -> &mut [mjvGeom] {
    let count = scene.ngeom.max(0) as usize;
    if count == 0 || scene.geoms.is_null() {
        return &mut [];
    }
    // SAFETY: the caller guarantees `geoms` holds `ngeom` initialised geoms.
    unsafe { std::slice::from_raw_parts_mut(scene.geoms, count) }
}

/// What [`cull_scene`] dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Culled {
    /// Geoms wholly outside the view frustum.
    pub outside_view: usize,
    /// Geoms wholly under the ground plane.
    pub under_ground: usize,
}

impl Culled {
    /// Both together.
    pub fn total(self) -> usize {
        self.outside_view + self.under_ground
    }
}

/// An opaque, level ground plane: its height and its extent in x and y.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ground {
    z: f32,
    min: [f32; 2],
    max: [f32; 2],
}

impl Ground {
    /// The largest opaque plane of the scene lying level and unturned (its axes the world's),
    /// if any.
    fn of_scene(geoms: &[mjvGeom]) -> Option<Self> {
        let unturned = |m: &[f32; 9]| m[0] > 0.999_999 && m[4] > 0.999_999 && m[8] > 0.999_999;
        geoms
            .iter()
            .filter(|g| {
                g.type_ == MjtGeom::mjGEOM_PLANE as i32
                    && g.rgba[3] >= 1.0
                    && g.transparent == 0
                    && unturned(&g.mat)
                    && g.size[0] > 0.0
                    && g.size[1] > 0.0
            })
            .map(|g| Self {
                z: g.pos[2],
                min: [g.pos[0] - g.size[0], g.pos[1] - g.size[1]],
                max: [g.pos[0] + g.size[0], g.pos[1] + g.size[1]],
            })
            .max_by(|a, b| {
                let area = |g: &Self| (g.max[0] - g.min[0]) * (g.max[1] - g.min[1]);
                area(a).total_cmp(&area(b))
            })
    }

    /// Whether a point is above the plane and over it.
    fn is_seen_from(&self, eye: [f32; 3]) -> bool {
        eye[2] > self.z && self.covers(eye, 0.0)
    }

    fn covers(&self, p: [f32; 3], radius: f32) -> bool {
        p[0] - radius > self.min[0]
            && p[0] + radius < self.max[0]
            && p[1] - radius > self.min[1]
            && p[1] + radius < self.max[1]
    }

    /// Whether a geom's bounding sphere lies wholly under the plane and over its extent.
    fn hides(&self, geom: &mjvGeom) -> bool {
        bounding_radius(geom).is_some_and(|r| geom.pos[2] + r < self.z && self.covers(geom.pos, r))
    }
}

fn is_culled(geom: &mjvGeom, frustum: &Frustum) -> bool {
    bounding_radius(geom).is_some_and(|r| frustum.excludes_sphere(geom.pos, r))
}

/// The radius of a geom's bounding sphere, when it has a usable one (planes and MuJoCo's
/// decorations do not, and are never culled).
fn bounding_radius(geom: &mjvGeom) -> Option<f32> {
    let radius = geom.modelrbound;
    (geom.type_ != MjtGeom::mjGEOM_PLANE as i32 && radius > 0.0 && radius.is_finite())
        .then_some(radius)
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalized(v: [f32; 3]) -> Option<[f32; 3]> {
    let len = dot(v, v).sqrt();
    (len > 1e-9 && len.is_finite()).then(|| [v[0] / len, v[1] / len, v[2] / len])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera at the origin looking along +x with +z up, 90° vertical field of view
    /// (top = near), near 0.1, far 100.
    fn camera() -> mjvGLCamera {
        mjvGLCamera {
            pos: [0.0, 0.0, 0.0],
            forward: [1.0, 0.0, 0.0],
            up: [0.0, 0.0, 1.0],
            frustum_center: 0.0,
            frustum_width: 0.0,
            frustum_bottom: -0.1,
            frustum_top: 0.1,
            frustum_near: 0.1,
            frustum_far: 100.0,
            orthographic: 0,
        }
    }

    #[test]
    fn spheres_in_front_are_kept_and_behind_are_dropped() {
        let f = Frustum::of_camera(&camera(), 1.0).expect("perspective camera");
        assert!(!f.excludes_sphere([10.0, 0.0, 0.0], 0.5));
        assert!(f.excludes_sphere([-10.0, 0.0, 0.0], 0.5));
        // Straddling the eye: kept.
        assert!(!f.excludes_sphere([-0.5, 0.0, 0.0], 1.0));
        // Beyond the far plane.
        assert!(f.excludes_sphere([150.0, 0.0, 0.0], 1.0));
        assert!(!f.excludes_sphere([100.5, 0.0, 0.0], 1.0));
    }

    #[test]
    fn side_planes_follow_the_field_of_view_and_aspect() {
        // 90° vertical, aspect 1: the planes are at 45°. Right is −y (forward × up).
        let f = Frustum::of_camera(&camera(), 1.0).expect("perspective camera");
        // 10 m ahead, 9 m to the right: inside (within 45°).
        assert!(!f.excludes_sphere([10.0, -9.0, 0.0], 0.1));
        // 10 m ahead, 12 m to the right: the plane is 2/√2 ≈ 1.41 m away.
        assert!(f.excludes_sphere([10.0, -12.0, 0.0], 1.0));
        assert!(!f.excludes_sphere([10.0, -12.0, 0.0], 1.5));
        // Same to the left, above and below.
        assert!(f.excludes_sphere([10.0, 12.0, 0.0], 1.0));
        assert!(f.excludes_sphere([10.0, 0.0, 12.0], 1.0));
        assert!(f.excludes_sphere([10.0, 0.0, -12.0], 1.0));
        // Aspect 2 doubles the horizontal extent: 12 m to the side at 10 m is inside.
        let wide = Frustum::of_camera(&camera(), 2.0).expect("perspective camera");
        assert!(!wide.excludes_sphere([10.0, -12.0, 0.0], 0.1));
        assert!(wide.excludes_sphere([10.0, 0.0, 12.0], 1.0));
    }

    fn geom(type_: MjtGeom, pos: [f32; 3], size: [f32; 3], rbound: f32) -> mjvGeom {
        // SAFETY: mjvGeom is a plain C struct; all zeros is a valid value.
        let mut g: mjvGeom = unsafe { std::mem::zeroed() };
        g.type_ = type_ as i32;
        g.pos = pos;
        g.size = size;
        g.modelrbound = rbound;
        g.mat = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        g.rgba = [0.5, 0.5, 0.5, 1.0];
        g
    }

    #[test]
    fn only_what_is_wholly_under_an_opaque_level_ground_is_hidden_by_it() {
        let plane = geom(
            MjtGeom::mjGEOM_PLANE,
            [0.0, 0.0, 0.0],
            [100.0, 100.0, 1.0],
            0.0,
        );
        let ground = Ground::of_scene(std::slice::from_ref(&plane)).expect("a ground");
        assert!(ground.is_seen_from([0.0, 0.0, 1.5]));
        assert!(!ground.is_seen_from([0.0, 0.0, -1.5]));
        assert!(
            !ground.is_seen_from([150.0, 0.0, 1.5]),
            "not over the plane"
        );
        let buried = geom(MjtGeom::mjGEOM_BOX, [10.0, 0.0, -50.0], [1.0; 3], 1.8);
        assert!(ground.hides(&buried));
        // Poking through, or beyond the edge: not hidden.
        let poking = geom(MjtGeom::mjGEOM_BOX, [10.0, 0.0, -1.0], [1.0; 3], 1.8);
        assert!(!ground.hides(&poking));
        let past_edge = geom(MjtGeom::mjGEOM_BOX, [99.5, 0.0, -50.0], [1.0; 3], 1.8);
        assert!(!ground.hides(&past_edge));
        // A see-through or tilted plane hides nothing.
        let mut glass = plane.clone();
        glass.rgba[3] = 0.5;
        assert!(Ground::of_scene(&[glass]).is_none());
        let mut tilted = plane;
        tilted.mat = [1.0, 0.0, 0.0, 0.0, 0.9, -0.436, 0.0, 0.436, 0.9];
        assert!(Ground::of_scene(&[tilted]).is_none());
    }

    #[test]
    fn degenerate_cameras_cull_nothing() {
        let mut c = camera();
        c.orthographic = 1;
        assert!(Frustum::of_camera(&c, 1.0).is_none());
        let mut c = camera();
        c.forward = [0.0, 0.0, 0.0];
        assert!(Frustum::of_camera(&c, 1.0).is_none());
        let mut c = camera();
        c.frustum_near = 0.0;
        assert!(Frustum::of_camera(&c, 1.0).is_none());
    }
}
