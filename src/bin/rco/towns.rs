//! `rco towns`: the built-in towns with their lane km, junctions, signals, stop signs, roundabouts,
//! crosswalks and scenery.

#[derive(clap::Args, Debug)]
pub struct TownsArgs {
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Lists the towns.
pub fn towns(args: &TownsArgs) -> anyhow::Result<()> {
    let mut rows = Vec::new();
    for (name, _) in rco::town::BUILTIN_TOWNS {
        let t = rco::town::Town::load(name)?;
        let n = &t.network;
        rows.push(serde_json::json!({
            "name": name,
            "description": t.spec.description,
            "lane_km": (n.lane_length_m() / 100.0).round() / 10.0,
            "junctions": n.nodes.iter().filter(|x| x.arms.len() >= 3).count(),
            "signals": n.signals.len(),
            "stop_signs": n.stop_signs.len(),
            "roundabouts": (0..n.nodes.len()).filter(|&i| n.is_roundabout(i)).count(),
            "crosswalks": n.crosswalks.len(),
            "bike_lanes": n.lanes.iter().any(|l| l.kind == rco::town::LaneKind::Bike),
            "buildings": t.scenery.buildings.len(),
            "trees": t.scenery.trees.len(),
            "parked_cars": t.scenery.parked_cars.len(),
        }));
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    for r in &rows {
        println!(
            "{:10} {:5} km lanes, {} junctions ({} signals, {} stop signs, {} roundabouts), {} crosswalks, {} buildings, {} trees, {} parked cars",
            r["name"].as_str().unwrap_or(""),
            r["lane_km"],
            r["junctions"],
            r["signals"],
            r["stop_signs"],
            r["roundabouts"],
            r["crosswalks"],
            r["buildings"],
            r["trees"],
            r["parked_cars"]
        );
    }
    Ok(())
}
