//! `rco export-mjcf`: a world's MJCF with the files it includes beside it, for stock MuJoCo
//! tools (`mujoco.MjModel.from_xml_path`, MuJoCo's viewer); re-loaded after writing.

use std::path::PathBuf;

use anyhow::Context as _;

use rco::kinds::atmosphere::{Atmosphere, Daylight, Weather};
use rco::stage::test_track;

#[derive(clap::Args, Debug)]
pub struct ExportMjcfArgs {
    /// The world: a built-in town (`rco towns`) or a town .toml, `test_track` or `proving_ground`.
    #[arg(long, default_value = "downtown")]
    town: String,
    /// Weather of the exported town.
    #[arg(long, value_enum, default_value_t = Weather::Clear)]
    weather: Weather,
    /// Daylight of the exported town.
    #[arg(long, value_enum, default_value_t = Daylight::Noon)]
    daylight: Daylight,
    /// The main MJCF file to write.
    #[arg(long)]
    out: PathBuf,
}

/// Writes the world and checks that it loads.
pub fn export_mjcf(args: &ExportMjcfArgs) -> anyhow::Result<()> {
    let town = args.town.as_str();
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        rco::files::check_output_dir(dir).context("--out")?;
    }
    let atmosphere = Atmosphere::new(args.weather, args.daylight);
    let source = match town {
        "test_track" => test_track::build(test_track::DRY_MU).source,
        "proving_ground" => rco::dynamics::proving_ground(),
        other => {
            // The town's own error says what is wrong: an unknown name, or where in the file.
            let town = rco::town::Town::load(other)?;
            town.compile(&atmosphere, rco::town::ActorPool::default(), 0)
        }
    };
    source
        .write_to(&args.out)
        .with_context(|| format!("exporting {town}"))?;
    source
        .load()
        .with_context(|| format!("re-loading the exported {town}"))?;
    println!("wrote {}", args.out.display());
    Ok(())
}
