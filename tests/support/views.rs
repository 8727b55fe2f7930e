//! Two renderings of the same view compared object by object: which pixels name another
//! object, how far each object's pixel count moves, depth and colour differences; and the
//! views they are made at: poses facing a town's first stop sign and along two lanes, with
//! people and cyclists placed in sight.

#![allow(dead_code)]

use mujoco_rs::prelude::*;
use rco::render::{CameraFrame, ObjectTable};
use rco::sim::Simulation;
use rco::town::{ActorPool, LaneKind, Town};

/// A pixel's object named as in both towns: a tree trunk's shape as its look mesh.
pub fn object_name(table: &ObjectTable, id: i32) -> String {
    usize::try_from(id)
        .ok()
        .and_then(|i| table.object(i))
        .map_or_else(
            || "sky".to_owned(),
            |o| o.name.trim_end_matches("_collision").to_owned(),
        )
}

/// How two renderings of the same view differ.
#[derive(Debug, Default)]
pub struct Difference {
    /// Pixels whose object differs.
    pub object_pixels: usize,
    /// The largest difference of one object's pixel count, and the object.
    pub worst_object: (i64, String),
    /// The object counts compared.
    pub objects: usize,
    /// Pixels whose depth differs by more than the tolerance compared with.
    pub depth_pixels: usize,
    /// Pixels with a colour channel more than 24 levels apart.
    pub colour_pixels: usize,
    /// Mean absolute colour difference over all channels.
    pub mean_colour: f64,
}

pub fn compare(
    (a, a_table): (&CameraFrame, &ObjectTable),
    (b, b_table): (&CameraFrame, &ObjectTable),
    depth_tolerance_m: f32,
) -> Difference {
    let mut d = Difference::default();
    let mut counts: std::collections::BTreeMap<String, (i64, i64)> = Default::default();
    for (&ia, &ib) in a.segmentation.iter().zip(&b.segmentation) {
        let (na, nb) = (object_name(a_table, ia), object_name(b_table, ib));
        if na != nb {
            d.object_pixels += 1;
        }
        counts.entry(na).or_default().0 += 1;
        counts.entry(nb).or_default().1 += 1;
    }
    d.objects = counts.len();
    for (name, (ca, cb)) in counts {
        if (ca - cb).abs() > d.worst_object.0 {
            d.worst_object = ((ca - cb).abs(), name);
        }
    }
    d.depth_pixels = a
        .depth_m
        .iter()
        .zip(&b.depth_m)
        .filter(|(x, y)| (*x - *y).abs() > depth_tolerance_m)
        .count();
    let mut total = 0u64;
    for (pa, pb) in a.rgb.chunks_exact(3).zip(b.rgb.chunks_exact(3)) {
        let diffs = [0, 1, 2].map(|k| pa[k].abs_diff(pb[k]));
        total += diffs.iter().map(|&v| u64::from(v)).sum::<u64>();
        if diffs.iter().any(|&v| v > 24) {
            d.colour_pixels += 1;
        }
    }
    d.mean_colour = total as f64 / a.rgb.len() as f64;
    d
}

/// An ego pose (x, y, yaw).
pub struct Pose {
    pub ego: (f64, f64, f64),
}

/// Where people stand in the ego's frame: ahead, to the left (m), turned from its heading.
pub const PEOPLE_AHEAD_LEFT: [(f64, f64, f64); 6] = [
    (7.0, 1.5, 1.2),
    (11.0, -3.0, 0.0),
    (16.0, 3.5, 2.5),
    (24.0, -1.0, -1.0),
    (34.0, 4.0, 0.6),
    (9.0, -5.5, 3.0),
];

pub const BICYCLES_AHEAD_LEFT: [(f64, f64, f64); 2] = [(13.0, -2.0, 0.2), (20.0, 2.5, 1.6)];

/// The actors [`stage`] places: the people of [`PEOPLE_AHEAD_LEFT`] and the cyclists of
/// [`BICYCLES_AHEAD_LEFT`], no cars.
pub fn staged_actors() -> ActorPool {
    ActorPool {
        vehicles: 0,
        pedestrians: PEOPLE_AHEAD_LEFT.len(),
        bicycles: BICYCLES_AHEAD_LEFT.len(),
    }
}

/// Poses that look at the town's first stop sign (if any) and along two of its lanes.
pub fn poses(sim: &Simulation, town: &Town) -> Vec<Pose> {
    let model = sim.model();
    let mut out = Vec::new();
    if let Some(sign) = model.name_to_id(MjtObjBase::mjOBJ_BODY, "stop_sign_0") {
        let p = model.body_pos()[sign];
        let q = model.body_quat()[sign];
        // The sign's +x faces its traffic: stand 14 m out along it, 3 m to the traffic's left.
        let yaw_sign = 2.0 * q[3].atan2(q[0]);
        let heading = yaw_sign + std::f64::consts::PI;
        let (s, c) = heading.sin_cos();
        out.push(Pose {
            ego: (
                p[0] + 14.0 * yaw_sign.cos() - 3.0 * s,
                p[1] + 14.0 * yaw_sign.sin() + 3.0 * c,
                heading,
            ),
        });
    }
    let driving =
        town.network.lanes.iter().filter(|l| {
            l.kind == LaneKind::Driving && l.turn.is_none() && l.path.length_m() > 40.0
        });
    for lane in driving.step_by(9).take(2) {
        let (a, b) = (lane.path.point_at(5.0), lane.path.point_at(6.0));
        out.push(Pose {
            ego: (a[0], a[1], (b[1] - a[1]).atan2(b[0] - a[0])),
        });
    }
    out
}

/// Places the ego and the people of `pose`, and brings the state up to date.
pub fn stage(sim: &mut Simulation, pose: &Pose) {
    let (x, y, yaw) = pose.ego;
    sim.place_ego(x, y, yaw);
    let (s, c) = yaw.sin_cos();
    let at = |ahead: f64, left: f64| (x + ahead * c - left * s, y + ahead * s + left * c);
    let model = sim.model().clone();
    let mut place = |body: &str, (ahead, left, turn): (f64, f64, f64)| {
        let id = model
            .name_to_id(MjtObjBase::mjOBJ_BODY, body)
            .expect("the actor exists");
        let mocap = usize::try_from(model.body_mocapid()[id]).expect("a mocap body");
        let (px, py) = at(ahead, left);
        sim.set_mocap_pose(mocap, px, py, 0.0, yaw + turn);
    };
    for (i, spot) in PEOPLE_AHEAD_LEFT.iter().enumerate() {
        place(&format!("pedestrian_{i}"), *spot);
    }
    for (i, spot) in BICYCLES_AHEAD_LEFT.iter().enumerate() {
        place(&format!("bicycle_{i}"), *spot);
    }
    sim.data_mut().forward();
}
