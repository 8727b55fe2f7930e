//! Compiles a town (network, scenery, atmosphere, actor pool) into MJCF that stock MuJoCo
//! 3.17 loads: flat features as meshes (road, markings, bike lanes, sidewalks), buildings and
//! trees as world geoms, parked cars, traffic lights and stop signs as static bodies, and the
//! actors as mocap bodies with collision geometry. Names follow `kinds/classes.rs`.
//!
//! | file | writes |
//! |---|---|
//! | `header` | the document's head: options, visual settings from the atmosphere, materials, sun, ground |
//! | `roads` | road surfaces, bike lanes, sidewalks, turnaround bulbs, junction areas and corners |
//! | `markings` | centre lines, lane dividers, edge lines, stop lines, zebra crosswalks |
//! | `scenery` | buildings, street trees, parked cars |
//! | `signals` | traffic lights and stop signs |
//! | `actors` | the pool of mocap actors waiting underground |

mod actors;
mod header;
mod markings;
mod roads;
mod scenery;
mod signals;

use std::fmt::Write as _;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::network::Network;
use super::scenery::Scenery;
use crate::kinds::atmosphere::Atmosphere;
use crate::sim::mjcf::MjcfSource;

/// How many mocap actors of each kind the world provides (inactive ones wait underground).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActorPool {
    /// NPC vehicles.
    pub vehicles: usize,
    /// Pedestrians.
    pub pedestrians: usize,
    /// Bicycles.
    pub bicycles: usize,
}

/// Where inactive actors wait (m, world z).
pub const HIDDEN_Z_M: f64 = -50.0;

/// Building materials.
pub(super) const BUILDING_MATERIALS: [(&str, [f64; 3]); 6] = [
    ("building_concrete", [0.62, 0.60, 0.56]),
    ("building_brick", [0.55, 0.30, 0.22]),
    ("building_glass", [0.35, 0.45, 0.55]),
    ("building_sand", [0.78, 0.70, 0.52]),
    ("building_white", [0.86, 0.86, 0.84]),
    ("building_slate", [0.40, 0.42, 0.46]),
];

/// Number of building materials, for the scenery generator.
pub const BUILDING_PALETTE: usize = BUILDING_MATERIALS.len();

pub(super) const CAR_COLOURS: [[f64; 3]; 8] = [
    [0.15, 0.30, 0.65],
    [0.85, 0.85, 0.85],
    [0.10, 0.10, 0.10],
    [0.55, 0.55, 0.58],
    [0.60, 0.10, 0.10],
    [0.15, 0.45, 0.25],
    [0.85, 0.65, 0.15],
    [0.35, 0.22, 0.15],
];

/// Names of a signal head's lamps (geom names), red, yellow, green.
pub fn lamp_geom_names(signal: usize, approach: usize) -> [String; 3] {
    ["red", "yellow", "green"].map(|c| format!("traffic_light_{signal}_{approach}_lamp_{c}"))
}

/// The colour and emission of lamp `colour` (0 red, 1 yellow, 2 green), lit or not.
pub fn lamp_look(colour: usize, lit: bool) -> ([f32; 3], f32) {
    match (colour, lit) {
        (0, true) => ([1.0, 0.08, 0.05], 1.0),
        (0, false) => ([0.18, 0.05, 0.05], 0.0),
        (1, true) => ([1.0, 0.75, 0.0], 1.0),
        (1, false) => ([0.18, 0.15, 0.05], 0.0),
        (_, true) => ([0.05, 1.0, 0.35], 1.0),
        (_, false) => ([0.05, 0.16, 0.08], 0.0),
    }
}

pub(super) fn rgb(c: [f64; 3]) -> String {
    format!("{:.3} {:.3} {:.3}", c[0], c[1], c[2])
}

/// Compiles the town into MJCF.
pub fn compile(
    name: &str,
    net: &Network,
    scenery: &Scenery,
    atmosphere: &Atmosphere,
    pool: ActorPool,
    seed: u64,
) -> MjcfSource {
    let mut xml = String::new();
    let mut assets = String::new();
    let mut custom = String::new();
    header::write(&mut xml, name, net, atmosphere);
    // Flat features as meshes.
    let (road, bike, sidewalk) = roads::surfaces(net);
    let (white, yellow) = markings::paint(net);
    for (mesh_name, mesh, material) in [
        ("road_surface", &road, "asphalt"),
        ("road_bike_lanes", &bike, "bike_paint"),
        ("marking_white", &white, "paint_white"),
        ("marking_yellow", &yellow, "paint_yellow"),
        ("sidewalk_surface", &sidewalk, "pavement"),
    ] {
        if mesh.is_empty() {
            continue;
        }
        assets.push_str(&mesh.to_mjcf_asset(mesh_name));
        assets.push('\n');
        let _ = writeln!(
            xml,
            r#"    <geom name="{mesh_name}" type="mesh" mesh="{mesh_name}" material="{material}" contype="0" conaffinity="0"/>"#
        );
    }
    // One stream of colours: the parked cars', then the pool's cars and clothes.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_ca75);
    scenery::write(&mut xml, &mut assets, &mut custom, scenery, &mut rng);
    signals::traffic_lights(&mut xml, &mut assets, &mut custom, net);
    signals::stop_signs(&mut xml, &mut assets, &mut custom, net);
    actors::write(&mut xml, &mut assets, &mut custom, pool, &mut rng);
    xml.push_str("  </worldbody>\n  <asset>\n");
    xml.push_str(&assets);
    xml.push_str("  </asset>\n");
    if !custom.is_empty() {
        xml.push_str("  <custom>\n");
        xml.push_str(&custom);
        xml.push_str("  </custom>\n");
    }
    xml.push_str("</mujoco>\n");
    MjcfSource::with_sedan(format!("town {name}"), xml)
}
