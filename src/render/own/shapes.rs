//! The triangles of every shape the renderer draws, in the shape's own frame, tessellated as
//! MuJoCo's classic renderer does (`makeBuiltin`, `makePlane`, `mjr_uploadMesh` in its
//! `render_context.c`): unit boxes, spheres, half spheres, closed and open cylinders, the
//! haze ring, each plane geom's grid, and each mesh with MuJoCo's choice of normals. MuJoCo
//! draws quads; each is split into the triangles (0, 1, 2) and (0, 2, 3).

use std::f32::consts::PI;

use mujoco_rs::prelude::*;

/// One vertex as the renderer's buffers hold it.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Vertex {
    pub(super) pos: [f32; 3],
    pub(super) normal: [f32; 3],
    pub(super) uv: [f32; 2],
    /// The geom's slot in the material table (static batch); unused (0) elsewhere.
    pub(super) slot: f32,
    /// A vertex colour (the haze ring); unused elsewhere.
    pub(super) colour: [f32; 4],
}

/// Floats per vertex.
pub(super) const VERTEX_FLOATS: usize = 13;

/// A shape in the shared buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum ShapeKey {
    Box,
    Sphere,
    SphereTop,
    SphereBottom,
    Cylinder,
    CylinderOpen,
    Haze,
    /// The grid of the model's `n`-th plane geom (MuJoCo's plane id).
    Plane(usize),
    /// A mesh by id.
    Mesh(usize),
}

fn vertex(pos: [f32; 3], normal: [f32; 3]) -> Vertex {
    Vertex {
        pos,
        normal,
        ..Vertex::default()
    }
}

fn quad(out: &mut Vec<Vertex>, q: [Vertex; 4]) {
    out.extend_from_slice(&[q[0], q[1], q[3], q[1], q[2], q[3]]);
}

fn azimuth(j: i32, slices: i32) -> (f32, f32) {
    let az = 2.0 * PI * j as f32 / slices as f32;
    (az.cos(), az.sin())
}

/// MuJoCo's `setVertexSphere`: a point on the unit sphere centred at (0, 0, `offset`).
fn sphere_vertex(j: i32, slices: i32, el: f32, offset: f32) -> Vertex {
    let (c, s) = azimuth(j, slices);
    let p = [c * el.cos(), s * el.cos(), offset + el.sin()];
    vertex(p, [p[0], p[1], p[2] - offset])
}

/// A sphere (`stacks / 2` rings per half) or, with `half = Some(s)`, the half sphere centred
/// at z = s on the side of s with `stacks` rings.
fn sphere(out: &mut Vec<Vertex>, slices: i32, stacks: i32, half: Option<f32>) {
    let (rings, offset, sides) = match half {
        None => ((stacks / 2).max(1), 0.0, vec![-1.0f32, 1.0]),
        Some(s) => (stacks.max(1), s, vec![s]),
    };
    let h = rings as f32;
    for &s in &sides {
        let el1 = 0.5 * PI * s * (h - 1.0) / h;
        let apex = vertex([0.0, 0.0, offset + s], [0.0, 0.0, s]);
        for j in 0..slices {
            let v1 = sphere_vertex(j, slices, el1, offset);
            let v2 = sphere_vertex(j + 1, slices, el1, offset);
            if s > 0.0 {
                out.extend_from_slice(&[v1, v2, apex]);
            } else {
                out.extend_from_slice(&[apex, v2, v1]);
            }
        }
    }
    for &s in &sides {
        for i in 0..rings - 1 {
            let el1 = 0.5 * PI * s * i as f32 / h;
            let el2 = 0.5 * PI * s * (i + 1) as f32 / h;
            for j in 0..slices {
                let v1 = sphere_vertex(j, slices, el1, offset);
                let v2 = sphere_vertex(j + 1, slices, el1, offset);
                let v3 = sphere_vertex(j + 1, slices, el2, offset);
                let v4 = sphere_vertex(j, slices, el2, offset);
                if s > 0.0 {
                    quad(out, [v1, v2, v3, v4]);
                } else {
                    quad(out, [v4, v3, v2, v1]);
                }
            }
        }
    }
}

/// MuJoCo's `disk` at z = s, facing along s.
fn disk(out: &mut Vec<Vertex>, s: f32, slices: i32, rings: i32) {
    let n = [0.0, 0.0, if s == 0.0 { -1.0 } else { s }];
    let rings = rings.max(1);
    let at = |j: i32, r: f32| {
        let (c, sn) = azimuth(j, slices);
        vertex([c * r, sn * r, s], n)
    };
    let r1 = 1.0 / rings as f32;
    let centre = vertex([0.0, 0.0, s], n);
    for j in 0..slices {
        let (v1, v2) = (at(j, r1), at(j + 1, r1));
        if s > 0.0 {
            out.extend_from_slice(&[v1, v2, centre]);
        } else {
            out.extend_from_slice(&[centre, v2, v1]);
        }
    }
    for i in 0..rings - 1 {
        let r1 = (i + 1) as f32 / rings as f32;
        let r2 = (i + 2) as f32 / rings as f32;
        for j in 0..slices {
            let q = [at(j, r2), at(j + 1, r2), at(j + 1, r1), at(j, r1)];
            if s > 0.0 {
                quad(out, q);
            } else {
                quad(out, [q[3], q[2], q[1], q[0]]);
            }
        }
    }
}

/// MuJoCo's open `cylinder`: radius 1, z from −1 to 1.
fn cylinder_side(out: &mut Vec<Vertex>, slices: i32, stacks: i32) {
    let stacks = stacks.max(1);
    let at = |j: i32, h: f32| {
        let (c, s) = azimuth(j, slices);
        vertex([c, s, h], [c, s, 0.0])
    };
    for i in 0..stacks {
        let h1 = 2.0 * i as f32 / stacks as f32 - 1.0;
        let h2 = 2.0 * (i + 1) as f32 / stacks as f32 - 1.0;
        for j in 0..slices {
            quad(out, [at(j, h1), at(j + 1, h1), at(j + 1, h2), at(j, h2)]);
        }
    }
}

/// MuJoCo's box of half-size 1, `quads` × `quads` per face.
fn unit_box(out: &mut Vec<Vertex>, quads: i32) {
    let quads = quads.max(1);
    let d = 2.0 / quads as f32;
    for x in 0..quads {
        for y in 0..quads {
            let (a0, a1) = (d * x as f32 - 1.0, d * (x + 1) as f32 - 1.0);
            let (b0, b1) = (d * y as f32 - 1.0, d * (y + 1) as f32 - 1.0);
            let face = |n: [f32; 3], ps: [[f32; 3]; 4]| ps.map(|p| vertex(p, n));
            let faces = [
                face(
                    [0.0, 0.0, 1.0],
                    [[a0, b0, 1.0], [a1, b0, 1.0], [a1, b1, 1.0], [a0, b1, 1.0]],
                ),
                face(
                    [0.0, 0.0, -1.0],
                    [
                        [a0, b1, -1.0],
                        [a1, b1, -1.0],
                        [a1, b0, -1.0],
                        [a0, b0, -1.0],
                    ],
                ),
                face(
                    [1.0, 0.0, 0.0],
                    [[1.0, a0, b0], [1.0, a1, b0], [1.0, a1, b1], [1.0, a0, b1]],
                ),
                face(
                    [-1.0, 0.0, 0.0],
                    [
                        [-1.0, a0, b1],
                        [-1.0, a1, b1],
                        [-1.0, a1, b0],
                        [-1.0, a0, b0],
                    ],
                ),
                face(
                    [0.0, -1.0, 0.0],
                    [
                        [a0, -1.0, b0],
                        [a1, -1.0, b0],
                        [a1, -1.0, b1],
                        [a0, -1.0, b1],
                    ],
                ),
                face(
                    [0.0, 1.0, 0.0],
                    [[a0, 1.0, b1], [a1, 1.0, b1], [a1, 1.0, b0], [a0, 1.0, b0]],
                ),
            ];
            for f in faces {
                quad(out, f);
            }
        }
    }
}

/// MuJoCo's haze ring (`haze`): transparent at its foot and top, opaque between.
fn haze(out: &mut Vec<Vertex>, slices: i32, r: f32, rgb: [f32; 3]) {
    let alpha = 1.0f32.atan2(r);
    let beta = 0.75 * PI - alpha;
    let h = 0.5f32.sqrt() * r * alpha.sin() / beta.sin();
    let at = |j: i32, z: f32, a: f32| {
        let (c, s) = azimuth(j, slices);
        let k = 1.0 - r * (1.0 - z);
        Vertex {
            pos: [c * k, s * k, z],
            normal: [0.0, 0.0, 1.0],
            colour: [rgb[0], rgb[1], rgb[2], a],
            ..Vertex::default()
        }
    };
    for (i, (z1, z2)) in [(0.0, h), (h, 1.0)].into_iter().enumerate() {
        let (c1, c2) = (
            if i == 1 { 1.0 } else { 0.0 },
            if i == 0 { 1.0 } else { 0.0 },
        );
        for j in 0..slices {
            quad(
                out,
                [
                    at(j, z1, c1),
                    at(j + 1, z1, c1),
                    at(j + 1, z2, c2),
                    at(j, z2, c2),
                ],
            );
        }
    }
}

/// The grid lines of one axis of a plane geom (MuJoCo's `makePlane`).
fn plane_grid(size: f64, spacing: f64, texrepeat: Option<f32>, zfar: f64) -> Vec<f32> {
    const MAX_LINES: f64 = 200.0;
    if size > 0.0 {
        let half = spacing.max(size / (MAX_LINES - 2.0));
        let mut n = (size / half.max(1e-15)).floor() as i64;
        n -= n % 2;
        let pad = size - n as f64 * half;
        let n = n + 2;
        let mut grid = vec![0.0f32; n as usize + 1];
        for x in 0..n {
            let (left, right) = if x == 0 {
                (-size, -size + pad)
            } else {
                let left = -size + pad + (x - 1) as f64 * 2.0 * half;
                (left, left + if x == n - 1 { pad } else { 2.0 * half })
            };
            grid[x as usize] = left as f32;
            grid[x as usize + 1] = left.max(right) as f32;
        }
        grid
    } else {
        let s = match texrepeat {
            Some(t) if t > 0.0 => 2.0 / f64::from(t),
            _ => 2.1 * zfar / 198.0,
        };
        let d = (2.1 * zfar + 2.0 * s) / MAX_LINES;
        (0..=200)
            .map(|x| (d * x as f64 - d * 100.0) as f32)
            .collect()
    }
}

/// Grid cells per side of a plane's block (culled on its own).
const PLANE_BLOCK_CELLS: usize = 4;

/// A square of a plane's grid, culled on its own: where its triangles lie among the plane's
/// (vertex offset and count, three per triangle) and a sphere around them in the plane's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PlaneBlock {
    pub(super) first: usize,
    pub(super) count: usize,
    pub(super) centre: [f32; 3],
    pub(super) radius: f32,
}

/// The grid's cells as quads, block by block (the cells of a plane are coplanar and do not
/// overlap, so their order changes no pixel), and the blocks.
fn plane(out: &mut Vec<Vertex>, gx: &[f32], gy: &[f32]) -> Vec<PlaneBlock> {
    let n = [0.0, 0.0, 1.0];
    let (nx, ny) = (gx.len().saturating_sub(1), gy.len().saturating_sub(1));
    let mut blocks = Vec::new();
    for bx in (0..nx).step_by(PLANE_BLOCK_CELLS) {
        for by in (0..ny).step_by(PLANE_BLOCK_CELLS) {
            let first = out.len();
            let (x1, y1) = (
                (bx + PLANE_BLOCK_CELLS).min(nx),
                (by + PLANE_BLOCK_CELLS).min(ny),
            );
            for x in bx..x1 {
                for y in by..y1 {
                    quad(
                        out,
                        [
                            vertex([gx[x], gy[y], 0.0], n),
                            vertex([gx[x + 1], gy[y], 0.0], n),
                            vertex([gx[x + 1], gy[y + 1], 0.0], n),
                            vertex([gx[x], gy[y + 1], 0.0], n),
                        ],
                    );
                }
            }
            let (lo, hi) = ([gx[bx], gy[by]], [gx[x1], gy[y1]]);
            let half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])];
            blocks.push(PlaneBlock {
                first,
                count: out.len() - first,
                centre: [lo[0] + half[0], lo[1] + half[1], 0.0],
                radius: half[0].hypot(half[1]),
            });
        }
    }
    blocks
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// A mesh's triangles with MuJoCo's normals: the vertex normal unless it is more than about
/// 37° from the face's (cosine below 0.8), then the face normal.
fn mesh(out: &mut Vec<Vertex>, model: &MjModel, id: usize) {
    let (Some(&vadr), Some(&nadr), Some(&fadr), Some(&fnum)) = (
        model.mesh_vertadr().get(id),
        model.mesh_normaladr().get(id),
        model.mesh_faceadr().get(id),
        model.mesh_facenum().get(id),
    ) else {
        return;
    };
    let (verts, normals) = (model.mesh_vert(), model.mesh_normal());
    let (faces, face_normals) = (model.mesh_face(), model.mesh_facenormal());
    for f in fadr as usize..(fadr + fnum) as usize {
        let (Some(face), Some(fnorm)) = (faces.get(f), face_normals.get(f)) else {
            return;
        };
        let v = face.map(|k| verts.get((k + vadr) as usize).copied().unwrap_or_default());
        let n = fnorm.map(|k| {
            normals
                .get((k + nadr) as usize)
                .copied()
                .unwrap_or_default()
        });
        let (e1, e2) = (sub(v[1], v[0]), sub(v[2], v[0]));
        let c = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let len = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let face_normal = if len < 1e-10 {
            [0.0, 0.0, 1.0]
        } else {
            c.map(|x| x / len)
        };
        for k in 0..3 {
            let d = n[k][0] * face_normal[0] + n[k][1] * face_normal[1] + n[k][2] * face_normal[2];
            out.push(vertex(v[k], if d < 0.8 { face_normal } else { n[k] }));
        }
    }
}

/// The triangles of `key` for `model` (the model as drawn: its `visual/quality`).
pub(super) fn triangles(model: &MjModel, key: ShapeKey) -> Vec<Vertex> {
    let q = &model.vis().quality;
    let (slices, stacks) = (q.numslices.max(3), q.numstacks.max(2));
    let mut out = Vec::new();
    match key {
        ShapeKey::Box => unit_box(&mut out, q.numquads),
        ShapeKey::Sphere => sphere(&mut out, slices, stacks, None),
        ShapeKey::SphereTop => sphere(&mut out, slices, stacks / 2, Some(1.0)),
        ShapeKey::SphereBottom => sphere(&mut out, slices, stacks / 2, Some(-1.0)),
        ShapeKey::Cylinder => {
            disk(&mut out, -1.0, slices, stacks / 2);
            cylinder_side(&mut out, slices, stacks);
            disk(&mut out, 1.0, slices, stacks / 2);
        }
        ShapeKey::CylinderOpen => cylinder_side(&mut out, slices, stacks),
        ShapeKey::Haze => {
            let map = &model.vis().map;
            let rgba = model.vis().rgba.haze;
            haze(&mut out, slices, map.haze, [rgba[0], rgba[1], rgba[2]]);
        }
        ShapeKey::Plane(p) => {
            plane_of(&mut out, model, p);
        }
        ShapeKey::Mesh(id) => mesh(&mut out, model, id),
    }
    out
}

/// The model geom that is its `p`-th plane, if any.
pub(super) fn plane_geom(model: &MjModel, p: usize) -> Option<usize> {
    model
        .geom_type()
        .iter()
        .enumerate()
        .filter(|(_, t)| MjtGeom::from(**t) == MjtGeom::mjGEOM_PLANE)
        .nth(p)
        .map(|(g, _)| g)
}

/// The blocks of the `p`-th plane's grid, in the order of its triangles.
pub(super) fn plane_blocks(model: &MjModel, p: usize) -> Vec<PlaneBlock> {
    plane_of(&mut Vec::new(), model, p)
}

fn plane_of(out: &mut Vec<Vertex>, model: &MjModel, p: usize) -> Vec<PlaneBlock> {
    let Some(g) = plane_geom(model, p) else {
        return Vec::new();
    };
    let size = model.geom_size()[g];
    let matid = model.geom_matid()[g];
    let repeat = usize::try_from(matid)
        .ok()
        .and_then(|m| model.mat_texrepeat().get(m).copied());
    let zfar = f64::from(model.vis().map.zfar) * model.stat().extent;
    let gx = plane_grid(size[0], size[2], repeat.map(|r| r[0]), zfar);
    let gy = plane_grid(size[1], size[2], repeat.map(|r| r[1]), zfar);
    plane(out, &gx, &gy)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(key: ShapeKey, slices: i32, stacks: i32, quads: i32) -> usize {
        let mut out = Vec::new();
        match key {
            ShapeKey::Box => unit_box(&mut out, quads),
            ShapeKey::Sphere => sphere(&mut out, slices, stacks, None),
            ShapeKey::Cylinder => {
                disk(&mut out, -1.0, slices, stacks / 2);
                cylinder_side(&mut out, slices, stacks);
                disk(&mut out, 1.0, slices, stacks / 2);
            }
            _ => unreachable!(),
        }
        out.len() / 3
    }

    #[test]
    fn builtin_shapes_have_mujocos_triangle_counts() {
        // The counts `render::triangles` holds MuJoCo's renderer to: a box of single quads is
        // 12 triangles, 4×4 quads 192; a 28-slice, 16-stack cylinder 1736.
        assert_eq!(count(ShapeKey::Box, 28, 16, 1), 12);
        assert_eq!(count(ShapeKey::Box, 28, 16, 4), 192);
        assert_eq!(count(ShapeKey::Cylinder, 28, 16, 1), 1736);
        // A sphere: 2 caps of 28 triangles and 2 × 7 rings of 28 quads.
        assert_eq!(count(ShapeKey::Sphere, 28, 16, 1), 2 * 28 + 2 * 7 * 28 * 2);
    }

    #[test]
    fn faces_wind_counter_clockwise_seen_from_outside() {
        let mut out = Vec::new();
        unit_box(&mut out, 1);
        sphere(&mut out, 12, 8, None);
        for t in out.chunks_exact(3) {
            let (e1, e2) = (sub(t[1].pos, t[0].pos), sub(t[2].pos, t[0].pos));
            let c = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let centre: Vec<f32> = (0..3)
                .map(|k| t.iter().map(|v| v.pos[k]).sum::<f32>())
                .collect();
            let outward = c[0] * centre[0] + c[1] * centre[1] + c[2] * centre[2];
            assert!(outward > 0.0, "{t:?}");
        }
    }

    #[test]
    fn a_finite_plane_grid_spans_the_plane_with_even_cells() {
        let g = plane_grid(1500.0, 50.0, None, 500.0);
        assert_eq!(g.first().copied(), Some(-1500.0));
        assert_eq!(g.last().copied(), Some(1500.0));
        assert!(g.windows(2).all(|w| w[1] >= w[0]));
        // 1500 / 50 = 30 cells of 100 m, plus two empty edge cells.
        assert_eq!(g.len(), 33);
    }

    #[test]
    fn a_planes_blocks_hold_every_cell_once_each_inside_its_sphere() {
        let g = plane_grid(1500.0, 50.0, None, 500.0);
        let mut out = Vec::new();
        let blocks = plane(&mut out, &g, &g);
        // 32 × 32 cells in 8 × 8 blocks of 4 × 4, two triangles a cell, in order.
        assert_eq!(out.len(), 32 * 32 * 6);
        assert_eq!(blocks.len(), 64);
        let mut next = 0;
        for b in &blocks {
            assert_eq!(b.first, next);
            assert_eq!(b.count, 4 * 4 * 6);
            next += b.count;
            for v in &out[b.first..b.first + b.count] {
                let d = (v.pos[0] - b.centre[0]).hypot(v.pos[1] - b.centre[1]);
                assert!(d <= b.radius * 1.0001, "{v:?} {b:?}");
            }
        }
        assert_eq!(next, out.len());
        // An odd grid leaves smaller blocks at its edges, still every cell once.
        let odd = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let mut out = Vec::new();
        let blocks = plane(&mut out, &odd, &odd);
        assert_eq!(out.len(), 5 * 5 * 6);
        assert_eq!(blocks.iter().map(|b| b.count).sum::<usize>(), out.len());
        assert_eq!(blocks.len(), 4);
    }
}
