//! Viewer layouts: the declarative form of a Rerun blueprint that `viz/blueprint.toml` (the
//! built-in default) and user files are written in, parsed and checked here without the SDK.
//! The recorder turns a [`Layout`] into the SDK's blueprint and sends it with the recording.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The built-in layout's text.
pub const DEFAULT_LAYOUT_TOML: &str = include_str!("../../viz/blueprint.toml");

/// Which layout a recording carries.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayoutChoice {
    /// `viz/blueprint.toml`, built in.
    #[default]
    Builtin,
    /// A layout file.
    File(PathBuf),
    /// None: the viewer lays the recording out by itself.
    None,
}

impl LayoutChoice {
    /// From a command-line value: `builtin`, `none`, or a file path.
    pub fn parse(text: &str) -> Self {
        match text {
            "builtin" | "default" => Self::Builtin,
            "none" => Self::None,
            path => Self::File(PathBuf::from(path)),
        }
    }

    /// The layout chosen, loaded and checked; `None` for [`LayoutChoice::None`].
    ///
    /// # Errors
    /// [`LayoutError`] for an unreadable or invalid file.
    pub fn load(&self) -> Result<Option<Layout>, LayoutError> {
        match self {
            Self::Builtin => {
                Layout::parse(DEFAULT_LAYOUT_TOML, Path::new("viz/blueprint.toml")).map(Some)
            }
            Self::File(path) => Layout::load(path).map(Some),
            Self::None => Ok(None),
        }
    }
}

/// A layout: a name and a tree of containers and views.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Shown in the viewer's blueprint panel.
    #[serde(default)]
    pub name: Option<String>,
    /// The root container (or a single view).
    pub root: Node,
}

/// A container or a view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Node {
    /// Entries stacked top to bottom.
    Vertical(Container),
    /// Entries side by side.
    Horizontal(Container),
    /// Entries in a grid.
    Grid(Container),
    /// Entries as tabs.
    Tabs(Container),
    /// Images and 2-D boxes.
    Spatial2d(View),
    /// The 3-D world.
    Spatial3d(View),
    /// Scalars over time.
    TimeSeries(View),
    /// Text log entries.
    TextLog(View),
    /// One text document.
    TextDocument(View),
}

/// A container's entries and sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Container {
    /// Shown in the blueprint panel.
    #[serde(default)]
    pub name: Option<String>,
    /// Relative sizes of the entries (rows of `vertical`, columns of `horizontal` and
    /// `grid`); empty: equal.
    #[serde(default)]
    pub shares: Vec<f32>,
    /// Columns of a `grid` (default: the viewer chooses).
    #[serde(default)]
    pub columns: Option<u32>,
    /// The entries.
    pub contents: Vec<Node>,
}

/// A view of part of the recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct View {
    /// Title.
    pub name: String,
    /// The entity the view is rooted at.
    pub origin: String,
    /// Query expressions choosing what is shown; empty: everything under the origin.
    #[serde(default)]
    pub contents: Vec<String>,
}

/// Why a layout cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    /// The file could not be read.
    #[error("reading the layout {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not a layout.
    #[error("the layout {path} is not valid: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl Layout {
    /// Reads and checks a layout file.
    ///
    /// # Errors
    /// [`LayoutError`].
    pub fn load(path: &Path) -> Result<Self, LayoutError> {
        let text = std::fs::read_to_string(path).map_err(|source| LayoutError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks a layout; `path` names it in errors.
    ///
    /// # Errors
    /// [`LayoutError::Invalid`].
    pub fn parse(text: &str, path: &Path) -> Result<Self, LayoutError> {
        let invalid = |message: String| LayoutError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let layout: Layout = toml::from_str(text).map_err(|e| invalid(e.to_string()))?;
        layout.root.check("root").map_err(invalid)?;
        Ok(layout)
    }

    /// Every view, depth first.
    pub fn views(&self) -> Vec<&View> {
        let mut out = Vec::new();
        self.root.collect_views(&mut out);
        out
    }
}

impl Node {
    /// The container, if this is one.
    pub fn container(&self) -> Option<&Container> {
        match self {
            Self::Vertical(c) | Self::Horizontal(c) | Self::Grid(c) | Self::Tabs(c) => Some(c),
            _ => None,
        }
    }

    /// The view, if this is one.
    pub fn view(&self) -> Option<&View> {
        match self {
            Self::Spatial2d(v)
            | Self::Spatial3d(v)
            | Self::TimeSeries(v)
            | Self::TextLog(v)
            | Self::TextDocument(v) => Some(v),
            _ => None,
        }
    }

    fn check(&self, at: &str) -> Result<(), String> {
        if let Some(c) = self.container() {
            if c.contents.is_empty() {
                return Err(format!("{at}: a container with no contents"));
            }
            if !c.shares.is_empty() && c.shares.len() != c.contents.len() {
                return Err(format!(
                    "{at}: {} shares for {} entries",
                    c.shares.len(),
                    c.contents.len()
                ));
            }
            if let Some(s) = c.shares.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
                return Err(format!("{at}: share {s} is not a positive number"));
            }
            if c.columns == Some(0) {
                return Err(format!("{at}: a grid of 0 columns"));
            }
            for (i, n) in c.contents.iter().enumerate() {
                n.check(&format!("{at}.contents[{i}]"))?;
            }
        }
        if let Some(v) = self.view() {
            if v.name.trim().is_empty() {
                return Err(format!("{at}: a view needs a name"));
            }
            if v.origin.trim().is_empty() || v.origin.contains(char::is_whitespace) {
                return Err(format!(
                    "{at} ({}): origin {:?} is not an entity path",
                    v.name, v.origin
                ));
            }
            if let Some(q) = v.contents.iter().find(|q| !is_query(q)) {
                return Err(format!(
                    "{at} ({}): {q:?} is not a query (\"+ path\" or \"- path\")",
                    v.name
                ));
            }
        }
        Ok(())
    }

    fn collect_views<'a>(&'a self, out: &mut Vec<&'a View>) {
        if let Some(v) = self.view() {
            out.push(v);
        }
        if let Some(c) = self.container() {
            for n in &c.contents {
                n.collect_views(out);
            }
        }
    }
}

impl View {
    /// The entity paths the view's queries name, with `$origin` replaced and the `+`/`-`
    /// and a trailing `/**` removed; the origin itself when there are no queries.
    pub fn query_paths(&self) -> Vec<String> {
        if self.contents.is_empty() {
            return vec![self.origin.clone()];
        }
        self.contents
            .iter()
            .map(|q| {
                let path = q.trim_start_matches(['+', '-']).trim();
                let path = path.replace("$origin", &self.origin);
                path.trim_end_matches("/**")
                    .trim_start_matches('/')
                    .to_string()
            })
            .collect()
    }
}

/// A Rerun query expression: `+ path` or `- path` (the sign may be left out).
fn is_query(q: &str) -> bool {
    let path = q.trim().trim_start_matches(['+', '-']).trim();
    !path.is_empty() && !path.contains(char::is_whitespace)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Layout, LayoutError> {
        Layout::parse(text, Path::new("test.toml"))
    }

    #[test]
    fn the_builtin_layout_has_the_three_cameras_on_top_and_the_logs() {
        let layout = LayoutChoice::Builtin
            .load()
            .expect("valid")
            .expect("a layout");
        let top = layout.root.container().expect("a container");
        assert!(matches!(layout.root, Node::Vertical(_)));
        let cameras: Vec<&str> = top.contents[0]
            .container()
            .expect("a row")
            .contents
            .iter()
            .filter_map(|n| match n {
                Node::Spatial2d(v) => Some(v.origin.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(
            cameras,
            [
                "world/cameras/left",
                "world/cameras/front",
                "world/cameras/right"
            ]
        );
        let views = layout.views();
        assert!(views.iter().any(|v| v.origin == "world"));
        assert!(views.iter().any(|v| v.origin == "events/llm"));
        assert!(
            views
                .iter()
                .any(|v| v.query_paths().contains(&"plots/speed_mps".to_string()))
        );
        let front = views
            .iter()
            .find(|v| v.name == "front camera")
            .expect("front");
        assert_eq!(
            front.query_paths(),
            [
                "world/cameras/front/rgb",
                "world/cameras/front/detections",
                "world/cameras/front/deficits"
            ]
        );
    }

    #[test]
    fn bad_layouts_say_what_is_wrong() {
        let cases = [
            (
                "root = { kind = \"vertical\", contents = [] }",
                "no contents",
            ),
            (
                "root = { kind = \"horizontal\", shares = [1.0], contents = [{ kind = \"text_log\", name = \"a\", origin = \"events\" }, { kind = \"text_log\", name = \"b\", origin = \"events\" }] }",
                "1 shares for 2 entries",
            ),
            (
                "root = { kind = \"spatial3d\", name = \"w\", origin = \"the world\" }",
                "not an entity path",
            ),
            (
                "root = { kind = \"spatial3d\", name = \"w\", origin = \"world\", contents = [\"+ \"] }",
                "not a query",
            ),
            (
                "root = { kind = \"pie_chart\", name = \"p\", origin = \"x\" }",
                "unknown variant",
            ),
            (
                "root = { kind = \"text_log\", name = \"l\", origin = \"events\", colour = \"red\" }",
                "unknown field",
            ),
            ("root = 3", "invalid type"),
        ];
        for (text, want) in cases {
            let err = parse(text).expect_err(text).to_string();
            assert!(err.contains(want), "{text}: {err}");
            assert!(err.contains("test.toml"), "{err}");
        }
        let missing = LayoutChoice::File("/nonexistent/layout.toml".into())
            .load()
            .expect_err("no file");
        assert!(missing.to_string().contains("/nonexistent/layout.toml"));
    }

    #[test]
    fn choices_parse_from_the_command_line() {
        assert_eq!(LayoutChoice::parse("builtin"), LayoutChoice::Builtin);
        assert_eq!(LayoutChoice::parse("none"), LayoutChoice::None);
        assert_eq!(
            LayoutChoice::parse("my.toml"),
            LayoutChoice::File("my.toml".into())
        );
        assert!(
            LayoutChoice::None
                .load()
                .expect("nothing to load")
                .is_none()
        );
    }
}
