//! Towns: the declarative town files of `worlds/towns/`, their road network and lane graph,
//! seeded scenery, and their compilation into MJCF.

pub mod arc;
pub mod compile;
pub mod limits;
pub mod network;
pub mod resolve;
pub mod scenery;
pub mod spec;

use std::path::Path;

pub use compile::ActorPool;
pub use network::{EndControl, Lane, LaneKind, LightState, Network, Turn};
pub use spec::{Control, TownSpec, TownSpecError};

use crate::kinds::atmosphere::Atmosphere;
use crate::sim::MjcfSource;

/// The towns that ship with rco, embedded so the binary runs from anywhere.
pub const BUILTIN_TOWNS: [(&str, &str); 7] = [
    ("downtown", include_str!("../../worlds/towns/downtown.toml")),
    ("suburb", include_str!("../../worlds/towns/suburb.toml")),
    ("arterial", include_str!("../../worlds/towns/arterial.toml")),
    ("hillside", include_str!("../../worlds/towns/hillside.toml")),
    (
        "expressway",
        include_str!("../../worlds/towns/expressway.toml"),
    ),
    ("oldtown", include_str!("../../worlds/towns/oldtown.toml")),
    ("meadow", include_str!("../../worlds/towns/meadow.toml")),
];

/// A loaded town: its spec, network and scenery.
#[derive(Debug, Clone)]
pub struct Town {
    /// Where it came from (a path or `builtin:<name>`).
    pub origin: String,
    /// The file.
    pub spec: TownSpec,
    /// Roads, lanes, control.
    pub network: Network,
    /// Buildings, trees, parked cars.
    pub scenery: scenery::Scenery,
}

impl Town {
    /// Loads a town by built-in name, or from a `.toml` path.
    ///
    /// # Errors
    /// [`TownSpecError`] naming the file.
    pub fn load(name_or_path: &str) -> Result<Self, TownSpecError> {
        if let Some((name, text)) = BUILTIN_TOWNS.iter().find(|(n, _)| *n == name_or_path) {
            return Self::from_text(&format!("worlds/towns/{name}.toml"), text);
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(path).map_err(|source| TownSpecError::Io {
                path: path.display().to_string(),
                source,
            })?;
            return Self::from_text(&path.display().to_string(), &text);
        }
        let known: Vec<&str> = BUILTIN_TOWNS.iter().map(|(n, _)| *n).collect();
        Err(TownSpecError::Invalid {
            path: name_or_path.to_owned(),
            message: format!(
                "no such town (built in: {}; or give a path to a .toml file)",
                known.join(", ")
            ),
        })
    }

    /// Parses and builds a town from its file's text.
    ///
    /// # Errors
    /// [`TownSpecError`] naming `origin`.
    pub fn from_text(origin: &str, text: &str) -> Result<Self, TownSpecError> {
        let spec = TownSpec::parse(origin, text)?;
        let invalid = |message: String| TownSpecError::Invalid {
            path: origin.to_owned(),
            message,
        };
        // Numbers and sizes first: nothing is allocated or looped over from an unchecked one.
        spec.check_limits().map_err(invalid)?;
        let (nodes, roads) = spec.resolve(origin)?;
        limits::check_road_lengths(roads.iter().map(|road| {
            let (a, b) = (&nodes[road.from], &nodes[road.to]);
            let l = ((a.at[0] - b.at[0]).powi(2) + (a.at[1] - b.at[1]).powi(2)).sqrt();
            (format!("{}-{}", a.id, b.id), l)
        }))
        .map_err(invalid)?;
        let network = Network::build(nodes, roads, spec.lane_width_m);
        let scenery = scenery::generate(&network, &spec.scenery, compile::BUILDING_PALETTE);
        Ok(Self {
            origin: origin.to_owned(),
            spec,
            network,
            scenery,
        })
    }

    /// The town's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Compiles the town with an atmosphere and an actor pool into MJCF.
    pub fn compile(&self, atmosphere: &Atmosphere, pool: ActorPool, seed: u64) -> MjcfSource {
        compile::compile(
            &self.spec.name,
            &self.network,
            &self.scenery,
            atmosphere,
            pool,
            seed,
        )
    }
}
