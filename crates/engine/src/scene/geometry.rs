//! Convex polygons for the scene's rigid bodies: corners to inward half-planes, depth inside,
//! on-edge tests (used by the validation and by the particle build).

/// One edge of a [`ConvexPolygon`]: start corner, unit direction (inside on its left), length.
type Edge = ((f64, f64), (f64, f64), f64);

/// A convex polygon with its edges as inward half-planes.
#[derive(Clone, Debug)]
pub struct ConvexPolygon {
    /// The edges, counter-clockwise.
    edges: Vec<Edge>,
    /// Bounding box, m.
    pub min: (f64, f64),
    /// Bounding box, m.
    pub max: (f64, f64),
}

impl ConvexPolygon {
    /// The polygon of `corners` in order (either sense); `None` if it is not convex or has a
    /// zero-length edge.
    pub fn new(corners: &[(f64, f64)]) -> Option<Self> {
        let n = corners.len();
        if n < 3 {
            return None;
        }
        let area2: f64 = (0..n)
            .map(|k| {
                let (a, b) = (corners[k], corners[(k + 1) % n]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        let sense = area2.signum();
        if area2.abs() < 1e-15 {
            return None;
        }
        let mut edges = Vec::with_capacity(n);
        for k in 0..n {
            let (a, b, c) = (corners[k], corners[(k + 1) % n], corners[(k + 2) % n]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = dx.hypot(dy);
            if len < 1e-12 {
                return None;
            }
            let cross = dx * (c.1 - b.1) - dy * (c.0 - b.0);
            if cross * sense < -1e-12 {
                return None;
            }
            // Counter-clockwise order keeps the inside on the left.
            let (start, dir) = if sense > 0.0 { (a, (dx / len, dy / len)) } else { (b, (-dx / len, -dy / len)) };
            edges.push((start, dir, len));
        }
        let min = corners.iter().fold((f64::INFINITY, f64::INFINITY), |m, p| (m.0.min(p.0), m.1.min(p.1)));
        let max = corners.iter().fold((f64::NEG_INFINITY, f64::NEG_INFINITY), |m, p| (m.0.max(p.0), m.1.max(p.1)));
        Some(Self { edges, min, max })
    }

    /// Smallest distance of `(x, y)` inside the edges' lines, m: positive inside the polygon,
    /// negative outside.
    pub fn depth_inside(&self, x: f64, y: f64) -> f64 {
        self.edges.iter().map(|((ax, ay), (ux, uy), _)| ux * (y - ay) - uy * (x - ax)).fold(f64::INFINITY, f64::min)
    }

    /// Whether `(x, y)` is within `tol` of an edge segment.
    pub fn on_edge(&self, x: f64, y: f64, tol: f64) -> bool {
        self.edges.iter().any(|((ax, ay), (ux, uy), len)| {
            let along = ux * (x - ax) + uy * (y - ay);
            let across = ux * (y - ay) - uy * (x - ax);
            across.abs() < tol && along > -tol && along < len + tol
        })
    }
}
