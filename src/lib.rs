//! rco: the LLM-RCO driving testbed in MuJoCo.
//!
//! The modules stand on floors: each imports only modules on floors below it (the test
//! `tests/house_plan.rs` holds the crate to this table).
//!
//! | floor | module | owns |
//! |---|---|---|
//! | 0 | [`files`] | files written atomically (temporary file, then rename); output paths checked early |
//! | 0 | [`kinds`] | object classes with CARLA's palette; weather and daylight; range checks |
//! | 0 | [`vehicle`] | the ego sedan: the paper's action, tyre model, parameters, sensors |
//! | 0 | [`plot`] | charts as PNG: grouped bar charts in panels, an embedded font |
//! | 0 | [`memory`] | the C allocator told to keep freed memory (glibc's trim threshold) |
//! | 1 | [`control`] | lane paths, pure pursuit, speed control |
//! | 1 | [`sim`] | MJCF documents and meshes, the physics loop, determinism digests |
//! | 2 | [`render`] | headless EGL rendering of the cameras (RGB, segmentation, depth); the pinhole model |
//! | 2 | [`town`] | town files compiled into a lane network and MJCF |
//! | 3 | [`traffic`] | NPC vehicles, bicycles, pedestrians and traffic lights at run time |
//! | 3 | [`deficit`] | perception deficits painted into the frames |
//! | 4 | [`route`] | route files validated and planned on a town's lanes |
//! | 4 | [`perception`] | detections from the painted frames; the per-camera frame view |
//! | 5 | [`stage`] | run-time worlds: a route's town world with its scenarios, the test track |
//! | 6 | [`agent`] | the base agents (from detections) and the privileged expert; navigation |
//! | 6 | [`metrics`] | CARLA leaderboard scoring, the infraction monitor, the results file |
//! | 7 | [`mod@rco`] | LLM-RCO: hazard inference, motion planning, verifier, safety constraints |
//! | 7 | [`record`] | episodes recorded to Rerun |
//! | 7 | [`video`] | the three-view mosaic encoded to MP4 |
//! | 8 | [`llm`] | LLM backends over the OpenAI-compatible chat API, replay cache, ledger |
//! | 9 | [`closed_loop`] | `rco run`: one episode set up and run, its observers, its result |
//! | 9 | [`dynamics`] | the sedan driven through standard manoeuvres |
//! | 9 | [`episode`] | the foundation's drive on the test track |
//! | 9 | [`mod@bench`] | physics and rendering throughput |
//! | 9 | [`dataset`] | DriveLM-Deficit-style clips: the expert's drive, DriveLM-CARLA, exports |
//! | 10 | [`vlm_eval`] | the hazard-inference benchmark: three questions per clip, accuracy, cost |
//! | 10 | [`cli`] | the command-line flags that describe an episode, shared by `rco` and the Python extension |
//! | 10 | [`suite`] | `rco suite`: suite files, episodes, resumable sharded runs, the paper's tables, Slurm |

pub mod agent;
pub mod bench;
pub mod cli;
pub mod closed_loop;
pub mod control;
pub mod dataset;
pub mod deficit;
pub mod dynamics;
pub mod episode;
pub mod files;
pub mod kinds;
pub mod llm;
pub mod memory;
pub mod metrics;
pub mod perception;
pub mod plot;
pub mod rco;
pub mod record;
pub mod render;
pub mod route;
pub mod sim;
pub mod stage;
pub mod suite;
pub mod town;
pub mod traffic;
pub mod vehicle;
pub mod video;
pub mod vlm_eval;

pub use mujoco_rs;
