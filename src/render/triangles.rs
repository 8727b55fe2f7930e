//! How many triangles a camera's draw sets up, by object class. On a software rasteriser the
//! calling thread transforms every vertex of every geom left after culling, whatever its size
//! on screen, so this is what a draw's cost grows with. MuJoCo's built-in shapes are counted
//! as its renderer tessellates them at the model's `visual/quality` (see `makeBuiltin` and
//! `makePlane` in MuJoCo's `render_context.c`), meshes by their faces.

use mujoco_rs::prelude::*;
use serde::ser::{Serialize, SerializeMap, Serializer};

use super::objects::ObjectTable;
use crate::kinds::ObjectClass;

/// Triangles by object class ([`ObjectClass::ALL`]'s order).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClassTriangles([u64; ObjectClass::ALL.len()]);

impl ClassTriangles {
    /// All classes together.
    pub fn total(&self) -> u64 {
        self.0.iter().sum()
    }

    /// One class's triangles.
    pub fn of(&self, class: ObjectClass) -> u64 {
        self.0[class.index()]
    }

    /// Adds another count to this one.
    pub fn add(&mut self, other: &ClassTriangles) {
        for (a, b) in self.0.iter_mut().zip(other.0) {
            *a += b;
        }
    }

    /// This count divided by `n` (rounded), e.g. per camera draw.
    pub fn per(&self, n: u64) -> ClassTriangles {
        let n = n.max(1);
        ClassTriangles(self.0.map(|v| (v + n / 2) / n))
    }
}

/// A map of class label to triangles (the classes with any), and `total`.
impl Serialize for ClassTriangles {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("total", &self.total())?;
        for class in ObjectClass::ALL {
            let n = self.of(class);
            if n > 0 {
                map.serialize_entry(class.label(), &n)?;
            }
        }
        map.end()
    }
}

/// Each model geom's triangles as drawn and its object's class, and each mesh's triangles
/// (a scene may draw a geom with another mesh: `super::lod`).
#[derive(Debug, Clone)]
pub(crate) struct TriangleTable {
    geoms: Vec<(u64, usize)>,
    meshes: Vec<u64>,
}

impl TriangleTable {
    /// The table of `render_model` (the model as the renderer draws it, with its
    /// tessellation), classes from `objects`.
    pub(crate) fn new(render_model: &MjModel, objects: &ObjectTable) -> Self {
        let quality = &render_model.vis().quality;
        let shapes = Tessellated {
            slices: quality.numslices.max(1) as u64,
            stacks: quality.numstacks.max(2) as u64,
            quads: quality.numquads.max(1) as u64,
        };
        let types = render_model.geom_type();
        let sizes = render_model.geom_size();
        let data_ids = render_model.geom_dataid();
        let faces = render_model.mesh_facenum();
        let geoms = (0..render_model.ngeom() as usize)
            .map(|g| {
                let triangles = match MjtGeom::from(types[g]) {
                    MjtGeom::mjGEOM_MESH => usize::try_from(data_ids[g])
                        .ok()
                        .and_then(|m| faces.get(m))
                        .map_or(0, |&f| f.max(0) as u64),
                    MjtGeom::mjGEOM_PLANE => plane_triangles(sizes[g]),
                    other => shapes.triangles(other),
                };
                let class = objects
                    .object_of_geom(g)
                    .and_then(|o| objects.object(o))
                    .map_or(ObjectClass::Prop, |o| o.class);
                (triangles, class.index())
            })
            .collect();
        let meshes = faces.iter().map(|&f| f.max(0) as u64).collect();
        Self { geoms, meshes }
    }

    /// The triangles of a scene's geoms (after culling), by class.
    pub(crate) fn count(&self, scene_geoms: &[MjvGeom]) -> ClassTriangles {
        let mut out = ClassTriangles::default();
        for g in scene_geoms {
            if g.objtype != MjtObj::mjOBJ_GEOM as i32 {
                continue;
            }
            if let Some(&(n, class)) = usize::try_from(g.objid)
                .ok()
                .and_then(|id| self.geoms.get(id))
            {
                // A mesh is counted as the scene draws it (2 × its id, plus 1 for a hull).
                let drawn = (g.type_ == MjtGeom::mjGEOM_MESH as i32)
                    .then(|| usize::try_from(g.dataid / 2).ok())
                    .flatten()
                    .and_then(|m| self.meshes.get(m).copied());
                out.0[class] += drawn.unwrap_or(n);
            }
        }
        out
    }
}

/// MuJoCo's tessellation of its built-in shapes.
struct Tessellated {
    slices: u64,
    stacks: u64,
    quads: u64,
}

impl Tessellated {
    /// Triangles of a built-in shape (a quad is two).
    fn triangles(&self, geom: MjtGeom) -> u64 {
        let (s, t, q) = (self.slices, self.stacks, self.quads);
        // A disk of `rings` rings: a fan and rings − 1 bands of quads.
        let disk = |rings: u64| s + 2 * s * rings.saturating_sub(1);
        // A half sphere of `rows` stacks: a fan at the pole and rows − 1 bands.
        let half_sphere = |rows: u64| s + 2 * s * rows.saturating_sub(1);
        match geom {
            MjtGeom::mjGEOM_SPHERE | MjtGeom::mjGEOM_ELLIPSOID => 2 * half_sphere(t / 2),
            MjtGeom::mjGEOM_CAPSULE => 2 * half_sphere(t / 2) + 2 * s * t,
            MjtGeom::mjGEOM_CYLINDER => 2 * disk(t / 2) + 2 * s * t,
            MjtGeom::mjGEOM_BOX => 12 * q * q,
            _ => 0,
        }
    }
}

/// Triangles of a finite plane's grid as MuJoCo builds it (at most 200 lines each way, even,
/// plus two padding cells); an infinite side has 200 cells.
fn plane_triangles(size: [f64; 3]) -> u64 {
    const MAX_GRID: f64 = 200.0;
    let cells = |half: f64| -> u64 {
        if half <= 0.0 {
            return MAX_GRID as u64;
        }
        let step = size[2].max(half / (MAX_GRID - 2.0));
        let n = (half / step.max(1e-15)).floor() as u64;
        n - n % 2 + 2
    };
    2 * cells(size[0]) * cells(size[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_shapes_count_as_mujoco_tessellates_them() {
        // MuJoCo's defaults: 28 slices, 16 stacks; boxes as the fast preset's single quads.
        let t = Tessellated {
            slices: 28,
            stacks: 16,
            quads: 1,
        };
        // A sphere: two pole fans of 28 and 2 × 7 bands of 28 quads.
        assert_eq!(t.triangles(MjtGeom::mjGEOM_SPHERE), 2 * 28 + 2 * 7 * 28 * 2);
        // A cylinder: 16 × 28 side quads and two caps of a fan and 7 rings of quads.
        assert_eq!(t.triangles(MjtGeom::mjGEOM_CYLINDER), 1736);
        assert_eq!(t.triangles(MjtGeom::mjGEOM_CAPSULE), 1736);
        assert_eq!(t.triangles(MjtGeom::mjGEOM_BOX), 12);
        let coarse = Tessellated { quads: 4, ..t };
        assert_eq!(coarse.triangles(MjtGeom::mjGEOM_BOX), 192);
    }

    #[test]
    fn a_plane_grid_is_counted_as_mujoco_builds_it() {
        // 1500 m half-sides on a 50 m grid (the towns' 100 m cells): 30 cells, plus 2.
        assert_eq!(plane_triangles([1500.0, 1500.0, 50.0]), 2 * 32 * 32);
        // A grid spacing finer than 200 lines allows is clamped to 200 lines.
        assert_eq!(plane_triangles([1500.0, 1500.0, 1.0]), 2 * 200 * 200);
        assert_eq!(plane_triangles([0.0, 10.0, 5.0]), 2 * 200 * 4);
    }

    #[test]
    fn class_counts_add_divide_and_serialise_by_label() {
        let mut a = ClassTriangles::default();
        a.0[ObjectClass::Pedestrian.index()] = 1904;
        a.0[ObjectClass::Vegetation.index()] = 100;
        let mut b = a;
        b.add(&a);
        assert_eq!(b.total(), 4008);
        assert_eq!(b.per(2), a);
        let json = serde_json::to_value(b).expect("serialises");
        assert_eq!(json["total"], 4008);
        assert_eq!(json["pedestrian"], 3808);
        assert!(json.get("vehicle").is_none(), "{json}");
    }
}
