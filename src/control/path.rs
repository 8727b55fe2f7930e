//! A lane path: a polyline with arc length, projection of a point onto it, and look-ahead.

/// A polyline of lane-centre points, optionally closed into a loop.
#[derive(Debug, Clone)]
pub struct LanePath {
    points: Vec<[f64; 2]>,
    /// Arc length at each point (m).
    s: Vec<f64>,
    closed: bool,
}

/// Where a point projects onto the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length of the foot point (m).
    pub s_m: f64,
    /// Signed lateral offset, left of the path positive (m).
    pub lateral_m: f64,
    /// Path heading at the foot point (rad).
    pub heading_rad: f64,
}

impl LanePath {
    /// A path through `points`. A closed path's last point should repeat its first.
    pub fn new(points: Vec<[f64; 2]>, closed: bool) -> Self {
        let mut s = Vec::with_capacity(points.len());
        let mut acc = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                let q = points[i - 1];
                acc += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            }
            s.push(acc);
        }
        Self { points, s, closed }
    }

    /// Total length (m).
    pub fn length_m(&self) -> f64 {
        self.s.last().copied().unwrap_or(0.0)
    }

    /// The path's points.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// Whether the path is a loop.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Projects `p` onto the path (nearest segment).
    pub fn project(&self, p: [f64; 2]) -> Option<Projection> {
        self.project_between(p, 0.0, f64::INFINITY)
    }

    /// Projects `p` onto the part of the path between arc lengths `from_s_m` and `to_s_m`:
    /// progress tracking on a route that passes the same place twice (a U-turn) searches a
    /// window around the last known position.
    pub fn project_between(&self, p: [f64; 2], from_s_m: f64, to_s_m: f64) -> Option<Projection> {
        let mut best: Option<(f64, Projection)> = None;
        for i in 0..self.points.len().saturating_sub(1) {
            if self.s[i + 1] < from_s_m || self.s[i] > to_s_m {
                continue;
            }
            let a = self.points[i];
            let b = self.points[i + 1];
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            if len2 <= 0.0 {
                continue;
            }
            let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
            let fx = a[0] + t * dx;
            let fy = a[1] + t * dy;
            let d2 = (p[0] - fx).powi(2) + (p[1] - fy).powi(2);
            if best.as_ref().is_none_or(|(bd, _)| d2 < *bd) {
                let len = len2.sqrt();
                // Signed distance to the foot point (left positive): beyond a segment's end
                // this is the distance to the end, not to the extended line.
                let cross = dx * (p[1] - a[1]) - dy * (p[0] - a[0]);
                let lateral = d2.sqrt().copysign(if cross == 0.0 { 1.0 } else { cross });
                best = Some((
                    d2,
                    Projection {
                        s_m: self.s[i] + t * len,
                        lateral_m: lateral,
                        heading_rad: dy.atan2(dx),
                    },
                ));
            }
        }
        best.map(|(_, p)| p)
    }

    /// The path moved sideways between arc lengths `from_s_m` and `to_s_m` by `offset(s)` (m,
    /// left positive), sampled every `step_m` there and as it was elsewhere: a lane change and
    /// back drawn over the centre line. `offset` should be zero at both ends.
    pub fn with_offset(
        &self,
        from_s_m: f64,
        to_s_m: f64,
        step_m: f64,
        offset: impl Fn(f64) -> f64,
    ) -> Self {
        let mut points: Vec<[f64; 2]> = self
            .points
            .iter()
            .zip(&self.s)
            .filter(|&(_, &s)| s < from_s_m)
            .map(|(p, _)| *p)
            .collect();
        let mut s = from_s_m.max(0.0);
        let end = to_s_m.min(self.length_m());
        while s <= end {
            let (a, b) = (self.point_at(s - 0.5), self.point_at(s + 0.5));
            let n = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-9);
            let left = [-(b[1] - a[1]) / n, (b[0] - a[0]) / n];
            let p = self.point_at(s);
            let o = offset(s);
            points.push([p[0] + left[0] * o, p[1] + left[1] * o]);
            s += step_m.max(0.05);
        }
        points.extend(
            self.points
                .iter()
                .zip(&self.s)
                .filter(|&(_, &s)| s > end)
                .map(|(p, _)| *p),
        );
        Self::new(points, self.closed)
    }

    /// The point at arc length `s_m` (wrapped on a loop, clamped otherwise).
    pub fn point_at(&self, s_m: f64) -> [f64; 2] {
        let len = self.length_m();
        if self.points.len() < 2 || len <= 0.0 {
            return self.points.first().copied().unwrap_or([0.0, 0.0]);
        }
        let s = if self.closed {
            s_m.rem_euclid(len)
        } else {
            s_m.clamp(0.0, len)
        };
        let i = match self.s.binary_search_by(|v| v.total_cmp(&s)) {
            Ok(i) => i.min(self.points.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.points.len() - 2),
        };
        self.between(i, s)
    }

    /// The point at arc length `s` on segment `i` (from point `i` to `i + 1`).
    fn between(&self, i: usize, s: f64) -> [f64; 2] {
        let seg = self.s[i + 1] - self.s[i];
        let t = if seg > 0.0 {
            (s - self.s[i]) / seg
        } else {
            0.0
        };
        let a = self.points[i];
        let b = self.points[i + 1];
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }

    /// A reader of points at arc lengths that mostly grow ([`PathCursor`]).
    pub fn cursor(&self) -> PathCursor<'_> {
        PathCursor { path: self, i: 0 }
    }
}

/// Points at arc lengths along one path, each exactly as [`LanePath::point_at`] gives it,
/// found by walking forward from the segment of the last one instead of searching the whole
/// path: the traffic samples every driver's path ahead every 2 m, every tick.
#[derive(Debug, Clone)]
pub struct PathCursor<'a> {
    path: &'a LanePath,
    /// The segment of the last point read.
    i: usize,
}

impl PathCursor<'_> {
    /// The point at arc length `s_m`, as [`LanePath::point_at`].
    pub fn point_at(&mut self, s_m: f64) -> [f64; 2] {
        let path = self.path;
        let n = path.points.len();
        if path.closed || n < 2 || !s_m.is_finite() || path.length_m() <= 0.0 {
            return path.point_at(s_m);
        }
        let s = s_m.clamp(0.0, path.length_m());
        if path.s[self.i] > s {
            self.i = 0;
        }
        // The last segment starting at or before `s`: the search's answer, but where `s`
        // equals an arc length that several points share (a segment too short to add to
        // it), where the search may take any of them, points less than a rounding apart.
        while self.i + 2 < n && path.s[self.i + 1] <= s {
            self.i += 1;
        }
        path.between(self.i, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cursor_reads_the_points_the_search_gives_bit_for_bit() {
        // A bend with a repeated point (a zero-length segment) and uneven segments.
        let bend = LanePath::new(
            vec![
                [0.0, 0.0],
                [3.3, 0.1],
                [3.3, 0.1],
                [7.0, 1.9],
                [9.1, 5.5],
                [9.4, 12.0],
            ],
            false,
        );
        let len = bend.length_m();
        let mut cursor = bend.cursor();
        // Forward every 0.37 m past both ends, then backwards, then at each point's own
        // arc length (where the search finds an exact match).
        let mut at: Vec<f64> = (-3..60).map(|k| f64::from(k) * 0.37).collect();
        at.extend([len, len + 1.0, 5.0, 0.0, -0.0, 2.0]);
        at.extend(bend.s.clone());
        for s in at {
            let (a, b) = (cursor.point_at(s), bend.point_at(s));
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "at {s}");
        }
        // A loop and a NaN are handed to the search.
        let ring = LanePath::new(vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 0.0]], true);
        let mut around = ring.cursor();
        for s in [1.0, 9.0, 14.5, 30.0] {
            assert_eq!(around.point_at(s), ring.point_at(s));
        }
        assert!(cursor.point_at(f64::NAN)[0].is_nan() && bend.point_at(f64::NAN)[0].is_nan());
        // A path of one point.
        let dot = LanePath::new(vec![[2.0, 3.0]], false);
        assert_eq!(dot.cursor().point_at(5.0), [2.0, 3.0]);
    }

    #[test]
    fn projection_on_a_straight_line() {
        let path = LanePath::new(vec![[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]], false);
        let p = path.project([12.0, 1.5]).unwrap();
        assert!((p.s_m - 12.0).abs() < 1e-12);
        assert!((p.lateral_m - 1.5).abs() < 1e-12);
        assert_eq!(path.point_at(15.0), [15.0, 0.0]);
        assert_eq!(path.point_at(99.0), [20.0, 0.0]);
        // Beyond the end, the lateral distance is the distance to the end point.
        let beyond = path.project([23.0, 4.0]).unwrap();
        assert!((beyond.lateral_m - 5.0).abs() < 1e-12 && (beyond.s_m - 20.0).abs() < 1e-12);
    }

    #[test]
    fn an_offset_stretch_moves_sideways_and_keeps_the_rest() {
        let path = LanePath::new(vec![[0.0, 0.0], [100.0, 0.0]], false);
        let moved = path.with_offset(20.0, 60.0, 1.0, |s| {
            if s > 30.0 && s < 50.0 { 3.0 } else { 0.0 }
        });
        let p = moved.project([40.0, 3.0]).unwrap();
        assert!(p.lateral_m.abs() < 1e-9, "{p:?}");
        assert_eq!(moved.point_at(0.0), [0.0, 0.0]);
        assert_eq!(moved.points().last(), Some(&[100.0, 0.0]));
        // A left offset on a path heading north moves it west.
        let north = LanePath::new(vec![[0.0, 0.0], [0.0, 100.0]], false);
        let moved = north.with_offset(10.0, 90.0, 1.0, |_| 2.0);
        assert!((moved.point_at(50.0)[0] + 2.0).abs() < 0.1);
    }

    #[test]
    fn loops_wrap() {
        let path = LanePath::new(
            vec![
                [0.0, 0.0],
                [10.0, 0.0],
                [10.0, 10.0],
                [0.0, 10.0],
                [0.0, 0.0],
            ],
            true,
        );
        assert!((path.length_m() - 40.0).abs() < 1e-12);
        assert_eq!(path.point_at(45.0), [5.0, 0.0]);
    }
}
