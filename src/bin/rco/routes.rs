//! `rco routes`: the built-in routes, or a benchmark's, or the route files of a directory,
//! each validated against its town, with what it exercises.

use anyhow::Context as _;

#[derive(clap::Args, Debug)]
pub struct RoutesArgs {
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// A benchmark's routes instead of the built-in ones (`bench36`).
    #[arg(long, conflicts_with = "dir")]
    benchmark: Option<String>,
    /// The route files (`*.toml`) of a directory instead.
    #[arg(long)]
    dir: Option<std::path::PathBuf>,
}

/// Lists the routes.
pub fn routes(args: &RoutesArgs) -> anyhow::Result<()> {
    let summaries: Vec<rco::route::RouteSummary> = match (&args.benchmark, &args.dir) {
        (Some(name), _) => rco::route::benchmark::load(name)?
            .iter()
            .map(|(r, t)| r.summary(t))
            .collect(),
        (None, Some(dir)) => directory(dir)?,
        (None, None) => rco::route::builtin_routes()?
            .iter()
            .map(|(r, t)| r.summary(t))
            .collect(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summaries)?);
        return Ok(());
    }
    for s in &summaries {
        let kinds: Vec<&str> = s.scenarios.iter().map(|k| k.label()).collect();
        let classes: Vec<String> = s
            .exercises
            .iter()
            .map(rco::dataset::questions::token)
            .collect();
        println!(
            "{:22} {:10} {:6.0} m  {:9} {:8} {:6}  {}  [{}]",
            s.id,
            s.town,
            s.length_m,
            s.weather.label(),
            s.daylight.label(),
            format!("{:?}", s.density).to_lowercase(),
            kinds.join(", "),
            classes.join(", ")
        );
    }
    Ok(())
}

/// Every `*.toml` route file of `dir` (a file with `waypoints`; town files beside them are
/// passed over), in name order, each loaded with its town.
fn directory(dir: &std::path::Path) -> anyhow::Result<Vec<rco::route::RouteSummary>> {
    let mut paths: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for p in paths {
        let Some(path) = p.to_str() else {
            anyhow::bail!("{}: the path is not UTF-8", p.display());
        };
        let text = std::fs::read_to_string(&p).with_context(|| format!("reading {path}"))?;
        let is_route = toml::from_str::<toml::Table>(&text)
            .map(|t| t.contains_key("waypoints"))
            .unwrap_or(true);
        if !is_route {
            continue;
        }
        let (route, town) = rco::route::Route::load(path)?;
        out.push(route.summary(&town));
    }
    Ok(out)
}
