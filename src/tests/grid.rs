//! The grid search the exact shortest path replaced, kept as its oracle: the tests check that
//! the exact length is never longer than the grid's, that the grid's is within its stated error
//! of it, and that the two agree on which worlds have a path but for the passages the grid
//! misses.
//!
//! The length is found on a grid of [`CELL`]-sized cells over the arena. A cell is free when a disc of
//! the robot's radius at its centre clears every wall and obstacle (exact distances to
//! circles, rectangles and convex polygons, in floating point: this is a report, not the
//! simulation). Dijkstra's algorithm moves between free cells in 16 directions (the 8
//! neighbours and the 8 knight moves), a move allowed only when the cells it passes are free
//! too, until it reaches a cell whose centre lies within `target_radius` of the target (as A*,
//! guided by the straight distance to the target, which finds the same length sooner).
//!
//! The error, stated: a path of 16 directions is at most 2.7% longer than the straight one it
//! stands for (the worst case is a direction halfway between two of them); the start and the
//! end cells, and corners that the cell centres see past, move it by at most about a cell's
//! diagonal each. So the length is within about 3% + 0.1 m of the exact one. A passage
//! narrower than the disc plus one cell may be missed.

use amnav_engine::model::paths::Frontier;
use amnav_engine::model::world::{Shape, World};
use std::collections::BinaryHeap;

/// The grid's cell side (m).
pub const CELL: f64 = 0.05;

/// The distance from `(x, y)` to a shape, 0 inside it.
fn distance(shape: &Shape, x: f64, y: f64) -> f64 {
    match shape {
        Shape::Circle { x: cx, y: cy, r } => ((x - cx).hypot(y - cy) - r).max(0.0),
        Shape::Rect {
            x_min,
            y_min,
            x_max,
            y_max,
        } => {
            let dx = (x_min - x).max(0.0).max(x - x_max);
            let dy = (y_min - y).max(0.0).max(y - y_max);
            dx.hypot(dy)
        }
        Shape::Polygon { points } => polygon_distance(points, x, y),
    }
}

/// The distance from a point to a convex polygon (either orientation), 0 inside.
fn polygon_distance(points: &[(f64, f64)], x: f64, y: f64) -> f64 {
    let n = points.len();
    let area2: f64 = (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    let mut inside = true;
    let mut best = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let cross = ex * (y - a.1) - ey * (x - a.0);
        if cross * area2.signum() < 0.0 {
            inside = false;
        }
        let len2 = ex * ex + ey * ey;
        let t = if len2 > 0.0 {
            (((x - a.0) * ex + (y - a.1) * ey) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((x - a.0 - t * ex).hypot(y - a.1 - t * ey));
    }
    if inside {
        0.0
    } else {
        best
    }
}

/// A move of the grid: (dx, dy), and the cells besides the destination that it passes.
type Move = (i32, i32, &'static [(i32, i32)]);

const MOVES: [Move; 16] = [
    (1, 0, &[]),
    (-1, 0, &[]),
    (0, 1, &[]),
    (0, -1, &[]),
    (1, 1, &[(1, 0), (0, 1)]),
    (1, -1, &[(1, 0), (0, -1)]),
    (-1, 1, &[(-1, 0), (0, 1)]),
    (-1, -1, &[(-1, 0), (0, -1)]),
    (2, 1, &[(1, 0), (1, 1)]),
    (2, -1, &[(1, 0), (1, -1)]),
    (-2, 1, &[(-1, 0), (-1, 1)]),
    (-2, -1, &[(-1, 0), (-1, -1)]),
    (1, 2, &[(0, 1), (1, 1)]),
    (-1, 2, &[(0, 1), (-1, 1)]),
    (1, -2, &[(0, -1), (1, -1)]),
    (-1, -2, &[(0, -1), (-1, -1)]),
];

/// The length (m) of the shortest path of a disc of `radius` from the world's start to within
/// `target_radius` of its target, or `None` when there is none on the grid.
pub fn grid_shortest_path(world: &World, radius: f64, target_radius: f64) -> Option<f64> {
    let (sx, sy) = (world.start.0, world.start.1);
    let (tx, ty) = world.target;
    if (sx - tx).hypot(sy - ty) <= target_radius {
        return Some(0.0);
    }
    let nx = (world.width / CELL).ceil().max(1.0) as usize;
    let ny = (world.height / CELL).ceil().max(1.0) as usize;
    let centre = |i: usize, j: usize| ((i as f64 + 0.5) * CELL, (j as f64 + 0.5) * CELL);
    // Free unless within `radius` of a wall or an obstacle: each shape marks only the cells of
    // its bounding box grown by the radius.
    let mut free = vec![true; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = centre(i, j);
            if x.min(y).min(world.width - x).min(world.height - y) <= radius {
                free[j * nx + i] = false;
            }
        }
    }
    for shape in &world.shapes {
        let (x0, y0, x1, y1) = shape.bounds();
        let span = |lo: f64, hi: f64, n: usize| {
            let a = ((lo - radius) / CELL - 0.5).floor().max(0.0) as usize;
            let b = (((hi + radius) / CELL - 0.5).ceil().max(0.0) as usize).min(n - 1);
            a..=b
        };
        for j in span(y0, y1, ny) {
            for i in span(x0, x1, nx) {
                let k = j * nx + i;
                if free[k] {
                    let (x, y) = centre(i, j);
                    free[k] = distance(shape, x, y) > radius;
                }
            }
        }
    }
    let cell_of = |x: f64, y: f64| {
        let i = ((x / CELL) as usize).min(nx - 1);
        let j = ((y / CELL) as usize).min(ny - 1);
        (i, j)
    };
    let (si, sj) = cell_of(sx, sy);
    let start = sj * nx + si;
    let mut dist = vec![f64::INFINITY; nx * ny];
    let mut heap = BinaryHeap::new();
    // The start point to its cell's centre, which may lie a little closer to an obstacle than
    // the start does: the cell counts as free.
    let (cx, cy) = centre(si, sj);
    dist[start] = (cx - sx).hypot(cy - sy);
    let ahead = |x: f64, y: f64| ((x - tx).hypot(y - ty) - target_radius).max(0.0);
    heap.push(Frontier {
        cost: dist[start] + ahead(cx, cy),
        node: start,
    });
    let at = |i: i32, j: i32| -> Option<usize> {
        (i >= 0 && j >= 0 && (i as usize) < nx && (j as usize) < ny)
            .then(|| j as usize * nx + i as usize)
    };
    let mut done = vec![false; nx * ny];
    while let Some(Frontier { node: cell, .. }) = heap.pop() {
        if done[cell] {
            continue;
        }
        done[cell] = true;
        let cost = dist[cell];
        let (i, j) = ((cell % nx) as i32, (cell / nx) as i32);
        let (x, y) = centre(i as usize, j as usize);
        if (x - tx).hypot(y - ty) <= target_radius {
            return Some(cost);
        }
        for (dx, dy, passed) in MOVES {
            let Some(next) = at(i + dx, j + dy) else {
                continue;
            };
            let clear = free[next]
                && passed
                    .iter()
                    .all(|&(px, py)| at(i + px, j + py).is_some_and(|c| free[c]));
            if !clear {
                continue;
            }
            let step = CELL * ((dx * dx + dy * dy) as f64).sqrt();
            if cost + step < dist[next] {
                dist[next] = cost + step;
                let (x, y) = centre(next % nx, next / nx);
                heap.push(Frontier {
                    cost: cost + step + ahead(x, y),
                    node: next,
                });
            }
        }
    }
    None
}
