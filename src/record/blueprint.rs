//! A [`Layout`] as the Rerun SDK's blueprint, sent with the recording so the viewer opens
//! an episode laid out for reading it.

use rerun::blueprint as bp;

use super::layout::{Container, Layout, Node, View};

/// The SDK blueprint of `layout`. The viewer adds no views of its own beside it.
pub fn blueprint_of(layout: &Layout) -> bp::Blueprint {
    let root = match (&layout.root, &layout.name) {
        (Node::Vertical(c), Some(name)) if c.name.is_none() => Node::Vertical(Container {
            name: Some(name.clone()),
            ..c.clone()
        }),
        (root, _) => root.clone(),
    };
    bp::Blueprint::new(container_like(&root))
        .with_auto_views(false)
        .with_auto_layout(false)
}

fn children(c: &Container) -> Vec<bp::ContainerLike> {
    c.contents.iter().map(container_like).collect()
}

/// Sets a view's origin and, when the layout names any, its queries.
macro_rules! view {
    ($ty:ty, $v:expr) => {{
        let v: &View = $v;
        let view = <$ty>::new(v.name.clone()).with_origin(v.origin.as_str());
        let view = if v.contents.is_empty() {
            view
        } else {
            view.with_contents(v.contents.iter().cloned())
        };
        bp::ContainerLike::from(view)
    }};
}

fn container_like(node: &Node) -> bp::ContainerLike {
    match node {
        Node::Vertical(c) => {
            let mut v = bp::Vertical::new(children(c));
            if !c.shares.is_empty() {
                v = v.with_row_shares(c.shares.clone());
            }
            if let Some(name) = &c.name {
                v = v.with_name(name.clone());
            }
            v.into()
        }
        Node::Horizontal(c) => {
            let mut h = bp::Horizontal::new(children(c));
            if !c.shares.is_empty() {
                h = h.with_column_shares(c.shares.clone());
            }
            if let Some(name) = &c.name {
                h = h.with_name(name.clone());
            }
            h.into()
        }
        Node::Grid(c) => {
            let mut g = bp::Grid::new(children(c));
            if !c.shares.is_empty() {
                g = g.with_column_shares(c.shares.clone());
            }
            if let Some(n) = c.columns {
                g = g.with_grid_columns(n);
            }
            if let Some(name) = &c.name {
                g = g.with_name(name.clone());
            }
            g.into()
        }
        Node::Tabs(c) => {
            let mut t = bp::Tabs::new(children(c));
            if let Some(name) = &c.name {
                t = t.with_name(name.clone());
            }
            t.into()
        }
        Node::Spatial2d(v) => view!(bp::Spatial2DView, v),
        Node::Spatial3d(v) => view!(bp::Spatial3DView, v),
        Node::TimeSeries(v) => view!(bp::TimeSeriesView, v),
        Node::TextLog(v) => view!(bp::TextLogView, v),
        Node::TextDocument(v) => view!(bp::TextDocumentView, v),
    }
}
