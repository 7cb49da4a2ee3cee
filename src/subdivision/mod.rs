//! Adaptive subdivision: long edges and large faces follow their true curved images.
//!
//! The apparent mapping (contraction, light delay, boost) bends straight rest-frame edges into
//! curves — a straight line is seen as a hyperbola (Betts 1998 notes that only more polygons
//! cure this). Here every edge is split where the image of its midpoint — the rest-frame midpoint
//! pushed through the full mapping — lies farther than the tolerance from the chord between its
//! mapped endpoints, recursively (midpoint bisection, as kurbo flattens curves), and every face
//! whose image bulges — the image of its centroid farther than the tolerance from the centroid of
//! its mapped corners — gets interior points by recursive 4-splitting in barycentric space.
//!
//! ## The tolerance
//!
//! One tolerance with one meaning: the largest allowed distance, in pixels of the observer
//! camera, between the rendered straight edge or face and the true image of the surface
//! ([`Tolerance::Pixels`]). Distances are measured on the image plane where the points project
//! into the image or a guard band one image size around it (a pinhole camera's pixel density
//! grows away from the axis, so an angle converted with the central density would be too loose
//! in the corners); where a point is behind the camera or far outside the view, the angle on the
//! observer's sky is converted with the central density f = H/(2 tan(φ/2)) pixels per radian.
//! [`Tolerance::Angle`] measures angles everywhere, for camera-free use.
//!
//! ## Colour: the Doppler factor along edges
//!
//! Colours are computed at vertices and interpolated across faces, while the true colour follows
//! D, which can change by orders of magnitude across one large face of a fast object (a ground
//! plane seen ahead and beside a moving observer). With a Doppler tolerance δ
//! ([`SubdivisionOptions::doppler`]) an edge is also split while ln D at its midpoint differs by
//! more than δ from ln D at either end, and a face is 4-split while ln D at its centroid or
//! corners spreads by more than δ: across every output edge D changes by at most a factor e^δ,
//! and the colour, a smooth function of ln D, is interpolated between close values.
//!
//! ## Light: the edges of shadows
//!
//! Where the mapping knows which lights a body blocks at each point ([`Mapping::shadow_mask`]),
//! the light on the surface jumps across a shadow's edge, and interpolating colours between a
//! lit and a shadowed vertex would smear the edge over the whole triangle. An edge whose ends
//! disagree is bisected while its image is longer than twice the tolerance, each half whose
//! ends still disagree in turn (the rendered edge, where the light interpolated between a lit
//! and a dark end is half way, then lies within half a segment — the tolerance — of the true
//! one); inside a face whose corners disagree, the interior check of [`build`] splits the same
//! way every edge its triangulation creates between points that disagree. The edge of a shadow
//! is so located within the tolerance wherever it separates the vertices of the mesh; a shadow
//! that passes between vertices without separating any (one narrower than the mesh's
//! triangles) is not seen at all: the vertices sample the light.
//!
//! ## Crack-free by construction
//!
//! Split decisions are made per edge, keyed by the rest positions of its two endpoints and taken
//! in one canonical direction, so both faces of an edge — and the two copies of an edge along a
//! crease, where vertices are duplicated for their normals — get exactly the same points. New
//! edge vertices are shared by faces that share the edge's vertex indices. Each face that gained
//! points is re-triangulated by a constrained Delaunay triangulation (spade) in its own plane,
//! with its boundary as constraints, so there are no T-junctions.
//!
//! ## Skipping what cannot fail
//!
//! Edges are numbered once per plan ([`MeshEdges`]); per frame the criteria run per edge and per
//! face in parallel. Where the mapping bounds its bending as ‖D²f(r)‖ ≤ C/ρ(r) with ρ
//! 1-Lipschitz ([`Mapping::bending_scale`]), Taylor's theorem bounds the deviation of an edge's
//! midpoint image from its chord by K|b − a|²/8 and of a face's centroid image by
//! ½K Σ|edge|²/9, K = C / min ρ; [`Tolerance::deviation_bound`] turns that into pixels or
//! radians. An edge or face whose bound is below 0.9 of the tolerance is not mapped, and when one
//! bound for the whole mesh (its longest edge and face, least depth and reach) holds, the pass
//! ends after one sweep over the vertices. The bound only skips tests that would pass, so the
//! decisions are exactly those of the full test.
//!
//! ## Bounded work
//!
//! Recursion stops at `max_depth`; a mapped point at (or within 10⁻¹² of) the observer ends the
//! recursion for that edge or face; [`decide`] spends at most a given number of new points and
//! stops at once when they run out, and the caller ([`crate::frame`]) then loosens the tolerance
//! uniformly (×4 per attempt) until the frame fits its triangle budget, and reports the factor.

mod build;
mod decide;
mod edges;
#[cfg(test)]
mod tests;
mod tolerance;

pub use build::{build, max_edge_error, InteriorCheck, NewVertex, Refined};
pub use decide::{decide, decide_shared, BudgetExceeded, Decisions};
pub use edges::{MeshEdges, RestMesh};
pub use tolerance::{PreparedTolerance, Tolerance};

use glam::DVec3;

/// Subdivision settings (the scene's `[accuracy]` table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubdivisionOptions {
    /// The tolerance.
    pub tolerance: Tolerance,
    /// Deepest bisection of an edge or 4-split of a face. Default value: 12.
    pub max_depth: u32,
    /// Triangles allowed per frame (all objects). Default value: 5 000 000.
    pub max_triangles: usize,
    /// Largest change of ln D allowed along an edge or across a face, or `None` to refine for
    /// geometry only. Default value: `Some(0.05)` (D within 5 % between neighbouring vertices).
    pub doppler: Option<f64>,
}

/// A rest-frame point and where it is seen.
pub trait Mapping {
    /// The apparent (observer-frame) position of a rest-frame point of the object.
    fn map(&self, rest: DVec3) -> DVec3;

    /// The apparent position and the Doppler factor there. Default: D = 1 everywhere (no
    /// Doppler criterion).
    fn map_doppler(&self, rest: DVec3) -> (DVec3, f64) {
        (self.map(rest), 1.0)
    }

    /// A bound on the bending of the mapping of the form ‖D²f(r)‖ ≤ C / ρ(r) (the operator norm
    /// of its second derivative, apparent length per rest length squared), with ρ
    /// ([`Mapping::bending_reach`]) 1-Lipschitz in r: returns C, or `None` when no such bound is
    /// known. Default: `None`.
    ///
    /// Over a convex hull of points rᵢ, ρ ≥ ρ(rᵢ) − |r − rᵢ|, so ‖D²f‖ ≤ K = C / min ρ there, and
    /// the image of any point p = Σ λᵢ rᵢ lies within ½ K Σ λᵢ |rᵢ − p|² of Σ λᵢ f(rᵢ)
    /// (Taylor's theorem with remainder about p, the linear terms cancelling): [`decide`] can
    /// tell without mapping p that an edge or face is within tolerance.
    fn bending_scale(&self) -> Option<f64> {
        None
    }

    /// ρ(r) of [`Mapping::bending_scale`]; called only when that gives a bound. Default: ∞.
    fn bending_reach(&self, rest: DVec3) -> f64 {
        let _ = rest;
        f64::INFINITY
    }

    /// Which lights a body blocks at original vertex `v` (a bit per light, as
    /// [`crate::frame::ShadowMask`]), or `None` when the surface has no shadows. Light that
    /// reaches the surface is smooth except where this changes, and colours are interpolated
    /// between vertices, so [`decide`] refines the edges and faces across which it changes.
    /// Default: `None`.
    fn shadow_mask(&self, v: usize) -> Option<u64> {
        let _ = v;
        None
    }

    /// The shadow mask of the surface point mixing original vertices `corners` with `weights`
    /// (sum 1); called only where [`Mapping::shadow_mask`] gives masks. Default: 0.
    fn shadow_mask_at(&self, corners: [u32; 3], weights: [f64; 3]) -> u64 {
        let _ = (corners, weights);
        0
    }
}

/// Whether Doppler factors `d` (all of one edge or face) spread by more than `delta` in ln D.
pub(crate) fn doppler_spread(delta: Option<f64>, d: &[f64]) -> bool {
    let Some(delta) = delta else { return false };
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    lo > 0.0 && hi.is_finite() && (hi / lo).ln() > delta
}

impl<F: Fn(DVec3) -> DVec3> Mapping for F {
    fn map(&self, rest: DVec3) -> DVec3 {
        self(rest)
    }
}
