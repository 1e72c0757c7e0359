//! Cells that overlap without sharing a face.
//!
//! The walk goes from a cell into the one across the face it leaves by, so
//! a cell that overlaps another without sharing a face with it is walked
//! through, or not, depending on where the ray entered: the image is the
//! walk's, not the mesh's. [`Scene::new`](crate::traverse::Scene::new)
//! refuses folds (two cells on the same side of a face they share) by
//! itself; this finds every other overlap.
//!
//! **Definition.** Two cells overlap when a ball of radius `r` fits inside
//! both: `r` is 2⁻²⁰ of the mesh's size (8 to 16 f32 steps: what the walk,
//! in f32, resolves) plus 2⁻²⁰ of its largest coordinate when every
//! coordinate is an f32 (what a point stored in f32 may be off by: a
//! hanging point far from the origin is a few f32 steps off the face it
//! lies on), 2⁻⁴⁸ of it otherwise. Cells that only touch (a shared face,
//! edge or point, a point of one on a face of the other) have no such
//! ball, nor does a cell thinner than `2r`.
//!
//! **Where to look.** Overlaps show at their rim: where the set of points
//! inside two or more cells ends, some cell ends without a neighbor to take
//! over (across a shared face one cell ends and its neighbor, on the other
//! side since folds are refused, begins; the count is kept). So a mesh
//! with an overlap has a cell C with a boundary face G and another cell B
//! whose interiors meet beside G, and the test needs only the pairs of a
//! boundary face's cell with the cells whose bounding boxes meet the
//! face's: a few per boundary face, not a few dozen per cell. (A ring of
//! cells winding twice around an edge, or two copies of a mesh, have
//! their rims on boundary faces as well.) Every overlap whose cells at its
//! rim share a ball of radius `r` is found.
//!
//! **Method.**
//! 1. Boundary faces go into a uniform grid (the power of two below the
//!    lesser of the median face's and the median cell's side), by their
//!    bounding boxes; each cell B looks up the grid cells
//!    its box covers, and a pair (face G of cell C, cell B) is taken once,
//!    in the grid cell holding the low corner of the intersection of B's
//!    and G's boxes.
//! 2. Cells that cannot hold a ball of radius `r` (inradius 3·volume /
//!    surface below `r`) are left out, as are pairs whose boxes, shrunk by
//!    `r`, do not meet (a common ball's center lies in both).
//! 3. Separating axis test (Gottschalk, Lin & Manocha 1996, for convex
//!    polyhedra: the 4 + 4 face normals and the 36 cross products of an
//!    edge of each). An axis `u` along which the two cells' projections
//!    overlap by less than `2r·|u|` proves no common ball of radius `r`
//!    (one would project into both over `2r·|u|`), whatever `u`'s
//!    rounding; the linear program below runs only for pairs that overlap
//!    by more along every axis.
//! 4. A pair no axis separates is decided exactly as defined: the largest
//!    ball inside both (the Chebyshev center of their 8 half-spaces, the
//!    linear program max s subject to uᵢ·x + s ≤ eᵢ with unit normals uᵢ,
//!    solved at its vertices: 70 choices of 4 of the 8 planes).
//!
//! Points are taken relative to the low corner of the points the cells use,
//! where the differences of nearby points far from the origin are exact.
//! The grid is coarsened until it holds at most 8 entries a face and a
//! cell, and each cell's box covers at most 27 of its cells on average
//! (see [`Grid::new`]); a mesh whose cells' boxes
//! still meet the faces' in more than [`MAX_PAIRS_PER_CELL`] pairs a cell
//! (cells fanned around one point, none sharing a face: each pair's boxes
//! meet there) is not tested (`Overlap::Unchecked`) rather than taking
//! quadratic time.

use crate::camera::{cross, dot, pow2_floor, sub, V3};
use crate::traverse::FACE_VERTS as FACES;
use rayon::prelude::*;

/// Pairs of bounding boxes tested, on average per cell, beyond which the
/// test gives up (with 2²⁰ more for small meshes).
pub const MAX_PAIRS_PER_CELL: usize = 64;

/// Edges of a tetrahedron, by vertex.
const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// What [`find`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Overlap {
    /// No two cells overlap.
    None,
    /// Cells `a < b` overlap: a ball of radius `radius` (in the units of the
    /// points given) fits inside both.
    Cells { a: usize, b: usize, radius: f64 },
    /// Too many candidate pairs: not tested.
    Unchecked { pairs: usize },
}

/// The ball radius of the definition, for the cells `tets` over `points`
/// within `bounds` (their low and high corners).
pub(crate) fn radius(points: &[V3], tets: &[[u32; 4]], bounds: [V3; 2]) -> f64 {
    let size = (0..3)
        .map(|k| bounds[1][k] - bounds[0][k])
        .fold(0.0, f64::max);
    let max_abs = bounds.iter().flatten().fold(0.0f64, |m, &x| m.max(x.abs()));
    let used = || tets.iter().flatten().map(|&v| points[v as usize]);
    let single = used().flatten().all(|x| x as f32 as f64 == x);
    let rounding = if single {
        2f64.powi(-20)
    } else {
        2f64.powi(-48)
    };
    size * 2f64.powi(-20) + max_abs * rounding
}

/// An overlapping pair, the one of the lowest-numbered cell that overlaps
/// a boundary face's cell (so the same whatever the number of threads),
/// or none: `boundary` the (cell, face) pairs without a
/// neighbor, `extent` the low and high corners of the points the cells
/// use; `points`, `extent` and `r` in one unit.
// (Not inlined, so that profiles show its cost as its own.)
#[inline(never)]
pub(crate) fn find(
    points: &[V3],
    tets: &[[u32; 4]],
    boundary: &[(u32, u8)],
    extent: [V3; 2],
    r: f64,
) -> Overlap {
    let lo = extent[0];
    let corners = |c: usize| tets[c].map(|v| sub(points[v as usize], lo));
    let shrunk = |b: [V3; 2]| [b[0].map(|x| x + r), b[1].map(|x| x - r)];
    // The boundary faces of cells that can hold a ball of radius r: the
    // face's box (widened by r, for rounding), the cell's shrunk box.
    let faces: Vec<Face> = boundary
        .iter()
        .filter_map(|&(c, f)| {
            let q = corners(c as usize);
            (inradius(&q) >= r).then(|| {
                let tri = FACES[f as usize].map(|v| q[v]);
                let [lo, hi] = bounds(&tri);
                Face {
                    cell: c,
                    bbox: [lo.map(|x| x - r), hi.map(|x| x + r)],
                    cell_box: shrunk(bounds(&q)),
                }
            })
        })
        .collect();
    if faces.is_empty() {
        return Overlap::None;
    }
    let cell_box = |c: usize| bounds(&corners(c));
    let hi = sub(extent[1], lo);
    let grid = Grid::new(&faces, hi, tets.len(), cell_box);
    // The candidates of each cell (the entries of the grid cells its box
    // covers), counted before any is tested, so the test gives up, or
    // not, whatever the number of threads: from a summed-volume table of
    // the grid's list lengths, in eight lookups a cell.
    let table = grid.summed();
    let counts: Vec<u64> = (0..tets.len())
        .into_par_iter()
        .map(|b| grid.entries_covered(&table, &cell_box(b)))
        .collect();
    let pairs = counts.iter().fold(0u64, |s, &n| s.saturating_add(n));
    drop(table);
    if pairs > (MAX_PAIRS_PER_CELL * tets.len() + (1 << 20)) as u64 {
        return Overlap::Unchecked {
            pairs: pairs as usize,
        };
    }
    let todo: Vec<u32> = (0..tets.len() as u32)
        .filter(|&b| counts[b as usize] > 0)
        .collect();
    drop(counts);
    let found = todo.par_iter().find_map_first(|&b| {
        let b = b as usize;
        let qb = corners(b);
        if inradius(&qb) < r {
            return None;
        }
        let bb = bounds(&qb);
        let sb = shrunk(bb);
        let mut hit = None;
        grid.for_covered(&bb, |g| {
            for &i in grid.list(g) {
                let face = &faces[i as usize];
                let c = face.cell as usize;
                if hit.is_some() || c == b || !meet(&bb, &face.bbox) || !meet(&sb, &face.cell_box) {
                    continue;
                }
                let corner: V3 = std::array::from_fn(|k| bb[0][k].max(face.bbox[0][k]));
                if grid.cell_of(corner) != g {
                    continue;
                }
                let qc = corners(c);
                if separated(&qc, &qb, r) {
                    continue;
                }
                let radius = common_ball(&qc, &qb);
                if radius >= r {
                    hit = Some(Overlap::Cells {
                        a: b.min(c),
                        b: b.max(c),
                        radius,
                    });
                }
            }
        });
        hit
    });
    found.unwrap_or(Overlap::None)
}

/// A boundary face as the test sees it.
struct Face {
    cell: u32,
    /// The face's bounding box, widened by r.
    bbox: [V3; 2],
    /// Its cell's bounding box, shrunk by r.
    cell_box: [V3; 2],
}

/// Bounding box of finite points (comparisons, not `f64::min`, which
/// spends instructions on NaN).
fn bounds<const N: usize>(q: &[V3; N]) -> [V3; 2] {
    let (mut lo, mut hi) = (q[0], q[0]);
    for p in &q[1..] {
        for k in 0..3 {
            lo[k] = if p[k] < lo[k] { p[k] } else { lo[k] };
            hi[k] = if p[k] > hi[k] { p[k] } else { hi[k] };
        }
    }
    [lo, hi]
}

/// Whether two boxes meet (closed).
#[inline]
fn meet(x: &[V3; 2], y: &[V3; 2]) -> bool {
    (x[0][0] <= y[1][0])
        & (y[0][0] <= x[1][0])
        & (x[0][1] <= y[1][1])
        & (y[0][1] <= x[1][1])
        & (x[0][2] <= y[1][2])
        & (y[0][2] <= x[1][2])
}

/// 3·volume / surface area of the tetrahedron with corners `q` (0 for a
/// flat one or one whose products under- or overflow).
fn inradius(q: &[V3; 4]) -> f64 {
    let det = dot(sub(q[1], q[0]), cross(sub(q[2], q[0]), sub(q[3], q[0])));
    let area2: f64 = FACES
        .iter()
        .map(|f| {
            let n = cross(sub(q[f[1]], q[f[0]]), sub(q[f[2]], q[f[0]]));
            dot(n, n).sqrt()
        })
        .sum();
    let r = det.abs() / area2;
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// Whether some separating axis shows that no ball of radius `r` fits in
/// both tetrahedra.
fn separated(a: &[V3; 4], b: &[V3; 4], r: f64) -> bool {
    let normals = |q: &[V3; 4]| FACES.map(|f| cross(sub(q[f[1]], q[f[0]]), sub(q[f[2]], q[f[0]])));
    let edges = |q: &[V3; 4]| EDGES.map(|(i, j)| sub(q[j], q[i]));
    let apart = |u: V3| {
        let slack = 2.0 * r * dot(u, u).sqrt();
        if !(slack > 0.0 && slack.is_finite()) {
            return false;
        }
        let (mut alo, mut ahi, mut blo, mut bhi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for k in 0..4 {
            let (x, y) = (dot(u, a[k]), dot(u, b[k]));
            (alo, ahi, blo, bhi) = (alo.min(x), ahi.max(x), blo.min(y), bhi.max(y));
        }
        ahi < blo + slack || bhi < alo + slack
    };
    let (ea, eb) = (edges(a), edges(b));
    normals(a).into_iter().chain(normals(b)).any(apart)
        || ea.iter().any(|&e| eb.iter().any(|&f| apart(cross(e, f))))
}

/// Radius of the largest ball inside both tetrahedra (negative when they
/// are apart; −∞ when a face is degenerate).
fn common_ball(a: &[V3; 4], b: &[V3; 4]) -> f64 {
    let mut planes = [([0.0; 3], 0.0); 8];
    for (n, q) in [a, b].into_iter().enumerate() {
        for (f, fv) in FACES.iter().enumerate() {
            let o = q[fv[0]];
            let mut u = cross(sub(q[fv[1]], o), sub(q[fv[2]], o));
            let len = dot(u, u).sqrt();
            if !(len > 0.0 && len.is_finite()) {
                return f64::NEG_INFINITY;
            }
            u = u.map(|x| x / len);
            // Outward: away from the opposite vertex.
            if dot(u, sub(q[f], o)) > 0.0 {
                u = u.map(|x| -x);
            }
            planes[4 * n + f] = (u, dot(u, o));
        }
    }
    // The optimum of a bounded linear program is at a vertex: where 4 of
    // the constraints hold with equality and the rest hold.
    let scale = planes.iter().map(|p| p.1.abs()).fold(1e-300, f64::max);
    let tol = 1e-12 * scale;
    let mut best = f64::NEG_INFINITY;
    for i in 0..8 {
        for j in i + 1..8 {
            for k in j + 1..8 {
                for l in k + 1..8 {
                    let Some(x) = solve4([i, j, k, l].map(|m| {
                        let (u, e) = planes[m];
                        [u[0], u[1], u[2], 1.0, e]
                    })) else {
                        continue;
                    };
                    let p = [x[0], x[1], x[2]];
                    if x[3] > best && planes.iter().all(|&(u, e)| dot(u, p) + x[3] <= e + tol) {
                        best = x[3];
                    }
                }
            }
        }
    }
    best
}

/// Solve a 4×4 system given as augmented rows, by Gaussian elimination with
/// partial pivoting; `None` when it is (nearly) singular. The rows are unit
/// normals and a 1, so a pivot below 1e-12 is a degenerate choice of planes.
fn solve4(mut m: [[f64; 5]; 4]) -> Option<[f64; 4]> {
    for c in 0..4 {
        let p = (c..4).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))?;
        if m[p][c].is_nan() || m[p][c].abs() <= 1e-12 {
            return None;
        }
        m.swap(c, p);
        for row in c + 1..4 {
            let f = m[row][c] / m[c][c];
            for col in c..5 {
                m[row][col] -= f * m[c][col];
            }
        }
    }
    let mut x = [0.0; 4];
    for c in (0..4).rev() {
        let s: f64 = (c + 1..4).map(|k| m[c][k] * x[k]).sum();
        x[c] = (m[c][4] - s) / m[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Uniform grid over the boundary faces' boxes, as compressed rows: grid
/// cell g holds `entries[start[g]..start[g + 1]]`, indices into the faces,
/// ascending.
struct Grid {
    /// 1 / the side of a grid cell, a power of two.
    inv: f64,
    dims: [usize; 3],
    start: Vec<usize>,
    entries: Vec<u32>,
}

impl Grid {
    /// Cells of the power of two at or below the median face box's or the
    /// median cell box's longest side, whichever is less (the cells' from
    /// up to 4,096 of them, evenly spaced), doubled until the grid has at
    /// most 4 cells a face and a cell, at most 8 entries a face and a cell,
    /// and the cells' boxes cover at most 27 grid cells each on average
    /// (or the grid is one cell). (Faces much larger than the cells, as on
    /// the convex hull of scattered points, would otherwise make the grid
    /// as coarse as they are and every cell a candidate of every face near
    /// it.)
    fn new(faces: &[Face], hi: V3, nt: usize, cell_box: impl Fn(usize) -> [V3; 2]) -> Grid {
        let nf = faces.len();
        let side = |b: &[V3; 2]| (0..3).map(|k| b[1][k] - b[0][k]).fold(0.0, f64::max);
        let median = |mut v: Vec<f64>| {
            let n = v.len() / 2;
            *v.select_nth_unstable_by(n, f64::total_cmp).1
        };
        let face_side = median(faces.iter().map(|f| side(&f.bbox)).collect());
        let step = nt.div_ceil(4096).max(1);
        let cell_side = median((0..nt).step_by(step).map(|c| side(&cell_box(c))).collect());
        let extent = hi.iter().fold(f64::MIN_POSITIVE, |m, &x| m.max(x));
        let mut h = pow2_floor(face_side.min(cell_side).max(extent * 1e-6));
        loop {
            let dims = hi.map(|x| ((x / h) as usize).saturating_add(1));
            let grid = Grid {
                inv: 1.0 / h,
                dims,
                start: Vec::new(),
                entries: Vec::new(),
            };
            let cells = dims.iter().fold(1usize, |m, &d| m.saturating_mul(d));
            let count = faces
                .iter()
                .map(|f| grid.cover(&f.bbox))
                .fold(0, usize::saturating_add);
            // (A bound, without the conversions: a box s across covers at
            // most ⌊s/h⌋ + 2 grid cells an axis.)
            let covered: f64 = (0..nt)
                .map(|c| {
                    let b = cell_box(c);
                    (0..3)
                        .map(|k| ((b[1][k] - b[0][k]) * grid.inv + 2.0).floor())
                        .product::<f64>()
                })
                .sum();
            if (cells <= 4 * (nf + nt) + 64
                && count <= 8 * (nf + nt) + 4096
                && covered <= (27 * nt + 4096) as f64)
                || cells == 1
            {
                return grid.filled(faces, count);
            }
            h *= 2.0;
        }
    }

    fn coords(&self, x: V3) -> [usize; 3] {
        // (x·inv is exact: inv is a power of two. `as` saturates, NaN to 0.)
        std::array::from_fn(|k| ((x[k] * self.inv) as usize).min(self.dims[k] - 1))
    }

    fn cell_of(&self, x: V3) -> usize {
        let c = self.coords(x);
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// How many grid cells box `b` covers.
    fn cover(&self, b: &[V3; 2]) -> usize {
        let (l, u) = (self.coords(b[0]), self.coords(b[1]));
        (u[0] - l[0] + 1) * (u[1] - l[1] + 1) * (u[2] - l[2] + 1)
    }

    /// Call `f` with each grid cell box `b` covers.
    fn for_covered(&self, b: &[V3; 2], mut f: impl FnMut(usize)) {
        let (l, u) = (self.coords(b[0]), self.coords(b[1]));
        for z in l[2]..=u[2] {
            for y in l[1]..=u[1] {
                let row = (z * self.dims[1] + y) * self.dims[0];
                for x in l[0]..=u[0] {
                    f(row + x);
                }
            }
        }
    }

    /// Summed-volume table of the list lengths: entry (x, y, z) of the
    /// (dims + 1)³ table holds the entries of the grid cells below x, y
    /// and z.
    fn summed(&self) -> Vec<u64> {
        let [nx, ny, nz] = self.dims.map(|d| d + 1);
        let mut t = vec![0u64; nx * ny * nz];
        let at = |x: usize, y: usize, z: usize| (z * ny + y) * nx + x;
        for z in 1..nz {
            for y in 1..ny {
                for x in 1..nx {
                    let g = ((z - 1) * self.dims[1] + (y - 1)) * self.dims[0] + (x - 1);
                    let n = (self.start[g + 1] - self.start[g]) as u64;
                    t[at(x, y, z)] =
                        n + t[at(x - 1, y, z)] + t[at(x, y - 1, z)] + t[at(x, y, z - 1)]
                            - t[at(x - 1, y - 1, z)]
                            - t[at(x - 1, y, z - 1)]
                            - t[at(x, y - 1, z - 1)]
                            + t[at(x - 1, y - 1, z - 1)];
                }
            }
        }
        t
    }

    /// The entries of the grid cells box `b` covers, from [`Grid::summed`].
    fn entries_covered(&self, t: &[u64], b: &[V3; 2]) -> u64 {
        let (l, u) = (self.coords(b[0]), self.coords(b[1]).map(|c| c + 1));
        let [nx, ny, _] = self.dims.map(|d| d + 1);
        let at = |x: usize, y: usize, z: usize| t[(z * ny + y) * nx + x];
        // Inclusion and exclusion over the eight corners (wrapping: the
        // terms' sum is the count, though partial sums may go below 0).
        at(u[0], u[1], u[2])
            .wrapping_sub(at(l[0], u[1], u[2]))
            .wrapping_sub(at(u[0], l[1], u[2]))
            .wrapping_sub(at(u[0], u[1], l[2]))
            .wrapping_add(at(l[0], l[1], u[2]))
            .wrapping_add(at(l[0], u[1], l[2]))
            .wrapping_add(at(u[0], l[1], l[2]))
            .wrapping_sub(at(l[0], l[1], l[2]))
    }

    fn list(&self, g: usize) -> &[u32] {
        &self.entries[self.start[g]..self.start[g + 1]]
    }

    fn filled(mut self, faces: &[Face], count: usize) -> Grid {
        let cells = self.dims.iter().product::<usize>();
        let mut start = vec![0usize; cells + 1];
        for f in faces {
            self.for_covered(&f.bbox, |g| start[g + 1] += 1);
        }
        for g in 0..cells {
            start[g + 1] += start[g];
        }
        let mut next = start.clone();
        let mut entries = vec![0u32; count];
        for (i, f) in faces.iter().enumerate() {
            self.for_covered(&f.bbox, |g| {
                entries[next[g]] = i as u32;
                next[g] += 1;
            });
        }
        self.start = start;
        self.entries = entries;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: [V3; 8] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [1.0, 1.0, 1.0],
    ];

    /// The corner tetrahedron x, y, z ≥ 0, x + y + z ≤ 1.
    const UNIT: [V3; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];

    /// [`find`] with the boundary faces and bounds it is given.
    fn search(points: &[V3], tets: &[[u32; 4]], r: f64) -> Overlap {
        find(points, tets, &boundary(tets), used_bounds(points, tets), r)
    }

    fn radius_of(points: &[V3], tets: &[[u32; 4]]) -> f64 {
        radius(points, tets, used_bounds(points, tets))
    }

    fn used_bounds(points: &[V3], tets: &[[u32; 4]]) -> [V3; 2] {
        let used: Vec<V3> = tets.iter().flatten().map(|&v| points[v as usize]).collect();
        let (mut lo, mut hi) = (used[0], used[0]);
        for p in &used {
            for k in 0..3 {
                (lo[k], hi[k]) = (lo[k].min(p[k]), hi[k].max(p[k]));
            }
        }
        [lo, hi]
    }

    /// The faces that no other cell has.
    fn boundary(tets: &[[u32; 4]]) -> Vec<(u32, u8)> {
        let mut count = std::collections::HashMap::new();
        let key = |t: &[u32; 4], f: usize| {
            let mut k = FACES[f].map(|v| t[v]);
            k.sort_unstable();
            k
        };
        for t in tets {
            for f in 0..4 {
                *count.entry(key(t, f)).or_insert(0) += 1;
            }
        }
        let mut faces = Vec::new();
        for (c, t) in tets.iter().enumerate() {
            for f in 0..4 {
                if count[&key(t, f)] == 1 {
                    faces.push((c as u32, f as u8));
                }
            }
        }
        faces
    }

    /// The unit cube cut into 6 tetrahedra around its diagonal 0–7.
    fn kuhn() -> Vec<[u32; 4]> {
        vec![
            [0, 1, 3, 7],
            [0, 3, 2, 7],
            [0, 2, 6, 7],
            [0, 6, 4, 7],
            [0, 4, 5, 7],
            [0, 5, 1, 7],
        ]
    }

    #[test]
    fn a_conforming_mesh_has_no_overlap() {
        assert_eq!(
            search(&CUBE, &kuhn(), radius_of(&CUBE, &kuhn())),
            Overlap::None
        );
    }

    #[test]
    fn the_largest_common_ball_is_found() {
        let q = UNIT;
        // A tetrahedron with itself: its inradius, 1/(3 + √3).
        let inr = 1.0 / (3.0 + 3f64.sqrt());
        assert!((common_ball(&q, &q) - inr).abs() < 1e-12);
        assert!((inradius(&q) - inr).abs() < 1e-12);
        // Shifted by 2 along x: apart.
        let far = q.map(|p| [p[0] + 2.0, p[1], p[2]]);
        assert!(common_ball(&q, &far) < 0.0);
        assert!(separated(&q, &far, 1e-6));
    }

    #[test]
    fn cells_overlap_when_their_common_ball_reaches_the_radius() {
        // A corner of one cell pushed 0.06 into another: their largest
        // common ball decides, on either side of the radius.
        let a = UNIT;
        let b = [
            [0.8, 0.05, 0.05],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [2.0, 0.0, 1.0],
        ];
        let ball = common_ball(&a, &b);
        assert!(ball > 1e-3 && ball < 0.05, "{ball}");
        let points: Vec<V3> = a.into_iter().chain(b).collect();
        let tets = vec![[0, 1, 2, 3], [4, 5, 6, 7]];
        assert_eq!(search(&points, &tets, 1.1 * ball), Overlap::None);
        let Overlap::Cells { radius, .. } = search(&points, &tets, 0.9 * ball) else {
            panic!("not found");
        };
        assert_eq!(radius, ball);
    }

    #[test]
    fn a_thin_common_slab_is_not_separated_by_the_axis_test() {
        // A cell whose base dips 0.1 into a larger one's top face: the two
        // share a slab 0.1 thick, a ball 0.05 in radius, and project onto
        // z over 0.1, twice that radius:
        // the axis test must not reject the pair with a slack of more than
        // 2r·|u| (with 4r it did).
        let a = [
            [-5.0, -5.0, 0.0],
            [5.0, -5.0, 0.0],
            [0.0, 5.0, 0.0],
            [0.0, 0.0, 5.0],
        ];
        let b = [
            [-20.0, -20.0, 0.1],
            [20.0, -20.0, 0.1],
            [0.0, 20.0, 0.1],
            [0.0, 0.0, -20.0],
        ];
        let ball = common_ball(&a, &b);
        assert!((ball - 0.05).abs() < 1e-12, "{ball}");
        let points: Vec<V3> = a.into_iter().chain(b).collect();
        let tets = vec![[0, 1, 2, 3], [4, 5, 6, 7]];
        assert!(matches!(
            search(&points, &tets, 0.9 * ball),
            Overlap::Cells { .. }
        ));
    }

    #[test]
    fn cells_sharing_only_a_point_or_an_edge_do_not_overlap() {
        // Kuhn cells 0 and 2 share the edge 0–7 only; 0 and 3 too.
        let t = kuhn();
        for (i, j) in [(0, 2), (0, 3), (1, 4)] {
            let q = |c: usize| t[c].map(|v| CUBE[v as usize]);
            assert!(common_ball(&q(i), &q(j)) < 1e-12, "{i} {j}");
        }
        // Mirrored through a point: touching at the origin.
        let a = UNIT;
        let b = a.map(|p| p.map(|x: f64| -x));
        assert!(separated(&a, &b, 1e-9));
        assert!(common_ball(&a, &b) <= 1e-15);
    }

    #[test]
    fn overlapping_cells_are_found_whatever_the_order() {
        // Two Kuhn cubes, the second shifted by half a cube: its cells
        // overlap the first's though they share no point.
        let mut points = CUBE.to_vec();
        points.extend(CUBE.map(|p| [p[0] + 0.5, p[1] + 0.25, p[2]]));
        let mut tets = kuhn();
        tets.extend(kuhn().iter().map(|t| t.map(|v| v + 8)));
        let Overlap::Cells { a, b, radius } = search(&points, &tets, radius_of(&points, &tets))
        else {
            panic!("not found");
        };
        assert!(a < 6 && b >= 6 && radius > 0.01, "{a} {b} {radius}");
        // The same answer from one thread as from several.
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        assert_eq!(
            one.install(|| search(&points, &tets, 1e-6)),
            search(&points, &tets, 1e-6)
        );
    }

    #[test]
    fn a_hanging_point_off_a_face_by_rounding_is_not_an_overlap() {
        // A cube's face x = 1 met by two cells whose points lie on it up to
        // a few f32 steps of the coordinates: touching, not overlapping.
        let far = 1e4;
        let mut points: Vec<V3> = CUBE.iter().map(|p| [p[0] + far, p[1], p[2]]).collect();
        // Two f32 steps inside the face, as a point stored in f32 may be.
        let inside = f32::from_bits((far as f32 + 1.0).to_bits() - 2) as f64;
        points.push([inside, 0.5, 0.5]);
        points.push([far + 2.0, 0.5, 0.5]);
        let mut tets = kuhn();
        tets.push([1, 3, 8, 9]);
        tets.push([1, 5, 8, 9]);
        let r = radius_of(&points, &tets);
        assert_eq!(r, 2.0 / 1048576.0 + (far + 2.0) / 1048576.0);
        assert_eq!(search(&points, &tets, r), Overlap::None);
        // Pushed in by half the cube, it overlaps.
        points[8][0] = far + 0.5;
        assert!(matches!(search(&points, &tets, r), Overlap::Cells { .. }));
        // With points in f64, pushed in by 1e-4 of the cube, it overlaps
        // too.
        points[8][0] = far + 1.0 - 1e-4;
        let r = radius_of(&points, &tets);
        assert!(r < 2e-6, "{r}");
        assert!(matches!(search(&points, &tets, r), Overlap::Cells { .. }));
    }

    /// Cells `k` of `n` around the edge from (0, 0, 0) to (0, 0, 1), each
    /// between two points of a ring at angles 2π·k/n·turns, every point
    /// its own (so cells k and k + n/turns lie on each other without
    /// sharing their faces), each sharing its side faces with cells k ± 1.
    fn around_an_edge(n: usize, turns: usize) -> (Vec<V3>, Vec<[u32; 4]>) {
        let mut points = vec![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        for k in 0..n {
            let a = (k * turns) as f64 / n as f64 * std::f64::consts::TAU;
            points.push([a.cos(), a.sin(), 0.5]);
        }
        let ring = |k: usize| (2 + k % n) as u32;
        let tets = (0..n).map(|k| [0, 1, ring(k), ring(k + 1)]).collect();
        (points, tets)
    }

    #[test]
    fn a_ring_of_cells_winding_twice_around_an_edge_overlaps() {
        // No two cells share a face on the same side (no fold), yet each
        // half of the ring covers the other: found at the outer faces.
        let (points, tets) = around_an_edge(12, 1);
        assert_eq!(search(&points, &tets, 1e-6), Overlap::None);
        let (points, tets) = around_an_edge(12, 2);
        let Overlap::Cells { a, b, radius } = search(&points, &tets, 1e-6) else {
            panic!("not found");
        };
        assert_eq!((a + 6, radius > 0.05), (b, true), "{a} {b} {radius}");
    }

    #[test]
    fn two_copies_of_a_mesh_and_a_cell_inside_another_overlap() {
        // The Kuhn cube twice, the copy with points of its own.
        let mut points = CUBE.to_vec();
        points.extend(CUBE);
        let mut tets = kuhn();
        tets.extend(kuhn().iter().map(|t| t.map(|v| v + 8)));
        assert!(matches!(
            search(&points, &tets, 1e-6),
            Overlap::Cells { .. }
        ));
        // A small cell inside a Kuhn cell, sharing nothing.
        let mut points = CUBE.to_vec();
        let c = [0.7, 0.2, 0.1]; // inside cell 0 = [0, 1, 3, 7]
        points.extend([
            c,
            [c[0] + 0.05, c[1], c[2]],
            [c[0], c[1] + 0.05, c[2]],
            [c[0], c[1], c[2] + 0.05],
        ]);
        let mut tets = kuhn();
        tets.push([8, 9, 10, 11]);
        let Overlap::Cells { a, b, .. } = search(&points, &tets, 1e-6) else {
            panic!("not found");
        };
        assert_eq!((a, b), (0, 6));
    }

    #[test]
    fn a_fan_of_cells_around_one_point_is_left_unchecked_not_slow() {
        // n cells around the origin: every pair's boxes meet there.
        let n = 4000;
        let mut points = vec![[0.0; 3]];
        let mut tets = Vec::new();
        for i in 0..n {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            let b = (i + 1) as f64 / n as f64 * std::f64::consts::TAU;
            let p = points.len() as u32;
            points.push([a.cos(), a.sin(), -1.0]);
            points.push([b.cos(), b.sin(), -1.0]);
            points.push([0.0, 0.0, -1.0]);
            tets.push([0, p, p + 1, p + 2]);
        }
        let r = match search(&points, &tets, 1e-9) {
            Overlap::Unchecked { pairs } => pairs,
            other => panic!("{other:?}"),
        };
        assert!(r > MAX_PAIRS_PER_CELL * n);
    }
}
