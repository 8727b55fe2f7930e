//! The renderer's GL buffers: every shape once in its own frame (drawn with a matrix per
//! geom), the static batch (the geoms that never move, baked into world coordinates, one
//! piece per geom culled on its own, a geom larger than a tile cut into a piece per tile,
//! and a piece per coarse twin of a mesh that has them when levels of detail are on), and the
//! material table the shader reads each geom's colour, material and object id from.

use std::collections::BTreeMap;

use rustc_hash::FxHashMap;

use glam::{Mat4, Vec3};
use glow::HasContext;
use mujoco_rs::mujoco_c::mjvGeom;
use mujoco_rs::prelude::*;

use super::geoms;
use super::shapes::{self, ShapeKey, VERTEX_FLOATS, Vertex};
use crate::render::RenderError;
use crate::render::lod::LevelsOfDetail;
use crate::render::objects::ObjectTable;

fn context_error(detail: String) -> RenderError {
    RenderError::Context { detail }
}

fn as_bytes(vertices: &[Vertex]) -> Vec<u8> {
    let mut out = Vec::with_capacity(vertices.len() * VERTEX_FLOATS * 4);
    for v in vertices {
        for x in v
            .pos
            .iter()
            .chain(&v.normal)
            .chain(&v.uv)
            .chain([&v.slot])
            .chain(&v.colour)
        {
            out.extend_from_slice(&x.to_ne_bytes());
        }
    }
    out
}

/// Vertices shared between triangles, and the triangles as indices into them.
#[derive(Debug, Default)]
pub(super) struct Indexed {
    vertices: Vec<Vertex>,
    indices: Vec<u32>,
    /// Each vertex held, by its floats' bits (Fx: the town's batch is some 10⁵ vertices,
    /// and SipHash was a tenth of the renderer's start).
    seen: FxHashMap<[u32; VERTEX_FLOATS], u32>,
}

impl Indexed {
    /// Appends triangles (three vertices each), sharing vertices equal to one already held
    /// (the shader then runs once for them).
    pub(super) fn extend(&mut self, triangles: &[Vertex]) {
        for v in triangles {
            let mut key = [0u32; VERTEX_FLOATS];
            let floats = v
                .pos
                .iter()
                .chain(&v.normal)
                .chain(&v.uv)
                .chain([&v.slot])
                .chain(&v.colour);
            for (k, x) in key.iter_mut().zip(floats) {
                *k = x.to_bits();
            }
            let next = self.vertices.len() as u32;
            let index = *self.seen.entry(key).or_insert(next);
            if index == next {
                self.vertices.push(*v);
            }
            self.indices.push(index);
        }
    }

    /// How many indices are held.
    pub(super) fn len(&self) -> usize {
        self.indices.len()
    }
}

/// A vertex array over one buffer of [`Vertex`]es and one of triangle indices.
pub(super) struct VertexBuffer {
    pub(super) vao: glow::VertexArray,
    vbo: glow::Buffer,
    ebo: glow::Buffer,
}

impl VertexBuffer {
    /// Uploads the vertices and indices and describes their layout.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn new(gl: &glow::Context, mesh: &Indexed) -> Result<Self, RenderError> {
        unsafe {
            let vao = gl.create_vertex_array().map_err(context_error)?;
            let vbo = gl.create_buffer().map_err(context_error)?;
            let ebo = gl.create_buffer().map_err(context_error)?;
            gl.bind_vertex_array(Some(vao));
            gl.bind_buffer(glow::ARRAY_BUFFER, Some(vbo));
            gl.buffer_data_u8_slice(
                glow::ARRAY_BUFFER,
                &as_bytes(&mesh.vertices),
                glow::STATIC_DRAW,
            );
            gl.bind_buffer(glow::ELEMENT_ARRAY_BUFFER, Some(ebo));
            let index_bytes: Vec<u8> = mesh.indices.iter().flat_map(|i| i.to_ne_bytes()).collect();
            gl.buffer_data_u8_slice(glow::ELEMENT_ARRAY_BUFFER, &index_bytes, glow::STATIC_DRAW);
            let stride = (VERTEX_FLOATS * 4) as i32;
            for (location, size, offset) in
                [(0, 3, 0), (1, 3, 12), (2, 2, 24), (3, 1, 32), (4, 4, 36)]
            {
                gl.enable_vertex_attrib_array(location);
                gl.vertex_attrib_pointer_f32(location, size, glow::FLOAT, false, stride, offset);
            }
            gl.bind_vertex_array(None);
            Ok(Self { vao, vbo, ebo })
        }
    }

    /// Frees the buffer.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn delete(&self, gl: &glow::Context) {
        unsafe {
            gl.delete_vertex_array(self.vao);
            gl.delete_buffer(self.vbo);
            gl.delete_buffer(self.ebo);
        }
    }
}

/// Every shape of the model in its own frame, and where each lies in the buffer.
pub(super) struct ShapeStore {
    pub(super) buffer: VertexBuffer,
    ranges: BTreeMap<ShapeKey, (i32, i32)>,
    /// By plane: its grid's blocks, their offsets made the buffer's.
    plane_blocks: BTreeMap<usize, Vec<shapes::PlaneBlock>>,
}

impl ShapeStore {
    /// The builtin shapes, every plane geom's grid and every mesh.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn new(gl: &glow::Context, model: &MjModel) -> Result<Self, RenderError> {
        let nplane = model
            .geom_type()
            .iter()
            .filter(|t| MjtGeom::from(**t) == MjtGeom::mjGEOM_PLANE)
            .count();
        let keys = [
            ShapeKey::Box,
            ShapeKey::Sphere,
            ShapeKey::SphereTop,
            ShapeKey::SphereBottom,
            ShapeKey::Cylinder,
            ShapeKey::CylinderOpen,
            ShapeKey::Haze,
        ]
        .into_iter()
        .chain((0..nplane).map(ShapeKey::Plane))
        .chain((0..model.nmesh() as usize).map(ShapeKey::Mesh));
        let mut all = Indexed::default();
        let mut ranges = BTreeMap::new();
        let mut plane_blocks = BTreeMap::new();
        for key in keys {
            let tris = shapes::triangles(model, key);
            let first = all.len();
            all.extend(&tris);
            ranges.insert(key, (first as i32, tris.len() as i32));
            if let ShapeKey::Plane(p) = key {
                let mut blocks = shapes::plane_blocks(model, p);
                for b in &mut blocks {
                    b.first += first;
                }
                plane_blocks.insert(p, blocks);
            }
        }
        Ok(Self {
            buffer: unsafe { VertexBuffer::new(gl, &all)? },
            ranges,
            plane_blocks,
        })
    }

    /// The blocks of plane `p`'s grid (empty for a plane drawn whole).
    pub(super) fn plane_blocks(&self, p: usize) -> &[shapes::PlaneBlock] {
        self.plane_blocks.get(&p).map_or(&[], Vec::as_slice)
    }

    /// Where a shape's indices lie: first index and count.
    pub(super) fn range(&self, key: ShapeKey) -> Option<(i32, i32)> {
        self.ranges.get(&key).copied().filter(|r| r.1 > 0)
    }
}

/// When a piece of the static batch is drawn (when in view).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Shows {
    /// Every frame.
    Always,
    /// When the scene draws model geom `geom` as mesh `mesh`: a mesh with coarse twins, and
    /// each twin, of which the levels of detail pick one per frame.
    AsMesh { geom: usize, mesh: usize },
}

/// One geom in the static batch (or one tile's share of a geom larger than a tile): its run
/// of indices, a sphere around them and when it is drawn.
#[derive(Debug, Clone, Copy)]
pub(super) struct Piece {
    pub(super) first: i32,
    pub(super) count: i32,
    pub(super) centre: [f32; 3],
    pub(super) radius: f32,
    pub(super) shows: Shows,
}

/// The geoms that never move, in world coordinates, neighbours near each other in the buffer.
pub(super) struct StaticBatch {
    pub(super) buffer: VertexBuffer,
    pub(super) pieces: Vec<Piece>,
    /// By model geom: whether the batch draws it.
    pub(super) batched: Vec<bool>,
    /// By model geom: the mesh a batched mesh with a coarse twin is drawn as unless the
    /// scene says otherwise; `None` for every other geom; empty with levels of detail off.
    twinned: Vec<Option<usize>>,
}

/// A geom's triangles in world coordinates and when they are drawn.
type BakedGeom = (Shows, Vec<Vertex>);

/// The side of the squares the batch's geoms are ordered by (m).
const TILE_M: f32 = 40.0;

impl StaticBatch {
    /// Bakes `geoms` (a scene of the model, every geom in it) where they never move, are
    /// opaque and untextured; with `twins` (levels of detail on), a batched mesh with
    /// coarse twins is baked as itself and as each twin.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn new(
        gl: &glow::Context,
        model: &MjModel,
        scene_geoms: &[mjvGeom],
        twins: Option<&LevelsOfDetail>,
    ) -> Result<Self, RenderError> {
        let mut batched = vec![false; model.ngeom() as usize];
        // Empty without levels of detail, so a frame does no work for them.
        let mut twinned = match twins {
            Some(_) => vec![None; model.ngeom() as usize],
            None => Vec::new(),
        };
        let mut by_tile: BTreeMap<(i64, i64), Vec<BakedGeom>> = BTreeMap::new();
        let mut shapes = ShapeTriangles::new(model);
        for geom in scene_geoms {
            let Some(g) = geoms::model_geom(geom) else {
                continue;
            };
            let bakeable = geom.rgba[3] >= 0.995
                && geom.type_ != MjtGeom::mjGEOM_PLANE as i32
                && geoms::texture_2d(model, geom).is_none()
                && geoms::never_moves(model, g);
            if !bakeable || geoms::parts(geom).is_empty() || batched.get(g).is_none_or(|&b| b) {
                continue;
            }
            batched[g] = true;
            let home = tile_of(geom.pos[0], geom.pos[1]);
            // A large geom's parts stay together where the whole geom was, in the model's
            // order: paint lies on the road at the same depth, and which of two draws wins a
            // tie must stay MuJoCo's (geom order).
            let mut add = |shows: Shows, vertices: Vec<Vertex>| {
                let tile = by_tile.entry(home).or_default();
                for part in split_into_tiles(vertices) {
                    tile.push((shows, part));
                }
            };
            match mesh_levels(geom, twins) {
                Some((near, coarser)) => {
                    twinned[g] = Some(near);
                    add(
                        Shows::AsMesh {
                            geom: g,
                            mesh: near,
                        },
                        shapes.baked(geom, g),
                    );
                    for mesh in coarser {
                        let mut coarse = geom.clone();
                        coarse.dataid = 2 * mesh as i32 + geom.dataid % 2;
                        add(Shows::AsMesh { geom: g, mesh }, shapes.baked(&coarse, g));
                    }
                }
                None => add(Shows::Always, shapes.baked(geom, g)),
            }
        }
        let mut all = Indexed::default();
        let mut pieces = Vec::new();
        for (shows, vertices) in by_tile.into_values().flatten() {
            let (lo, hi) = bounds(&vertices);
            pieces.push(Piece {
                first: all.len() as i32,
                count: vertices.len() as i32,
                centre: ((lo + hi) * 0.5).into(),
                radius: (hi - lo).length() * 0.5,
                shows,
            });
            all.extend(&vertices);
        }
        Ok(Self {
            buffer: unsafe { VertexBuffer::new(gl, &all)? },
            pieces,
            batched,
            twinned,
        })
    }

    /// By model geom, the mesh each batched mesh with a coarse twin is drawn as in `scene`
    /// (after the levels of detail chose); `None` for every other geom; empty without twins.
    pub(super) fn meshes_drawn(&self, scene: &[mjvGeom]) -> Vec<Option<usize>> {
        if self.twinned.is_empty() {
            return Vec::new();
        }
        let mut drawn = self.twinned.clone();
        for geom in scene {
            let Some(g) = geoms::model_geom(geom) else {
                continue;
            };
            if let (Some(slot @ Some(_)), Ok(id)) = (drawn.get_mut(g), usize::try_from(geom.dataid))
            {
                *slot = Some(id / 2);
            }
        }
        drawn
    }
}

/// Whether `piece` is drawn where the scene draws its twinned meshes as `drawn`
/// ([`StaticBatch::meshes_drawn`]).
pub(super) fn shown(piece: &Piece, drawn: &[Option<usize>]) -> bool {
    match piece.shows {
        Shows::Always => true,
        Shows::AsMesh { geom, mesh } => drawn.get(geom).copied().flatten() == Some(mesh),
    }
}

/// The corners of the box around the vertices.
fn bounds(vertices: &[Vertex]) -> (Vec3, Vec3) {
    vertices.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), v| (lo.min(Vec3::from(v.pos)), hi.max(Vec3::from(v.pos))),
    )
}

/// The square of the batch's order that a point lies in.
fn tile_of(x: f32, y: f32) -> (i64, i64) {
    ((x / TILE_M).floor() as i64, (y / TILE_M).floor() as i64)
}

/// A geom's triangles (three vertices each) in parts culled on their own. A geom that fits
/// in about one square stays whole; a larger one (a town's road surface or paint as one
/// mesh) is cut along the squares, each triangle going with its centroid's square, so that
/// the camera culls what lies behind it or out of sight instead of drawing the whole town's
/// every frame. Within a part the triangles keep their order.
fn split_into_tiles(vertices: Vec<Vertex>) -> Vec<Vec<Vertex>> {
    let (lo, hi) = bounds(&vertices);
    let extent = hi - lo;
    if vertices.len() < 3 || extent.x.max(extent.y) <= TILE_M {
        return vec![vertices];
    }
    let mut parts: BTreeMap<(i64, i64), Vec<Vertex>> = BTreeMap::new();
    for triangle in vertices.chunks_exact(3) {
        let centroid = triangle
            .iter()
            .fold(Vec3::ZERO, |sum, v| sum + Vec3::from(v.pos))
            / 3.0;
        parts
            .entry(tile_of(centroid.x, centroid.y))
            .or_default()
            .extend_from_slice(triangle);
    }
    parts.into_values().collect()
}

/// A mesh geom's mesh and its coarser twins (finest first), when `twins` has one for it.
fn mesh_levels(geom: &mjvGeom, twins: Option<&LevelsOfDetail>) -> Option<(usize, Vec<usize>)> {
    if geom.type_ != MjtGeom::mjGEOM_MESH as i32 {
        return None;
    }
    let near = usize::try_from(geom.dataid).ok()? / 2;
    let coarser: Vec<usize> = twins?.coarser_meshes(near).collect();
    (!coarser.is_empty()).then_some((near, coarser))
}

/// The model's shapes' triangles in their own frames, each tessellated once however many
/// geoms share it (a town's trees share two meshes).
struct ShapeTriangles<'a> {
    model: &'a MjModel,
    by_shape: FxHashMap<ShapeKey, Vec<Vertex>>,
}

impl<'a> ShapeTriangles<'a> {
    fn new(model: &'a MjModel) -> Self {
        Self {
            model,
            by_shape: FxHashMap::default(),
        }
    }

    /// Geom `geom` (model geom `slot`) in world coordinates.
    fn baked(&mut self, geom: &mjvGeom, slot: usize) -> Vec<Vertex> {
        let mut out = Vec::new();
        for (shape, m) in geoms::parts(geom) {
            let local = self
                .by_shape
                .entry(shape)
                .or_insert_with(|| shapes::triangles(self.model, shape));
            bake(&mut out, local, &m, slot);
        }
        out
    }
}

fn bake(out: &mut Vec<Vertex>, local: &[Vertex], m: &Mat4, slot: usize) {
    let normal = geoms::normal_matrix(m);
    for v in local {
        let p = m.transform_point3(Vec3::from(v.pos));
        let n = (normal * Vec3::from(v.normal)).normalize_or_zero();
        out.push(Vertex {
            pos: p.into(),
            normal: n.into(),
            slot: slot as f32,
            ..*v
        });
    }
}

/// Geoms per row of the material table.
const SLOTS_PER_ROW: usize = 1024;
/// Texels per geom: colour; emission, specular, shininess, object id + 1.
const TEXELS_PER_SLOT: usize = 2;

/// Each model geom's colour, material and object id, as the shader reads them.
pub(super) struct MaterialTable {
    texture: glow::Texture,
    data: Vec<f32>,
    rows: usize,
    /// Whether `data` holds values the texture does not yet (set by [`Self::set`]).
    changed: bool,
}

impl MaterialTable {
    /// A table for every geom of `model`, its object ids from `objects`.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn new(
        gl: &glow::Context,
        model: &MjModel,
        objects: &ObjectTable,
    ) -> Result<Self, RenderError> {
        let n = (model.ngeom() as usize).max(1);
        let rows = n.div_ceil(SLOTS_PER_ROW);
        let mut data = vec![0.0f32; rows * SLOTS_PER_ROW * TEXELS_PER_SLOT * 4];
        for g in 0..model.ngeom() as usize {
            let base = g * TEXELS_PER_SLOT * 4;
            data[base..base + 4].copy_from_slice(&[0.5, 0.5, 0.5, 1.0]);
            data[base + 7] = objects.object_of_geom(g).map_or(0.0, |o| o as f32 + 1.0);
        }
        unsafe {
            let texture = gl.create_texture().map_err(context_error)?;
            gl.active_texture(glow::TEXTURE0);
            gl.bind_texture(glow::TEXTURE_2D, Some(texture));
            for p in [glow::TEXTURE_MIN_FILTER, glow::TEXTURE_MAG_FILTER] {
                gl.tex_parameter_i32(glow::TEXTURE_2D, p, glow::NEAREST as i32);
            }
            gl.tex_image_2d(
                glow::TEXTURE_2D,
                0,
                glow::RGBA32F as i32,
                (SLOTS_PER_ROW * TEXELS_PER_SLOT) as i32,
                rows as i32,
                0,
                glow::RGBA,
                glow::FLOAT,
                glow::PixelUnpackData::Slice(None),
            );
            Ok(Self {
                texture,
                data,
                rows,
                changed: true,
            })
        }
    }

    /// Writes a scene geom's colour and material into its model geom's slot.
    pub(super) fn set(&mut self, geom: &mjvGeom) {
        let Some(g) = geoms::model_geom(geom) else {
            return;
        };
        let base = g * TEXELS_PER_SLOT * 4;
        if let Some(slot) = self.data.get_mut(base..base + 8) {
            let [r, g, b, a] = geom.rgba;
            let values = [
                r,
                g,
                b,
                a,
                geom.emission,
                geom.specular,
                geom.shininess * 128.0,
            ];
            // Bitwise, so that a NaN written once does not count as a change every frame.
            if slot[..7]
                .iter()
                .zip(&values)
                .any(|(old, new)| old.to_bits() != new.to_bits())
            {
                slot[..7].copy_from_slice(&values);
                self.changed = true;
            }
        }
    }

    /// Whether the table holds values not yet uploaded.
    pub(super) fn needs_upload(&self) -> bool {
        self.changed
    }

    /// Binds the table to texture unit 0.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn bind(&self, gl: &glow::Context) {
        unsafe {
            gl.active_texture(glow::TEXTURE0);
            gl.bind_texture(glow::TEXTURE_2D, Some(self.texture));
        }
    }

    /// Uploads the table (bound to texture unit 0) when a value changed since the last
    /// upload; most frames change none (a lamp switches a few times a minute).
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn upload(&mut self, gl: &glow::Context) {
        if !self.changed {
            return;
        }
        self.changed = false;
        let bytes: Vec<u8> = self.data.iter().flat_map(|x| x.to_ne_bytes()).collect();
        unsafe {
            self.bind(gl);
            gl.tex_sub_image_2d(
                glow::TEXTURE_2D,
                0,
                0,
                0,
                (SLOTS_PER_ROW * TEXELS_PER_SLOT) as i32,
                self.rows as i32,
                glow::RGBA,
                glow::FLOAT,
                glow::PixelUnpackData::Slice(Some(&bytes)),
            );
        }
    }

    /// Frees the texture.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn delete(&self, gl: &glow::Context) {
        unsafe { gl.delete_texture(self.texture) };
    }
}
