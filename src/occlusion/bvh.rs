//! A bounding-volume hierarchy over a static triangle mesh, for nearest-hit ray queries.
//!
//! Built top-down: each node's triangles are split at the median centroid along the longest
//! axis of their centroid bounds, down to leaves of at most [`LEAF_SIZE`] triangles (the
//! object-median BVH of Wald, Boulos & Shirley, "Ray tracing deformable scenes using dynamic
//! bounding volume hierarchies", ACM TOG 26(1), 2007, §3, without the SAH). Rays test boxes with
//! the slab method and triangles with Möller & Trumbore, "Fast, minimum storage ray-triangle
//! intersection", J. Graphics Tools 2(1), 1997, in f64, with the barycentric bounds widened by
//! [`EDGE_SLACK`] so that rounding never lets a ray slip between two triangles sharing an edge
//! (it may then hit both; the nearest wins).

use glam::DVec3;

/// Most triangles in a leaf.
pub const LEAF_SIZE: usize = 4;

/// How far outside a triangle, in barycentric units, a hit still counts: far above f64
/// rounding of the barycentric coordinates (~1e-16 relative), far below any visible size.
pub const EDGE_SLACK: f64 = 1e-9;

#[derive(Debug, Clone, Copy)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: DVec3::splat(f64::INFINITY),
        hi: DVec3::splat(f64::NEG_INFINITY),
    };

    fn grow(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    /// Entry distance of the ray into the box, if it enters before `t_max`.
    fn enter(&self, origin: DVec3, inv: DVec3, t_max: f64) -> Option<f64> {
        let a = (self.lo - origin) * inv;
        let b = (self.hi - origin) * inv;
        // NaN (0 · ∞ on a slab boundary) must not shrink the interval: min/max ignore it.
        let t0 = a.min(b).max_element().max(0.0);
        let t1 = a.max(b).min_element().min(t_max);
        (t0 <= t1).then_some(t0)
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Aabb,
    /// Leaf: first triangle (in `order`) and count; inner: left child index, count 0 (the right
    /// child follows its left subtree, at `right`).
    first: u32,
    count: u32,
    right: u32,
}

/// A nearest hit: distance along the (unit) ray direction, triangle and barycentric (u, v) of
/// its second and third corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshHit {
    /// Distance along the ray.
    pub distance: f64,
    /// Triangle index into the mesh's triangle list.
    pub triangle: usize,
    /// Barycentric weights of the triangle's second and third corners.
    pub uv: [f64; 2],
}

/// The hierarchy with its mesh.
#[derive(Debug, Clone)]
pub struct Bvh {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

impl Bvh {
    /// Builds the hierarchy of a mesh.
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Bvh {
        let centroids: Vec<DVec3> = triangles
            .iter()
            .map(|t| {
                (positions[t[0] as usize] + positions[t[1] as usize] + positions[t[2] as usize])
                    / 3.0
            })
            .collect();
        let mut bvh = Bvh {
            positions: positions.to_vec(),
            triangles: triangles.to_vec(),
            order: (0..triangles.len() as u32).collect(),
            nodes: Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1),
        };
        if !triangles.is_empty() {
            bvh.build(0, triangles.len(), &centroids);
        }
        bvh
    }

    fn build(&mut self, start: usize, end: usize, centroids: &[DVec3]) -> usize {
        let mut bounds = Aabb::EMPTY;
        let mut cbounds = Aabb::EMPTY;
        for &t in &self.order[start..end] {
            for &v in &self.triangles[t as usize] {
                bounds.grow(self.positions[v as usize]);
            }
            cbounds.grow(centroids[t as usize]);
        }
        let index = self.nodes.len();
        self.nodes.push(Node {
            bounds,
            first: start as u32,
            count: (end - start) as u32,
            right: 0,
        });
        let extent = cbounds.hi - cbounds.lo;
        if end - start <= LEAF_SIZE || extent.max_element() <= 0.0 {
            return index;
        }
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = start + (end - start) / 2;
        self.order[start..end].select_nth_unstable_by(mid - start, |a, b| {
            centroids[*a as usize][axis]
                .total_cmp(&centroids[*b as usize][axis])
                .then(a.cmp(b))
        });
        self.build(start, mid, centroids);
        let right = self.build(mid, end, centroids);
        let node = &mut self.nodes[index];
        node.count = 0;
        node.first = index as u32 + 1;
        node.right = right as u32;
        index
    }

    /// The nearest hit of the ray `origin + s·direction`, s in (0, `s_max`).
    pub fn nearest(&self, origin: DVec3, direction: DVec3, s_max: f64) -> Option<MeshHit> {
        let limit = std::cell::Cell::new(s_max);
        let mut best: Option<MeshHit> = None;
        self.walk(origin, direction, &limit, |triangles| {
            for &t in triangles {
                if let Some((s, uv)) = self.triangle_hit(t as usize, origin, direction, limit.get())
                {
                    limit.set(s);
                    best = Some(MeshHit {
                        distance: s,
                        triangle: t as usize,
                        uv,
                    });
                }
            }
            false
        });
        best
    }

    /// Whether the ray `origin + s·direction` hits a triangle with s in (0, `s_max`): the
    /// traversal of [`Bvh::nearest`], stopping at the first hit found.
    pub fn any(&self, origin: DVec3, direction: DVec3, s_max: f64) -> bool {
        let mut hit = false;
        self.walk(
            origin,
            direction,
            &std::cell::Cell::new(s_max),
            |triangles| {
                hit = triangles.iter().any(|&t| {
                    self.triangle_hit(t as usize, origin, direction, s_max)
                        .is_some()
                });
                hit
            },
        );
        hit
    }

    /// Visits, nearest child first, the leaves whose boxes the ray enters before `limit` (read
    /// at each node), passing `leaf` their triangles; stops when `leaf` returns true.
    fn walk(
        &self,
        origin: DVec3,
        direction: DVec3,
        limit: &std::cell::Cell<f64>,
        mut leaf: impl FnMut(&[u32]) -> bool,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let inv = direction.recip();
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = self.nodes[stack[top] as usize];
            if node.bounds.enter(origin, inv, limit.get()).is_none() {
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                if leaf(&self.order[first..first + node.count as usize]) {
                    return;
                }
            } else {
                assert!(top + 2 <= stack.len(), "BVH deeper than its stack");
                stack[top] = node.right;
                stack[top + 1] = node.first;
                top += 2;
            }
        }
    }

    /// Möller–Trumbore; the hit distance in (0, `limit`).
    fn triangle_hit(&self, t: usize, o: DVec3, d: DVec3, limit: f64) -> Option<(f64, [f64; 2])> {
        let [a, b, c] = self.triangles[t].map(|i| self.positions[i as usize]);
        let e1 = b - a;
        let e2 = c - a;
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = 1.0 / det;
        let s = o - a;
        let u = s.dot(p) * inv;
        if !(-EDGE_SLACK..=1.0 + EDGE_SLACK).contains(&u) {
            return None;
        }
        let q = s.cross(e1);
        let v = d.dot(q) * inv;
        if v < -EDGE_SLACK || u + v > 1.0 + EDGE_SLACK {
            return None;
        }
        let dist = e2.dot(q) * inv;
        (dist > 0.0 && dist < limit).then_some((dist, [u, v]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Builtin;

    #[test]
    fn nearest_hit_agrees_with_testing_every_triangle() {
        let mesh = Builtin::Sphere.mesh(24).unwrap();
        let bvh = Bvh::new(&mesh.positions, &mesh.triangles);
        let brute = Bvh {
            nodes: vec![Node {
                bounds: Aabb {
                    lo: DVec3::splat(-2.0),
                    hi: DVec3::splat(2.0),
                },
                first: 0,
                count: mesh.triangles.len() as u32,
                right: 0,
            }],
            ..bvh.clone()
        };
        let mut hits = 0;
        for i in 0..400 {
            let a = i as f64 * 0.37;
            let origin = DVec3::new(3.0 * a.cos(), 0.7 * (a * 1.3).sin(), 3.0 * a.sin());
            let target = DVec3::new(0.5 * (a * 2.1).sin(), 0.6 * (a * 0.7).cos(), 0.1);
            let d = (target - origin).normalize();
            let x = bvh.nearest(origin, d, f64::INFINITY);
            let y = brute.nearest(origin, d, f64::INFINITY);
            assert_eq!(x.map(|h| h.distance), y.map(|h| h.distance));
            hits += usize::from(x.is_some());
        }
        assert!(hits > 300);
    }
}
