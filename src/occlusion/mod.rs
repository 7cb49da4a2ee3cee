//! Rest-frame ray queries: where a backward null ray first meets a body.
//!
//! A backward null ray leaves the world event E along the world unit direction n̂ with photon
//! energy e (relative to a chosen unit): the events E + λ(−e, e n̂), λ ≥ 0 (λ in the unit's
//! light travel time). For each body the ray is carried into the body's rest frame, where the
//! body is static: E with the full boost ([`crate::kinematics::Boost`]) and the direction by
//! aberration ([`crate::kinematics::aberrate_backward`]), which also gives the photon's
//! rest-frame energy a = e · γ(1 + β·n̂). There the ray is the straight line x′₀ + s û, and
//! meets the rest-frame mesh (through a BVH, [`bvh`]) or an exact builtin sphere or cube at rest
//! distance s, i.e. at λ = s/a. Accelerated and keyframed bodies have no single rest frame: the
//! ray is marched through the body's own rest coordinates ([`crate::kinematics::Motion::rest_offset`]),
//! and a turning body through its own turning axes ([`crate::kinematics::Spin::body_offset`])
//! — sphere tracing to the body's bounding sphere, then chords tested against the rest-frame
//! surface and bisected at the crossing ([`Body::march`]).
//!
//! Two users: the reference tracer ([`crate::trace`]) asks for the nearest hit of each
//! observer ray; shadows ask whether a light's null ray from its emission at the lamp (or from
//! infinity, for a distant light) to a surface event meets any body on the way
//! ([`Bodies::blocked`]): each body is then tested in its own rest frame at the time the light
//! passes it (Hsiung & Dunn, "Visualizing relativistic effects in spacetime", Supercomputing
//! '89, who shadow the same way). A convex body ([`is_convex`]) or a flat one lies wholly on or
//! below the plane of each of its facets, so a ray from a point on or above a facet's plane that leaves it
//! outward never meets that body ([`Body::leaves`]): a point's shadow ray across its own such
//! body needs no query.

pub mod bvh;
mod convex;

pub use convex::{facet_of, is_convex, vertex_facets};

use crate::kinematics::{aberrate_backward, Beta, BodyPoint, Boost, Event, Motion, SpinningBody};
use crate::mesh::Builtin;
use bvh::Bvh;
use glam::{DMat3, DVec3};

/// A body's rest-frame surface.
#[derive(Debug, Clone)]
pub enum Surface {
    /// The rest-frame triangle mesh, through a BVH.
    Mesh(Bvh),
    /// A builtin in its own coordinates ([-1, 1]³), with the scale-then-rotate map into the rest
    /// frame.
    Exact {
        /// The shape.
        shape: Builtin,
        /// Its scale per axis.
        scale: DVec3,
        /// Its rotation.
        rotation: DMat3,
    },
}

/// What a body is made of, for [`Body::new`].
#[derive(Debug, Clone)]
pub struct BodyInput<'a> {
    /// Velocity of an inertial body (its origin's velocity at world time 0 otherwise).
    pub beta: Beta,
    /// The origin's world position at world time 0.
    pub origin: DVec3,
    /// How it moves; anything but inertial is marched.
    pub motion: &'a Motion,
    /// A turning body's origin world line and rotation (marched through its own axes).
    pub spin: Option<SpinningBody>,
    /// Whether offsets are contracted (the `contraction` effect).
    pub contracted: bool,
    /// Rest-frame vertex offsets from the origin.
    pub positions: &'a [DVec3],
    /// Triangles.
    pub triangles: &'a [[u32; 3]],
    /// Rest-frame unit vertex normals.
    pub normals: Vec<DVec3>,
    /// The exact shape a builtin stands for (shape, scale, rotation), or `None` for the mesh.
    pub exact: Option<(Builtin, DVec3, DMat3)>,
    /// Whether the mesh is known to lie on or below each facet's plane (the builtins: a sphere,
    /// cube or cylinder is tessellated as the hull of its vertices, a plane is flat); otherwise
    /// it is tested ([`is_convex`]).
    pub convex: bool,
}

/// One body, prepared for ray queries.
#[derive(Debug, Clone)]
pub struct Body {
    /// Velocity (inertial bodies).
    pub beta: Beta,
    boost: Boost,
    origin: DVec3,
    /// Accelerated or keyframed: the world line to march along (inertial bodies: `None`).
    motion: Option<Motion>,
    /// Spinning: the origin's world line and the rotation, to march along (else `None`).
    pub spin: Option<SpinningBody>,
    /// Whether offsets are contracted (the `contraction` effect).
    contracted: bool,
    /// Radius of a sphere about the origin holding the rest-frame surface.
    pub radius: f64,
    surface: Surface,
    /// Triangles of the mesh.
    pub triangles: Vec<[u32; 3]>,
    /// Rest-frame unit vertex normals.
    pub normals: Vec<DVec3>,
    /// Whether the mesh lies on or below the plane of each of its facets (a convex body,
    /// [`is_convex`], or a flat sheet): a ray that leaves one of its facets' planes outward
    /// never meets it again.
    pub convex: bool,
}

/// The nearest hit of a ray: which body, where and when.
#[derive(Debug, Clone, Copy)]
pub struct RayHit {
    /// λ of the hit: light travel time in the ray's unit.
    pub lambda: f64,
    /// Index of the body.
    pub body: usize,
    /// The photon's rest-frame energy at the hit, in the ray's unit (D = 1/a for a ray of unit
    /// energy in the observer frame).
    pub energy: f64,
    /// The hit point's clock at emission (internal units).
    pub clock: f64,
    /// The rest-frame hit (a turning body's normal already turned as it was then).
    pub surface: SurfaceHit,
    /// A turning body's rotation at the hit (identity otherwise).
    pub turn: DMat3,
}

impl Body {
    /// Prepares a body: its BVH (or exact shape) and bounding radius.
    pub fn new(input: BodyInput<'_>) -> Body {
        let surface = match input.exact {
            Some((shape, scale, rotation)) => Surface::Exact {
                shape,
                scale,
                rotation,
            },
            None => Surface::Mesh(Bvh::new(input.positions, input.triangles)),
        };
        Body {
            beta: input.beta,
            boost: Boost::new(input.beta),
            origin: input.origin,
            motion: (!input.motion.is_inertial()).then(|| input.motion.clone()),
            spin: input.spin,
            contracted: input.contracted,
            radius: input
                .positions
                .iter()
                .map(|r| r.length())
                .fold(0.0, f64::max)
                * (1.0 + 1e-6)
                + 1e-12,
            surface,
            triangles: input.triangles.to_vec(),
            normals: input.normals,
            convex: input.exact.is_none()
                && (input.convex || is_convex(input.positions, input.triangles)),
        }
    }

    /// Whether the ray `o + s u` (s > 0, body axes) can be seen to miss the body without a
    /// query: the body lies on or below each facet's plane ([`Body::convex`]) and `o` lies
    /// above the plane of `facet` (its unit outward normal and a point of it, [`facet_of`]) by
    /// more than rounding, with `u` leaving it. The body then lies wholly on the other side of
    /// that plane.
    pub fn leaves(&self, facet: Option<(DVec3, DVec3)>, o: DVec3, u: DVec3) -> bool {
        facet.is_some_and(|(n, point)| {
            self.convex && n.dot(u) > 0.0 && n.dot(o - point) > 1e-9 * self.radius
        })
    }

    /// The first hit of the backward ray E + λ(−e, e n̂) with λ in (`from`, `limit`).
    fn hit(
        &self,
        e: Event,
        n_w: DVec3,
        energy_w: f64,
        from: f64,
        limit: f64,
    ) -> Option<(f64, f64, f64, SurfaceHit, DMat3)> {
        // The ray's world event at λ.
        let event =
            |lambda: f64| Event::new(e.t - energy_w * lambda, e.x + n_w * (energy_w * lambda));
        let seen = |velocity: DVec3| {
            let b = Beta::new(velocity).ok()?;
            Some(energy_w * aberrate_backward(n_w, b).1)
        };
        if let Some(body) = &self.spin {
            // The body point the ray passes at each event, in the turning body's own axes
            // (the event in the origin's rest or comoving frame, turned back).
            let q = |lambda: f64| {
                let rest = body.comoving(event(lambda))?;
                Some(body.spin.body_offset(rest.x, rest.t))
            };
            let at_hit = |lambda: f64, h: &SurfaceHit| {
                let rest = body.comoving(event(lambda))?;
                let point = BodyPoint::rigid(&body.spin, h.point);
                let state = body.state_at_rest_time(&point, rest.t);
                Some((
                    seen(state.velocity)?,
                    state.clock,
                    body.spin.rotation(rest.t),
                ))
            };
            // In the origin's rest frame the ray is straight and the body stays inside its
            // bounding sphere whatever its turn: march only where the ray is inside.
            let in_rest_frame = |from: f64| {
                let (u, factor) = aberrate_backward(n_w, self.beta);
                let a = energy_w * factor;
                let start = body.to_rest(e);
                let (s0, s1) = sphere_span(start.x, u, self.radius)?;
                // Chords short enough that the turn bends none of them by more than ~10⁻⁶
                // of the radius (a turn of 1/256 rad per chord), so no grazing crossing is
                // missed.
                let max_chord = 1.0 / (256.0 * body.spin.max_rate() * a).max(1e-300);
                self.march(q, at_hit, ((s0 / a).max(from), s1 / a), max_chord, limit)
            };
            if let Some((_, alpha)) = body.acceleration {
                // Comoving time runs at most 1/(1 − α r) as fast as world time near the body:
                // chords that turn it by at most 1/256 rad there.
                let slowest = (1.0 - alpha * self.radius).max(1e-3);
                let max_chord = slowest / (256.0 * body.spin.max_rate() * energy_w).max(1e-300);
                // A body accelerating from rest waits at rest before world time 0: from where
                // the ray reaches it on, the rest frame is inertial.
                let start = e.t / energy_w;
                if self.beta.is_zero() && start < limit {
                    let before = (start > from)
                        .then(|| self.march(q, at_hit, (from, start), max_chord, start))
                        .flatten();
                    return before.or_else(|| in_rest_frame(from.max(start)));
                }
                self.march(q, at_hit, (from, f64::INFINITY), max_chord, limit)
            } else {
                in_rest_frame(from)
            }
        } else if let Some(motion) = &self.motion {
            let q = |lambda: f64| {
                let ev = event(lambda);
                motion.rest_offset(ev.x, ev.t, self.contracted)
            };
            let at_hit = |lambda: f64, h: &SurfaceHit| {
                let state = motion.point(h.point, event(lambda).t, self.contracted);
                Some((seen(state.velocity)?, state.clock, DMat3::IDENTITY))
            };
            self.march(q, at_hit, (from, f64::INFINITY), f64::INFINITY, limit)
        } else {
            let (u, factor) = aberrate_backward(n_w, self.beta);
            let a = energy_w * factor;
            let start = self.boost.apply(Event::new(e.t, e.x - self.origin));
            let o = start.x + u * (from * a);
            let hit = self.intersect(o, u, (limit - from) * a)?;
            let s = hit.s + from * a;
            Some((
                s / a,
                a,
                start.t - s,
                SurfaceHit { s, ..hit },
                DMat3::IDENTITY,
            ))
        }
    }
}

/// The bodies of a scene, for ray queries.
#[derive(Debug, Clone, Default)]
pub struct Bodies {
    /// Every body, in scene order.
    pub bodies: Vec<Body>,
}

impl Bodies {
    /// The nearest hit of the backward null ray E + λ(−e, e n̂) (world frame, `n_w` unit) with
    /// λ in (`from`, `to`).
    pub fn nearest(
        &self,
        e: Event,
        n_w: DVec3,
        energy_w: f64,
        (from, to): (f64, f64),
    ) -> Option<RayHit> {
        let mut best: Option<RayHit> = None;
        for (i, body) in self.bodies.iter().enumerate() {
            let limit = best.as_ref().map_or(to, |b| b.lambda);
            if let Some((lambda, energy, clock, surface, turn)) =
                body.hit(e, n_w, energy_w, from, limit)
            {
                if lambda < limit {
                    let surface = SurfaceHit {
                        normal: turn * surface.normal,
                        ..surface
                    };
                    best = Some(RayHit {
                        lambda,
                        body: i,
                        energy,
                        clock,
                        surface,
                        turn,
                    });
                }
            }
        }
        best
    }

    /// Whether the backward null ray from E along the world unit direction `n_w` meets a body
    /// with world light travel time λ in (`from`, `to`): the light that reaches E from there is
    /// blocked. `skip` is a body that cannot block (one that casts no shadow).
    pub fn blocked(
        &self,
        e: Event,
        n_w: DVec3,
        (from, to): (f64, f64),
        skip: impl Fn(usize) -> bool,
    ) -> bool {
        self.bodies
            .iter()
            .enumerate()
            .any(|(i, body)| !skip(i) && body.blocks(e, n_w, (from, to)))
    }
}

/// A rest-frame hit: distance, point, shading normal, and on a mesh the triangle's corners with
/// their barycentric weights.
#[derive(Debug, Clone, Copy)]
pub struct SurfaceHit {
    /// Rest-frame distance along the ray.
    pub s: f64,
    /// Rest-frame point.
    pub point: DVec3,
    /// Rest-frame unit shading normal (interpolated on a mesh, exact on a builtin).
    pub normal: DVec3,
    /// On a mesh: the triangle's corners and the hit's barycentric weights.
    pub corners: Option<([u32; 3], [f64; 3])>,
}

/// Where a shadow ray leaves a point of a flat triangle of a smooth surface, so that its own
/// neighbouring facets do not shadow it near the terminator: Hanika's offset (J. Hanika,
/// "Hacking the Shadow Terminator", *Ray Tracing Gems II*, ch. 4, 2021). The point
/// p = Σ wᵢ pᵢ is raised onto each corner's tangent plane where it lies below it,
/// qᵢ = p − min(0, (p − pᵢ)·nᵢ) nᵢ, and the result is Σ wᵢ qᵢ: on convex parts a point on the
/// curved surface the vertex normals describe; on flat and concave parts p itself. `positions`
/// and unit `normals` are the mesh's, `corners` and `weights` the point's.
pub fn terminator_offset(
    positions: &[DVec3],
    normals: &[DVec3],
    corners: [u32; 3],
    weights: [f64; 3],
) -> DVec3 {
    let p: DVec3 = (0..3)
        .map(|k| positions[corners[k] as usize] * weights[k])
        .sum();
    (0..3)
        .map(|k| {
            let (c, n) = (corners[k] as usize, normals[corners[k] as usize]);
            let below = (p - positions[c]).dot(n).min(0.0);
            (p - n * below) * weights[k]
        })
        .sum()
}

/// Where the ray `o + s u` (unit `u`, s ≥ 0) is inside the sphere of `radius` about the origin:
/// (s_in, s_out), or `None` if it never is.
pub fn sphere_span(o: DVec3, u: DVec3, radius: f64) -> Option<(f64, f64)> {
    let b = o.dot(u);
    let c = o.length_squared() - radius * radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let s1 = -b + root;
    (s1 >= 0.0).then(|| ((-b - root).max(0.0), s1))
}

/// Steps of one march along a backward ray before it gives up.
const MARCH_STEPS: usize = 20_000;

impl Body {
    /// The first hit of the backward ray (world direction `n_w`, world photon energy
    /// `energy_w`) with an object on a general world line, before observer-frame distance
    /// `limit`: (λ, a = rest-frame photon energy, clock at emission, hit).
    ///
    /// The ray's events E_o + λ(−e_w, e_w n̂_w) are mapped by `q` to the rest offsets q(λ) of
    /// the body points they pass ([`crate::kinematics::Motion::rest_offset`], or the turning
    /// body's [`crate::kinematics::Spin::body_offset`]); the body is seen where the curve q(λ)
    /// first crosses its rest-frame surface, and `at_hit` gives the photon's rest-frame energy
    /// a, the clock and the body's turn there. The march sphere-traces towards the
    /// body's bounding sphere, crosses it in chords of a sixteenth of its radius tested against
    /// the surface (and at most `max_chord` of λ long), and bisects a hit chord down to 10⁻¹⁰ of
    /// the radius.
    pub fn march(
        &self,
        q: impl Fn(f64) -> Option<DVec3>,
        at_hit: impl Fn(f64, &SurfaceHit) -> Option<(f64, f64, DMat3)>,
        (from, to): (f64, f64),
        max_chord: f64,
        limit: f64,
    ) -> Option<(f64, f64, f64, SurfaceHit, DMat3)> {
        let r = self.radius;
        let chord_hit = |a: DVec3, b: DVec3| {
            let len = (b - a).length();
            if len == 0.0 {
                return None;
            }
            self.intersect(a, (b - a) / len, len)
                .map(|h| (h, h.s / len))
        };
        let mut lambda = from;
        let mut here = q(from);
        for _ in 0..MARCH_STEPS {
            if lambda >= limit || lambda > to {
                return None;
            }
            let Some(qa) = here else {
                lambda += r;
                here = q(lambda);
                continue;
            };
            // Speed of q along λ, from a short difference.
            let delta = 1e-6 * r.max(1e-9 * lambda);
            let speed = q(lambda + delta)
                .map_or(1.0, |b| (b - qa).length() / delta)
                .max(1e-12);
            // Sphere tracing only while the gap is large: half of it cannot cross the bounding
            // sphere, whatever lies inside; close to it (where a surface may lie within the
            // last step, as a fine mesh of a sphere does) the chords take over.
            let outside = qa.length() - r;
            if outside > r * 1e-4 {
                lambda += 0.5 * outside / speed;
                here = q(lambda);
                continue;
            }
            let step = (r / 16.0 / speed).min(max_chord);
            let next = lambda + step;
            let Some(qb) = q(next) else {
                lambda = next;
                here = None;
                continue;
            };
            if let Some(first) = chord_hit(qa, qb) {
                // Narrow the chord to the crossing.
                let (mut l0, mut l1, mut a, mut b, mut hit) = (lambda, next, qa, qb, first);
                for _ in 0..60 {
                    if (b - a).length() <= 1e-10 * r {
                        break;
                    }
                    let lm = 0.5 * (l0 + l1);
                    let Some(m) = q(lm) else { break };
                    if let Some(h) = chord_hit(a, m) {
                        (l1, b, hit) = (lm, m, h);
                    } else if let Some(h) = chord_hit(m, b) {
                        (l0, a, hit) = (lm, m, h);
                    } else {
                        break;
                    }
                }
                let (h, f) = hit;
                let lambda_hit = l0 + (l1 - l0) * f;
                if lambda_hit >= limit {
                    return None;
                }
                let (a, clock, turn) = at_hit(lambda_hit, &h)?;
                return Some((lambda_hit, a, clock, h, turn));
            }
            lambda = next;
            here = Some(qb);
        }
        None
    }

    /// Whether the backward null ray E + λ(−1, n̂) meets the body with λ in (`from`, `to`): on an
    /// inertial body that does not turn, the rest-frame ray tested for any hit ([`Bvh::any`]);
    /// else its first hit.
    ///
    /// An inertial body is first culled in the world frame: at world time t its points lie
    /// within its rest radius R of its origin's place X₀ + βt (contraction only shortens
    /// offsets), and the ray's point at λ is p + λw from there, p = x_E − X₀ − βt_E,
    /// w = n̂ + β; where the nearest point of that segment is farther than R, no point of the
    /// body is ever on the ray.
    ///
    /// A body on an accelerated or keyframed world line that is inertial before some world
    /// time t₀ ([`Motion::inertial_before`]) is marched only until the ray reaches t₀, and
    /// the rest of the ray is tested as against an inertial body (a distant light's ray runs
    /// back for ever).
    fn blocks(&self, e: Event, n_w: DVec3, (from, to): (f64, f64)) -> bool {
        let (Surface::Mesh(bvh), None, None) = (&self.surface, &self.spin, &self.motion) else {
            if let (Some((t0, line)), None) = (
                self.motion.as_ref().and_then(Motion::inertial_before),
                &self.spin,
            ) {
                let start = e.t - t0;
                // (Without contraction only a body at rest has the inertial body's shape.)
                if start < to && (self.contracted || line.beta.is_zero()) {
                    let before = start > from
                        && self
                            .hit(e, n_w, 1.0, from, start)
                            .is_some_and(|h| h.0 < start);
                    // The rest of the ray in the rest frame of the inertial world line.
                    let from = from.max(start);
                    let (u, a) = aberrate_backward(n_w, line.beta);
                    let rest = Boost::new(line.beta).apply(Event::new(e.t, e.x - line.origin));
                    return before
                        || self
                            .intersect(rest.x + u * (from * a), u, (to - from) * a)
                            .is_some();
                }
            }
            return self.hit(e, n_w, 1.0, from, to).is_some_and(|h| h.0 < to);
        };
        let beta = self.beta.vector();
        let (p, w) = (e.x - self.origin - beta * e.t, n_w + beta);
        let nearest = (-p.dot(w) / w.length_squared()).clamp(from, to.min(f64::MAX));
        // A margin far above the rounding of either side.
        if (p + w * nearest).length_squared() > (self.radius * (1.0 + 1e-9)).powi(2) {
            return false;
        }
        // As in `hit`: the ray in the body's rest frame, λ scaled by the photon's energy there.
        let (u, a) = aberrate_backward(n_w, self.beta);
        let start = self.boost.apply(Event::new(e.t, e.x - self.origin));
        let o = start.x + u * (from * a);
        let limit = (to - from) * a;
        sphere_span(o, u, self.radius).is_some_and(|(s0, _)| s0 < limit) && bvh.any(o, u, limit)
    }

    /// Nearest rest-frame hit of the ray `o + s u` with s in (0, `limit`).
    pub fn intersect(&self, o: DVec3, u: DVec3, limit: f64) -> Option<SurfaceHit> {
        match &self.surface {
            Surface::Mesh(bvh) => {
                let hit = bvh.nearest(o, u, limit)?;
                let t = self.triangles[hit.triangle];
                let [b1, b2] = hit.uv;
                let w = [1.0 - b1 - b2, b1, b2];
                let normal = (0..3)
                    .map(|k| self.normals[t[k] as usize] * w[k])
                    .sum::<DVec3>()
                    .try_normalize()
                    .unwrap_or(DVec3::Y);
                Some(SurfaceHit {
                    s: hit.distance,
                    point: o + u * hit.distance,
                    normal,
                    corners: Some((t, w)),
                })
            }
            Surface::Exact {
                shape,
                scale,
                rotation,
            } => {
                // Local coordinates: undo rotation, then scale. Distances stay those of the
                // rest frame because the local direction is not renormalised.
                let inv = rotation.transpose();
                let lo = (inv * o) / *scale;
                let lu = (inv * u) / *scale;
                let (s, local_normal) = match shape {
                    Builtin::Sphere => unit_sphere(lo, lu)?,
                    _ => unit_cube(lo, lu)?,
                };
                if s >= limit {
                    return None;
                }
                let normal = (*rotation * (local_normal / *scale))
                    .try_normalize()
                    .unwrap_or(DVec3::Y);
                Some(SurfaceHit {
                    s,
                    point: o + u * s,
                    normal,
                    corners: None,
                })
            }
        }
    }
}

/// Nearest positive hit of o + s d with the unit sphere, and the outward normal there.
fn unit_sphere(o: DVec3, d: DVec3) -> Option<(f64, DVec3)> {
    let a = d.length_squared();
    let b = o.dot(d);
    let c = o.length_squared() - 1.0;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -(b + b.signum() * disc.sqrt());
    let (s0, s1) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        let (x, y) = (q / a, c / q);
        (x.min(y), x.max(y))
    };
    let s = if s0 > 0.0 { s0 } else { s1 };
    (s > 0.0).then(|| (s, o + d * s))
}

/// Nearest positive hit of o + s d with the cube [-1, 1]³ (slabs), and the face normal there.
fn unit_cube(o: DVec3, d: DVec3) -> Option<(f64, DVec3)> {
    let inv = d.recip();
    let a = (DVec3::splat(-1.0) - o) * inv;
    let b = (DVec3::ONE - o) * inv;
    let near = a.min(b);
    let far = a.max(b);
    let t0 = near.max_element();
    let t1 = far.min_element();
    if t0 > t1 || t1 <= 0.0 {
        return None;
    }
    // From outside the entry face, from inside the exit face.
    let (s, v) = if t0 > 0.0 { (t0, near) } else { (t1, far) };
    let axis = if v.x == s {
        0
    } else if v.y == s {
        1
    } else {
        2
    };
    let mut n = DVec3::ZERO;
    n[axis] = (o[axis] + d[axis] * s).signum();
    Some((s, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_shapes_hit_where_they_should() {
        // Unit sphere from z = 5 straight in: distance 4, normal +z; from inside: distance 1.
        let (s, n) = unit_sphere(DVec3::new(0.0, 0.0, 5.0), DVec3::new(0.0, 0.0, -1.0)).unwrap();
        assert!((s - 4.0).abs() < 1e-12 && (n - DVec3::Z).length() < 1e-12);
        let (s, _) = unit_sphere(DVec3::ZERO, DVec3::X).unwrap();
        assert!((s - 1.0).abs() < 1e-12);
        assert!(unit_sphere(DVec3::new(0.0, 2.0, 5.0), DVec3::new(0.0, 0.0, -1.0)).is_none());
        // Cube: the +x face from outside, the far face from inside.
        let (s, n) = unit_cube(DVec3::new(3.0, 0.2, 0.1), DVec3::new(-1.0, 0.0, 0.0)).unwrap();
        assert!((s - 2.0).abs() < 1e-12 && n == DVec3::X);
        let (s, n) = unit_cube(DVec3::ZERO, DVec3::new(0.0, -1.0, 0.0)).unwrap();
        assert!((s - 1.0).abs() < 1e-12 && n == DVec3::new(0.0, -1.0, 0.0));
        assert!(unit_cube(DVec3::new(3.0, 2.0, 0.0), DVec3::new(-1.0, 0.0, 0.0)).is_none());
    }

    fn builtin(shape: Builtin, segments: u32) -> crate::mesh::Mesh {
        // With texture coordinates where the builtin has them: split along the seam.
        if shape.has_uvs() {
            shape.textured_mesh(segments).unwrap()
        } else {
            shape.mesh(segments).unwrap()
        }
    }

    /// A body at rest at the origin made of `m`, marked convex as `convex`.
    fn body(m: &crate::mesh::Mesh, convex: bool) -> Body {
        let motion = Motion::Inertial(crate::kinematics::Inertial {
            origin: DVec3::ZERO,
            beta: Beta::ZERO,
        });
        Body::new(BodyInput {
            beta: Beta::ZERO,
            origin: DVec3::ZERO,
            motion: &motion,
            spin: None,
            contracted: true,
            positions: &m.positions,
            triangles: &m.triangles,
            normals: vec![DVec3::Y; m.positions.len()],
            exact: None,
            convex,
        })
    }

    #[test]
    fn a_ray_leaving_a_facet_of_a_convex_body_misses_it() {
        // `Body::leaves` against the body's own BVH: rays from points on or just above a
        // tessellated sphere's facets, in every direction. Whenever it answers "misses" the
        // BVH finds no hit; it does answer so for many rays, never for one entering the facet's
        // plane, and never on a body that is not convex.
        let m = builtin(Builtin::Sphere, 16);
        let sphere = body(&m, false);
        assert!(sphere.convex, "the tessellated sphere passes is_convex");
        let not_convex = Body {
            convex: false,
            ..body(&m, false)
        };
        let bvh = Bvh::new(&m.positions, &m.triangles);
        let mut seed = 7u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut leaving, mut hits_otherwise) = (0, 0);
        for t in m.triangles.iter() {
            let Some(facet) = facet_of(&m.positions, *t) else {
                continue;
            };
            let n = facet.0;
            for k in 0..8 {
                let w = [next(), next(), next()];
                let sum: f64 = w.iter().sum();
                let p: DVec3 = (0..3)
                    .map(|k| m.positions[t[k] as usize] * (w[k] / sum))
                    .sum();
                let o = p + n * (1e-6 * f64::from(k % 2));
                let u = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
                let hit = bvh.any(o, u, 10.0);
                let leaves = sphere.leaves(Some(facet), o, u);
                assert!(!not_convex.leaves(Some(facet), o, u));
                assert!(!sphere.leaves(None, o, u));
                if leaves {
                    leaving += 1;
                    assert!(!hit, "a ray said to leave the body met it");
                    assert!(n.dot(u) > 0.0);
                } else if hit {
                    hits_otherwise += 1;
                }
            }
        }
        assert!(
            leaving > 300 && hits_otherwise > 500,
            "{leaving} {hits_otherwise}"
        );
    }
}
