//! One camera's pass, in MuJoCo's order (`mjr_render`): the camera's projection with
//! reversed depth, the scene's lights and fog, the static batch's visible tiles, the other
//! opaque geoms one draw per shape, the skybox (and haze) with object ids left alone, then
//! the transparent geoms sorted by distance, blended front to back and back to front.

use glam::{Mat3, Mat4, Vec3};
use glow::HasContext;
use mujoco_rs::mujoco_c::{mjv_averageCamera, mjvGeom, mjvScene};
use mujoco_rs::prelude::*;

use super::buffers::{self, MaterialTable, ShapeStore, StaticBatch};
use super::geoms;
use super::program::{LightKind, MAX_LIGHTS, Mode, Program};
use super::shapes::{PlaneBlock, ShapeKey};
use super::textures::Textures;
use crate::render::frustum::Frustum;
use crate::render::objects::ObjectTable;

/// What a pass draws with.
pub(super) struct Gpu<'a> {
    pub(super) gl: &'a glow::Context,
    /// The programs by [`Mode`] (its index), built for the scene's lights.
    pub(super) programs: [&'a Program; 4],
    /// [`Mode::Lit`] without the scene's spot lights, for the static geoms outside their
    /// cones (when the scene has spot lights).
    pub(super) lit_outside_spots: Option<&'a Program>,
    pub(super) shapes: &'a ShapeStore,
    pub(super) batch: &'a StaticBatch,
    pub(super) textures: &'a Textures,
    pub(super) model: &'a MjModel,
    pub(super) objects: &'a ObjectTable,
    /// `glMultiDrawElements`, where the driver has it.
    pub(super) multi_draw: Option<MultiDrawElements>,
}

/// `glMultiDrawElements`.
pub(super) type MultiDrawElements =
    unsafe extern "system" fn(u32, *const i32, u32, *const *const std::ffi::c_void, i32);

impl Gpu<'_> {
    /// The program of a mode, made current.
    unsafe fn using(&self, mode: Mode) -> &Program {
        let p = self.programs[mode as usize];
        unsafe { self.gl.use_program(Some(p.program)) };
        p
    }

    /// Draws runs of indexed triangles: in one call where the driver can, else one per run.
    unsafe fn multi_draw(&self, firsts: &[i32], counts: &[i32]) {
        match self.multi_draw {
            Some(f) => {
                let offsets: Vec<*const std::ffi::c_void> = firsts
                    .iter()
                    .map(|&i| (i as usize * 4) as *const std::ffi::c_void)
                    .collect();
                // SAFETY: both arrays are as long as the count passed; the offsets lie in
                // the bound index buffer.
                unsafe {
                    f(
                        glow::TRIANGLES,
                        counts.as_ptr(),
                        glow::UNSIGNED_INT,
                        offsets.as_ptr(),
                        counts.len() as i32,
                    )
                }
            }
            None => {
                for (&first, &count) in firsts.iter().zip(counts) {
                    unsafe {
                        self.gl
                            .draw_elements(glow::TRIANGLES, count, glow::UNSIGNED_INT, first * 4)
                    };
                }
            }
        }
    }
}

/// The kinds of the scene's lights the renderer draws, in order (the program is built for
/// them).
pub(super) fn light_kinds(scene: &mjvScene) -> Vec<LightKind> {
    let n = (scene.nlight.max(0) as usize).min(scene.lights.len());
    scene
        .lights
        .iter()
        .take(n)
        .filter_map(|l| match l.type_ {
            t if t == MjtLightType::mjLIGHT_DIRECTIONAL as i32 => Some(LightKind::Directional),
            t if t == MjtLightType::mjLIGHT_SPOT as i32 => Some(LightKind::Spot),
            _ => None,
        })
        .take(MAX_LIGHTS)
        .collect()
}

/// `kinds` with every spot light left out ([`LightKind::Off`]), the others where they were.
pub(super) fn without_spots(kinds: &[LightKind]) -> Vec<LightKind> {
    kinds
        .iter()
        .map(|&k| match k {
            LightKind::Spot => LightKind::Off,
            other => other,
        })
        .collect()
}

/// How much wider than its cutoff a spot light's cone is taken to be when a geom is judged
/// outside it (rad): the shader's cosine and the bounding sphere are rounded differently.
const CONE_MARGIN_RAD: f32 = 0.02;

/// The cones of the scene's spot lights: apex, unit axis, half-angle (rad).
#[derive(Debug)]
struct SpotCones(Vec<(Vec3, Vec3, f32)>);

impl SpotCones {
    /// The scene's spot lights' cones, `None` when one lights every direction (a cutoff of
    /// 180° or more) or has no direction.
    fn of(scene: &mjvScene) -> Option<Self> {
        let n = (scene.nlight.max(0) as usize).min(scene.lights.len());
        let mut cones = Vec::new();
        for light in scene.lights.iter().take(n) {
            if light.type_ != MjtLightType::mjLIGHT_SPOT as i32 {
                continue;
            }
            let axis = Vec3::from(light.dir).normalize_or_zero();
            if light.cutoff >= 180.0 || axis == Vec3::ZERO || !light.cutoff.is_finite() {
                return None;
            }
            cones.push((
                Vec3::from(light.pos),
                axis,
                light.cutoff.max(0.0).to_radians(),
            ));
        }
        Some(Self(cones))
    }

    /// Whether the sphere lies wholly outside every cone, with a margin: there a spot light
    /// adds exactly zero to a vertex's colour (its cone factor is 0).
    fn all_miss(&self, centre: [f32; 3], radius: f32) -> bool {
        let c = Vec3::from(centre);
        self.0.iter().all(|&(apex, axis, half_angle)| {
            let v = c - apex;
            let distance = v.length();
            // Also when NaN: a sphere that cannot be placed is taken as lit.
            if distance.partial_cmp(&radius) != Some(std::cmp::Ordering::Greater) {
                return false;
            }
            let to_axis = (v.dot(axis) / distance).clamp(-1.0, 1.0).acos();
            let seen = (radius / distance).asin();
            to_axis - seen > half_angle + CONE_MARGIN_RAD
        })
    }
}

/// `glFrustum` with MuJoCo's reversed depth (near → 1, far → 0 under clip control
/// `ZERO_TO_ONE`).
fn projection(l: f32, r: f32, b: f32, t: f32, n: f32, f: f32) -> Mat4 {
    let frustum = Mat4::from_cols_array(&[
        2.0 * n / (r - l),
        0.0,
        0.0,
        0.0,
        0.0,
        2.0 * n / (t - b),
        0.0,
        0.0,
        (r + l) / (r - l),
        (t + b) / (t - b),
        -(f + n) / (f - n),
        -1.0,
        0.0,
        0.0,
        -2.0 * f * n / (f - n),
        0.0,
    ]);
    Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5))
        * Mat4::from_scale(Vec3::new(1.0, 1.0, -0.5))
        * frustum
}

/// The scene's geoms.
fn scene_geoms(scene: &mjvScene) -> &[mjvGeom] {
    if scene.geoms.is_null() || scene.ngeom <= 0 {
        &[]
    } else {
        // SAFETY: MuJoCo's scene holds `ngeom` valid geoms at `geoms`.
        unsafe { std::slice::from_raw_parts(scene.geoms, scene.ngeom as usize) }
    }
}

/// Writes the scene's colours and materials into the table (uploaded when one changed).
pub(super) fn refresh_materials(materials: &mut MaterialTable, scene: &mjvScene) {
    for g in scene_geoms(scene) {
        materials.set(g);
    }
}

/// Draws the scene into the bound framebuffer, its materials already in `materials`.
///
/// # Safety
/// `gpu.gl`'s context must be current on this thread; `scene` one MuJoCo updated.
pub(super) unsafe fn draw(gpu: &Gpu, materials: &MaterialTable, scene: &mjvScene, aspect: f32) {
    let gl = gpu.gl;
    // SAFETY: both cameras are plain values MuJoCo filled.
    let cam = unsafe { mjv_averageCamera(&scene.camera[0], &scene.camera[1]) };
    let eye = Vec3::from(cam.pos);
    let forward = Vec3::from(cam.forward).normalize_or_zero();
    let view = Mat4::look_to_rh(eye, forward, Vec3::from(cam.up));
    let half_width = if cam.frustum_width > 0.0 {
        cam.frustum_width
    } else {
        0.5 * aspect * (cam.frustum_top - cam.frustum_bottom)
    };
    let proj = projection(
        cam.frustum_center - half_width,
        cam.frustum_center + half_width,
        cam.frustum_bottom,
        cam.frustum_top,
        cam.frustum_near,
        cam.frustum_far,
    );
    let geoms = scene_geoms(scene);
    let flag = |f: MjtRndFlag| scene.flags[f as usize] != 0;
    unsafe {
        materials.bind(gl);
        for p in gpu.programs.into_iter().chain(gpu.lit_outside_spots) {
            gl.use_program(Some(p.program));
            gl.uniform_matrix_4_f32_slice(
                p.view_proj.as_ref(),
                false,
                &(proj * view).to_cols_array(),
            );
            gl.uniform_3_f32_slice(p.eye.as_ref(), &eye.to_array());
            gl.uniform_3_f32_slice(p.forward.as_ref(), &forward.to_array());
            set_lights(gl, p, scene);
            set_fog(gl, p, gpu.model, flag(MjtRndFlag::mjRND_FOG));
        }
        gl.enable(glow::DEPTH_TEST);
        gl.depth_func(glow::GEQUAL);
        gl.depth_mask(true);
        gl.disable(glow::BLEND);
        gl.front_face(glow::CCW);
        gl.cull_face(glow::BACK);
        if flag(MjtRndFlag::mjRND_CULL_FACE) {
            gl.enable(glow::CULL_FACE);
        } else {
            gl.disable(glow::CULL_FACE);
        }

        // The static batch: its geoms in view, in the batch's order, in as few draws as
        // there are changes between geoms lit by a spot light and geoms outside every cone
        // (drawn without the spot lights' terms, which are zero there).
        gl.bind_vertex_array(Some(gpu.batch.buffer.vao));
        let lit = gpu.programs[Mode::Lit as usize];
        let outside = gpu
            .lit_outside_spots
            .and_then(|p| SpotCones::of(scene).map(|cones| (p, cones)));
        for p in std::iter::once(lit).chain(outside.as_ref().map(|(p, _)| *p)) {
            gl.use_program(Some(p.program));
            set_shape(gl, p, &Mat4::IDENTITY, -1);
        }
        let frustum = Frustum::of_camera(&cam, aspect);
        let drawn = gpu.batch.meshes_drawn(geoms);
        let mut runs: Vec<(&Program, Vec<i32>, Vec<i32>)> = Vec::new();
        for piece in &gpu.batch.pieces {
            if !buffers::shown(piece, &drawn)
                || frustum.is_some_and(|f| f.excludes_sphere(piece.centre, piece.radius))
            {
                continue;
            }
            let program = match &outside {
                Some((p, cones)) if cones.all_miss(piece.centre, piece.radius) => *p,
                _ => lit,
            };
            match runs.last_mut() {
                Some((p, firsts, counts)) if std::ptr::eq(*p, program) => {
                    extend_runs(firsts, counts, piece.first, piece.count);
                }
                _ => runs.push((program, vec![piece.first], vec![piece.count])),
            }
        }
        for (program, firsts, counts) in &runs {
            gl.use_program(Some(program.program));
            gpu.multi_draw(firsts, counts);
        }

        // The other opaque geoms.
        gl.bind_vertex_array(Some(gpu.shapes.buffer.vao));
        let mut see_through = Vec::new();
        for g in geoms {
            let model_geom = geoms::model_geom(g);
            if model_geom.is_some_and(|m| gpu.batch.batched.get(m).copied().unwrap_or(false)) {
                continue;
            }
            if geoms::transparent(g, eye) {
                see_through.push(g);
            } else {
                draw_geom(gpu, g, frustum.as_ref());
            }
        }

        if flag(MjtRndFlag::mjRND_SKYBOX) {
            draw_sky(
                gpu,
                geoms,
                eye,
                cam.frustum_far,
                flag(MjtRndFlag::mjRND_HAZE),
            );
        }

        // Transparent geoms, nearest first, then farthest first (MuJoCo's two sweeps).
        let distance = |g: &mjvGeom| {
            if g.type_ == MjtGeom::mjGEOM_PLANE as i32 {
                1e10
            } else {
                (Vec3::from(g.pos) - eye).length() - g.modelrbound
            }
        };
        see_through.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
        gl.depth_mask(false);
        gl.enable_draw_buffer(glow::BLEND, 0);
        gl.blend_func(glow::SRC_ALPHA, glow::ONE_MINUS_SRC_ALPHA);
        for g in see_through.iter().chain(see_through.iter().rev()) {
            draw_geom(gpu, g, frustum.as_ref());
        }
        gl.disable(glow::BLEND);
        gl.depth_mask(true);
    }
}

/// Sets the per-draw uniforms of a shape.
unsafe fn set_shape(gl: &glow::Context, p: &Program, m: &Mat4, slot: i32) {
    let normal: Mat3 = geoms::normal_matrix(m);
    unsafe {
        gl.uniform_matrix_4_f32_slice(p.model.as_ref(), false, &m.to_cols_array());
        gl.uniform_matrix_3_f32_slice(p.normal_mat.as_ref(), false, &normal.to_cols_array());
        gl.uniform_1_i32(p.slot.as_ref(), slot);
    }
}

unsafe fn draw_shape(gpu: &Gpu, key: ShapeKey) {
    if let Some((first, count)) = gpu.shapes.range(key) {
        unsafe {
            gpu.gl
                .draw_elements(glow::TRIANGLES, count, glow::UNSIGNED_INT, first * 4)
        };
    }
}

/// One geom, one draw per shape it is made of; a plane's grid blocks out of `frustum` left
/// out.
unsafe fn draw_geom(gpu: &Gpu, g: &mjvGeom, frustum: Option<&Frustum>) {
    let gl = gpu.gl;
    let model_geom = geoms::model_geom(g);
    let object = model_geom
        .and_then(|m| gpu.objects.object_of_geom(m))
        .map_or(0.0, |o| o as f32 + 1.0);
    let texture = geoms::texture_2d(gpu.model, g).and_then(|t| gpu.textures.flat(t));
    let mode = if texture.is_some() {
        Mode::LitTextured
    } else {
        Mode::Lit
    };
    unsafe {
        let p = gpu.using(mode);
        gl.uniform_4_f32_slice(p.rgba.as_ref(), &g.rgba);
        gl.uniform_4_f32_slice(
            p.props.as_ref(),
            &[g.emission, g.specular, g.shininess * 128.0, object],
        );
        if let Some(t) = texture {
            let (s, t_plane) = geoms::texgen(gpu.model, g);
            gl.uniform_4_f32_slice(p.tex_s.as_ref(), &s);
            gl.uniform_4_f32_slice(p.tex_t.as_ref(), &t_plane);
            gl.active_texture(glow::TEXTURE1);
            gl.bind_texture(glow::TEXTURE_2D, Some(t));
        }
        for (key, m) in geoms::parts(g) {
            set_shape(gl, p, &m, 0);
            match (key, frustum) {
                (ShapeKey::Plane(plane), Some(f)) if !gpu.shapes.plane_blocks(plane).is_empty() => {
                    draw_plane_blocks(gpu, gpu.shapes.plane_blocks(plane), &m, f);
                }
                _ => draw_shape(gpu, key),
            }
        }
    }
}

/// The blocks of a plane's grid whose spheres, placed by `m`, meet the frustum, in their
/// order.
unsafe fn draw_plane_blocks(gpu: &Gpu, blocks: &[PlaneBlock], m: &Mat4, frustum: &Frustum) {
    let stretch = m
        .x_axis
        .truncate()
        .length()
        .max(m.y_axis.truncate().length())
        .max(m.z_axis.truncate().length());
    let (mut firsts, mut counts) = (Vec::new(), Vec::<i32>::new());
    for b in blocks {
        let centre = m.transform_point3(Vec3::from(b.centre));
        if frustum.excludes_sphere(centre.into(), b.radius * stretch) {
            continue;
        }
        extend_runs(&mut firsts, &mut counts, b.first as i32, b.count as i32);
    }
    unsafe { gpu.multi_draw(&firsts, &counts) };
}

/// Adds `count` indices from `first` to runs of indices (first index, count each),
/// lengthening the last run where they follow it.
fn extend_runs(firsts: &mut Vec<i32>, counts: &mut Vec<i32>, first: i32, count: i32) {
    match (firsts.last(), counts.last_mut()) {
        (Some(&f), Some(c)) if f + *c == first => *c += count,
        _ => {
            firsts.push(first);
            counts.push(count);
        }
    }
}

/// The skybox cylinder around the eye and, over the first infinite plane, the haze; neither
/// writes object ids (the sky stays −1 where nothing else was drawn).
unsafe fn draw_sky(gpu: &Gpu, geoms: &[mjvGeom], eye: Vec3, far: f32, haze: bool) {
    let gl = gpu.gl;
    let Some(sky) = gpu.textures.sky else {
        return;
    };
    let distance = far * 0.70;
    let around = Mat4::from_translation(eye) * Mat4::from_scale(Vec3::splat(distance));
    unsafe {
        gl.color_mask_draw_buffer(1, false, false, false, false);
        gl.cull_face(glow::FRONT);
        gl.active_texture(glow::TEXTURE2);
        gl.bind_texture(glow::TEXTURE_CUBE_MAP, Some(sky));
        let p = gpu.using(Mode::Sky);
        set_shape(gl, p, &around, 0);
        draw_shape(gpu, ShapeKey::Cylinder);
        let infinite = geoms.iter().find(|g| {
            g.type_ == MjtGeom::mjGEOM_PLANE as i32 && g.size[0] == 0.0 && g.size[1] == 0.0
        });
        if let (true, Some(plane)) = (haze, infinite) {
            let m = plane.mat;
            let up = Vec3::new(m[2], m[5], m[8]);
            let elevation = (eye - Vec3::from(plane.pos)).dot(up) / distance;
            if elevation >= 0.0 {
                let rotation = Mat4::from_mat3(geoms::rotation(plane));
                let at = around
                    * rotation
                    * Mat4::from_translation(Vec3::new(0.0, 0.0, -elevation))
                    * Mat4::from_scale(Vec3::new(1.0, 1.0, elevation));
                gl.enable_draw_buffer(glow::BLEND, 0);
                gl.blend_func(glow::SRC_ALPHA, glow::ONE_MINUS_SRC_ALPHA);
                let p = gpu.using(Mode::Unlit);
                set_shape(gl, p, &at, 0);
                draw_shape(gpu, ShapeKey::Haze);
                gl.disable(glow::BLEND);
            }
        }
        gl.cull_face(glow::BACK);
        gl.color_mask_draw_buffer(1, true, true, true, true);
    }
}

/// The scene's lights, as `initLights` and `adjustLight` give them to the fixed pipeline:
/// directional lights from their direction, spot lights with their cone and attenuation;
/// other kinds are not drawn by MuJoCo's classic renderer either.
unsafe fn set_lights(gl: &glow::Context, p: &Program, scene: &mjvScene) {
    let mut pos = Vec::new();
    let (mut dir, mut amb, mut dif, mut spec, mut att, mut spot) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let n = (scene.nlight.max(0) as usize).min(scene.lights.len());
    for light in scene.lights.iter().take(n) {
        if pos.len() / 4 >= MAX_LIGHTS {
            break;
        }
        if light.type_ == MjtLightType::mjLIGHT_DIRECTIONAL as i32 {
            pos.extend_from_slice(&[-light.dir[0], -light.dir[1], -light.dir[2], 0.0]);
            att.extend_from_slice(&[1.0, 0.0, 0.0]);
            spot.extend_from_slice(&[-2.0, 0.0]);
        } else if light.type_ == MjtLightType::mjLIGHT_SPOT as i32 {
            pos.extend_from_slice(&[light.pos[0], light.pos[1], light.pos[2], 1.0]);
            att.extend_from_slice(&light.attenuation);
            let cone = if light.cutoff >= 180.0 {
                -2.0
            } else {
                light.cutoff.to_radians().cos()
            };
            spot.extend_from_slice(&[cone, light.exponent]);
        } else {
            continue;
        }
        dir.extend_from_slice(&light.dir);
        amb.extend_from_slice(&light.ambient);
        dif.extend_from_slice(&light.diffuse);
        spec.extend_from_slice(&light.specular);
    }
    let count = pos.len() / 4;
    let global = if scene.nlight > 0 { 0.0 } else { 0.3 };
    unsafe {
        if count > 0 {
            gl.uniform_4_f32_slice(p.light_pos.as_ref(), &pos);
            gl.uniform_3_f32_slice(p.light_dir.as_ref(), &dir);
            gl.uniform_3_f32_slice(p.light_ambient.as_ref(), &amb);
            gl.uniform_3_f32_slice(p.light_diffuse.as_ref(), &dif);
            gl.uniform_3_f32_slice(p.light_specular.as_ref(), &spec);
            gl.uniform_3_f32_slice(p.light_att.as_ref(), &att);
            gl.uniform_2_f32_slice(p.light_spot.as_ref(), &spot);
        }
        gl.uniform_3_f32_slice(p.global_ambient.as_ref(), &[global; 3]);
    }
}

/// Linear fog from the model's `visual/map` and `visual/rgba`, when the scene asks for it.
unsafe fn set_fog(gl: &glow::Context, p: &Program, model: &MjModel, on: bool) {
    let extent = model.stat().extent as f32;
    let map = &model.vis().map;
    let colour = model.vis().rgba.fog;
    unsafe {
        gl.uniform_1_i32(p.fog.as_ref(), on as i32);
        gl.uniform_2_f32_slice(
            p.fog_range.as_ref(),
            &[map.fogstart * extent, map.fogend * extent],
        );
        gl.uniform_3_f32_slice(p.fog_colour.as_ref(), &[colour[0], colour[1], colour[2]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_geom_is_outside_the_spot_lights_only_when_its_sphere_misses_every_cone() {
        // Two headlights at the car's front, looking along +x, with a 28° cutoff.
        let cones = SpotCones(vec![
            (Vec3::new(2.0, 0.65, 0.65), Vec3::X, 28f32.to_radians()),
            (Vec3::new(2.0, -0.65, 0.65), Vec3::X, 28f32.to_radians()),
        ]);
        // Straight ahead, behind the car, beside it at 90°.
        assert!(!cones.all_miss([30.0, 0.0, 0.0], 1.0));
        assert!(cones.all_miss([-30.0, 0.0, 0.0], 1.0));
        assert!(cones.all_miss([2.0, 30.0, 0.0], 1.0));
        // 35° off the axis: outside with a small sphere, lit once the sphere reaches the cone.
        let off = Vec3::new(35f32.to_radians().cos(), 35f32.to_radians().sin(), 0.0) * 20.0;
        let at = |v: Vec3| (v + Vec3::new(2.0, -0.65, 0.65)).to_array();
        assert!(cones.all_miss(at(off), 0.5));
        assert!(!cones.all_miss(at(off), 3.0));
        // Within the margin of the cutoff counts as lit.
        let edge = Vec3::new(28.5f32.to_radians().cos(), 28.5f32.to_radians().sin(), 0.0) * 20.0;
        assert!(!cones.all_miss(at(edge), 0.01));
        // A sphere around a light's apex is lit whatever its size.
        assert!(!cones.all_miss([2.0, 0.65, 0.65], 0.1));
        // With no spot lights at all, every geom misses.
        assert!(SpotCones(Vec::new()).all_miss([0.0; 3], 1.0));
        assert_eq!(
            without_spots(&[LightKind::Directional, LightKind::Spot, LightKind::Spot]),
            [LightKind::Directional, LightKind::Off, LightKind::Off]
        );
    }
}
