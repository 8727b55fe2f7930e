//! How a MuJoCo scene geom becomes the renderer's draws: which shapes, under which
//! shape-to-world matrices (as `renderGeom` in MuJoCo's `render_gl3.c` scales and places
//! them), and which geoms never move and so may be baked into the static batch.

use glam::{Mat3, Mat4, Vec3};
use mujoco_rs::mujoco_c::mjvGeom;
use mujoco_rs::prelude::*;

use super::shapes::ShapeKey;

/// The geom's orientation (MuJoCo's row-major `mat`).
pub(super) fn rotation(geom: &mjvGeom) -> Mat3 {
    let m = geom.mat;
    Mat3::from_cols(
        Vec3::new(m[0], m[3], m[6]),
        Vec3::new(m[1], m[4], m[7]),
        Vec3::new(m[2], m[5], m[8]),
    )
}

/// The geom's pose: translation, then rotation.
pub(super) fn pose(geom: &mjvGeom) -> Mat4 {
    Mat4::from_translation(Vec3::from(geom.pos)) * Mat4::from_mat3(rotation(geom))
}

/// The shapes a geom is drawn with and their shape-to-world matrices; empty for what this
/// renderer does not draw (lines, arrows, height fields, flexes, skins, labels).
pub(super) fn parts(geom: &mjvGeom) -> Vec<(ShapeKey, Mat4)> {
    let at = pose(geom);
    let s = geom.size;
    let scaled = at * Mat4::from_scale(Vec3::from(s));
    match geom.type_ {
        t if t == MjtGeom::mjGEOM_BOX as i32 => vec![(ShapeKey::Box, scaled)],
        t if t == MjtGeom::mjGEOM_SPHERE as i32 || t == MjtGeom::mjGEOM_ELLIPSOID as i32 => {
            vec![(ShapeKey::Sphere, scaled)]
        }
        t if t == MjtGeom::mjGEOM_CYLINDER as i32 => vec![(ShapeKey::Cylinder, scaled)],
        t if t == MjtGeom::mjGEOM_CAPSULE as i32 => {
            let av = 0.5 * (s[0] + s[1]);
            if s[2] <= 0.0 || av <= 0.0 {
                return Vec::new();
            }
            let top = scaled
                * Mat4::from_scale(Vec3::new(1.0, 1.0, av / s[2]))
                * Mat4::from_translation(Vec3::new(0.0, 0.0, (s[2] - av) / av));
            let bottom = top * Mat4::from_translation(Vec3::new(0.0, 0.0, 2.0 * (av - s[2]) / av));
            vec![
                (ShapeKey::CylinderOpen, scaled),
                (ShapeKey::SphereTop, top),
                (ShapeKey::SphereBottom, bottom),
            ]
        }
        t if t == MjtGeom::mjGEOM_MESH as i32 && geom.dataid >= 0 => {
            vec![(ShapeKey::Mesh(geom.dataid as usize / 2), at)]
        }
        t if t == MjtGeom::mjGEOM_PLANE as i32 && geom.dataid >= 0 => {
            vec![(ShapeKey::Plane(geom.dataid as usize), at)]
        }
        _ => Vec::new(),
    }
}

/// The normal matrix of a shape-to-world matrix (inverse transpose of its linear part; the
/// shader normalises, as `GL_NORMALIZE` does).
pub(super) fn normal_matrix(m: &Mat4) -> Mat3 {
    let linear = Mat3::from_mat4(*m);
    if linear.determinant().abs() < 1e-20 {
        return linear;
    }
    linear.inverse().transpose()
}

/// The model geom a scene geom draws, if it is one.
pub(super) fn model_geom(geom: &mjvGeom) -> Option<usize> {
    (geom.objtype == MjtObj::mjOBJ_GEOM as i32)
        .then(|| usize::try_from(geom.objid).ok())
        .flatten()
}

/// Whether MuJoCo draws the geom as transparent: its alpha, or a plane seen from behind.
pub(super) fn transparent(geom: &mjvGeom, head: Vec3) -> bool {
    geom.rgba[3] < 0.995 || (geom.type_ == MjtGeom::mjGEOM_PLANE as i32 && behind(geom, head))
}

/// Whether the head is behind the geom's local xy plane (MuJoCo's `isBehind`).
pub(super) fn behind(geom: &mjvGeom, head: Vec3) -> bool {
    let m = geom.mat;
    let d = head - Vec3::from(geom.pos);
    d.x * m[2] + d.y * m[5] + d.z * m[8] < 0.0
}

/// Whether a model geom never moves: no body from it up to the world has a joint or is a
/// mocap body.
pub(super) fn never_moves(model: &MjModel, geom: usize) -> bool {
    let Some(&body) = model.geom_bodyid().get(geom) else {
        return false;
    };
    let mut b = body as usize;
    while b != 0 {
        let moves = model.body_jntnum().get(b).is_none_or(|&n| n > 0)
            || model.body_mocapid().get(b).is_none_or(|&m| m >= 0);
        if moves {
            return false;
        }
        match model.body_parentid().get(b) {
            Some(&p) if (p as usize) < b => b = p as usize,
            _ => return false,
        }
    }
    true
}

/// The 2D texture a geom's material colours it with, if any (the ground's checker).
pub(super) fn texture_2d(model: &MjModel, geom: &mjvGeom) -> Option<usize> {
    let matid = usize::try_from(geom.matid).ok()?;
    let tex = *model
        .mat_texid()
        .get(matid)?
        .get(MjtTextureRole::mjTEXROLE_RGB as usize)?;
    let tex = usize::try_from(tex).ok()?;
    (model.tex_type().get(tex) == Some(&MjtTexture::mjTEXTURE_2D)).then_some(tex)
}

/// MuJoCo's texture-coordinate planes for a 2D texture on `geom` (`settexture`).
pub(super) fn texgen(model: &MjModel, geom: &mjvGeom) -> ([f32; 4], [f32; 4]) {
    let matid = usize::try_from(geom.matid).unwrap_or(0);
    let uniform = model
        .mat_texuniform()
        .get(matid)
        .copied()
        .unwrap_or_default();
    let mut scl = geom.texrepeat;
    for (s, &size) in scl.iter_mut().zip(&geom.size[..2]) {
        if geom.dataid >= 0 && size > 0.0 {
            *s /= size.max(1e-15);
        }
        if uniform && size > 0.0 {
            *s *= size;
        }
    }
    (
        [0.5 * scl[0], 0.0, 0.0, -0.5],
        [0.0, -0.5 * scl[1], 0.0, -0.5],
    )
}
