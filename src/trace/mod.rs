//! The exact reference: a special-relativistic ray tracer on the same scenes and colour model.
//!
//! Per pixel sample, the observer's backward null ray leaves the observation event E_o along
//! the observer-frame direction n̂ through the sample: the events E_o + λ(−1, n̂), λ ≥ 0 the
//! light travel time in the observer frame. For each object the ray is carried into the
//! object's rest frame, where the object is static: E_o with the full boost
//! ([`crate::kinematics::Boost`]) and the direction by aberration
//! ([`crate::kinematics::aberrate_backward`], first into the world frame, then into the rest
//! frame), which also gives the photon's rest-frame energy a = γ_o(1 − β_o·n̂) · γ(1 + β·n̂_w)
//! relative to its observed energy 1. There the ray is the straight line x′₀ + s û, emitted at
//! rest-frame time t′₀ − s, and meets the rest-frame mesh (through a BVH, [`bvh`]) or the exact
//! builtin sphere or cube at rest distance s, i.e. at λ = s/a. The object seen is the one with
//! the smallest λ — the most recent emission on the past light cone. Its colour is the object's
//! colour model ([`crate::shading::ColourPlan::observed_at`]) at the hit point — rest-frame
//! normal and albedo interpolated from the mesh's vertices (or the exact surface normal) —
//! seen with the exact per-sample Doppler factor D = 1/a.
//!
//! This is the model of Hsiung & Dunn ("Visualizing relativistic effects in spacetime",
//! Supercomputing '89) and of later relativistic ray tracers (rela-tracer, Backlight), here
//! exactly for relexport's scenes: inertial objects, a moving observer, infinitely distant
//! lights shaded in each rest frame, clock patterns lit by each hit point's own clock reading.
//! Accelerated and keyframed objects have no single rest frame: there the ray is marched
//! through the body's own rest coordinates along the ray
//! ([`crate::kinematics::Motion::rest_offset`]) — sphere tracing to the body's bounding sphere,
//! then chords of a sixteenth of its radius tested against the rest-frame surface and bisected
//! at the crossing — with D from the hit point's velocity at emission. A spinning body is
//! marched the same way through its own turning axes: each event of the ray is carried into
//! the origin's rest frame and turned back by the body's angle then
//! ([`crate::kinematics::Spin::body_offset`]); a hit's D comes from that point's full velocity
//! at emission, its clock from its own proper time, and its normal is turned as the body was
//! then. Not modelled yet:
//! shadows and inter-reflection (the mesh pipeline has none either), and the
//! `contraction = false` / `light_delay = false` teaching switches (a tracer of the real light
//! cone has no such switches; [`Tracer::new`] refuses such scenes).

pub mod bvh;

use crate::camera::Camera;
use crate::kinematics::{aberrate_backward, Beta, BodyPoint, Boost, Event, SpinningBody};
use crate::mesh::Builtin;
use crate::raster::Image;
use crate::scene::MeshSource;
use crate::shading::ColourPlan;
use crate::Plan;
use bvh::Bvh;
use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;

/// How objects' surfaces are intersected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Geometry {
    /// The rest-frame triangle mesh, through a BVH: the same surface the mesh pipeline draws.
    Mesh,
    /// Builtin spheres and cubes as the exact surfaces they approximate (other meshes as
    /// triangles).
    Analytic,
}

/// How a mesh hit is shaded in its rest frame (before the exact Doppler shift).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shading {
    /// The colour model evaluated at the hit with the interpolated vertex normal: the smooth
    /// surface the mesh stands for.
    Smooth,
    /// The colour model evaluated at the triangle's corners and interpolated (as the mesh
    /// pipeline interpolates rest-frame shading), then shifted with the hit's own exact D: the
    /// comparison then measures only what relativity does to the mesh pipeline (chords, D
    /// interpolated across faces), not Gouraud shading.
    Vertex,
}

/// Options of [`Tracer`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceOptions {
    /// Samples per pixel along each axis, on a regular grid inside the pixel (1: the pixel
    /// centre, as the preview rasterizer samples). Default value: 2 (4 samples per pixel).
    pub samples: u32,
    /// Image size, or `None` for the scene's resolution (same field of view).
    /// Default value: `None`.
    pub size: Option<[u32; 2]>,
    /// Surfaces. Default value: [`Geometry::Mesh`].
    pub geometry: Geometry,
    /// Rest-frame shading of mesh hits (exact surfaces are always smooth).
    /// Default value: [`Shading::Smooth`].
    pub shading: Shading,
}

impl TraceOptions {
    /// The defaults.
    pub const DEFAULT: TraceOptions = TraceOptions {
        samples: 2,
        size: None,
        geometry: Geometry::Mesh,
        shading: Shading::Smooth,
    };
}

impl Default for TraceOptions {
    fn default() -> Self {
        TraceOptions::DEFAULT
    }
}

/// Why a scene cannot be traced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TraceError {
    /// An effect the tracer cannot switch off is off.
    Unsupported(&'static str),
    /// `samples` is 0.
    NoSamples,
    /// An object's mesh has a shape animation, which the tracer does not follow (its name).
    ShapeAnimation(String),
}

impl std::fmt::Display for TraceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TraceError::Unsupported(what) => write!(
                f,
                "the reference tracer follows real light cones and cannot trace with {what}"
            ),
            TraceError::NoSamples => write!(f, "at least one sample per pixel is needed"),
            TraceError::ShapeAnimation(name) => write!(
                f,
                "object {}: the reference tracer does not follow shape animation (morph targets)",
                crate::scene::quoted(name)
            ),
        }
    }
}

impl std::error::Error for TraceError {}

/// What a ray sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index of the object.
    pub object: usize,
    /// Light travel time in the observer frame (internal units), = distance of the apparent
    /// position from the observer.
    pub light_time: f64,
    /// Doppler factor D = ν_obs/ν_emit.
    pub doppler: f64,
    /// Rest-frame time of emission (the object's clock, internal units).
    pub clock: f64,
    /// The hit point in the object's rest frame, relative to its origin.
    pub rest_point: DVec3,
    /// The rest-frame unit normal used for shading.
    pub normal: DVec3,
    /// Observed colour: unclamped linear sRGB.
    pub color: DVec3,
}

/// A traced image: linear HDR colour, the fraction of samples that hit an object, and the mean
/// Doppler factor of the samples that did (0 where none did).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear HDR RGB per pixel (mean over samples; background black), row-major from the top.
    pub color: Vec<[f32; 3]>,
    /// Fraction of the pixel's samples that hit an object.
    pub coverage: Vec<f32>,
    /// Mean D over the samples that hit.
    pub doppler: Vec<f32>,
}

impl TraceImage {
    /// As a raster [`Image`] (coverage 1 where at least half the samples hit), for the image
    /// encoders.
    pub fn to_image(&self) -> Image {
        Image {
            width: self.width,
            height: self.height,
            color: self.color.clone(),
            coverage: self.coverage.iter().map(|&c| u32::from(c >= 0.5)).collect(),
        }
    }
}

#[derive(Debug, Clone)]
enum Surface {
    Mesh(Bvh),
    /// A builtin in its own coordinates ([-1, 1]³), with the scale-then-rotate map into the rest
    /// frame.
    Exact {
        shape: Builtin,
        scale: DVec3,
        rotation: DMat3,
    },
}

#[derive(Debug, Clone)]
struct TraceObject {
    beta: Beta,
    boost: Boost,
    origin: DVec3,
    /// Accelerated or keyframed: the world line to march along (inertial objects: `None`).
    motion: Option<crate::kinematics::Motion>,
    /// Spinning: the origin's world line and the rotation, to march along (else `None`).
    spin: Option<SpinningBody>,
    /// Whether offsets are contracted (the `contraction` effect).
    contracted: bool,
    /// Radius of a sphere about the origin holding the rest-frame mesh.
    radius: f64,
    surface: Surface,
    triangles: Vec<[u32; 3]>,
    normals: Vec<DVec3>,
    albedo: Option<Vec<DVec3>>,
    /// A textured object's albedo texture, texture coordinates and texel factor.
    texture: Option<(std::sync::Arc<crate::mesh::Texture>, Vec<DVec2>, DVec3)>,
    /// Its emissive texture and the colour model of its texels.
    emission: Option<(std::sync::Arc<crate::mesh::Texture>, ColourPlan)>,
    colour: ColourPlan,
}

/// The reference tracer of one scene (built once; any frame can then be traced).
#[derive(Debug, Clone)]
pub struct Tracer<'a> {
    plan: &'a Plan,
    camera: Camera,
    samples: u32,
    shading: Shading,
    objects: Vec<TraceObject>,
}

impl<'a> Tracer<'a> {
    /// Prepares the scene of `plan`: per object its rest-frame surface (BVH or exact shape) and
    /// its colour model for arbitrary points.
    ///
    /// # Errors
    /// [`TraceError::Unsupported`] when `contraction` or `light_delay` is off;
    /// [`TraceError::NoSamples`] for `samples = 0`; [`TraceError::ShapeAnimation`] for a mesh
    /// with morph targets.
    pub fn new(plan: &'a Plan, options: &TraceOptions) -> Result<Tracer<'a>, TraceError> {
        let effects = &plan.scene.effects;
        if let Some(i) = (0..plan.objects.len()).find(|&i| plan.mesh(i).morph.is_some()) {
            return Err(TraceError::ShapeAnimation(
                plan.scene.objects[i].name.clone(),
            ));
        }
        if !effects.contraction {
            return Err(TraceError::Unsupported("contraction = false"));
        }
        if !effects.light_delay {
            return Err(TraceError::Unsupported("light_delay = false"));
        }
        if options.samples == 0 {
            return Err(TraceError::NoSamples);
        }

        let mut camera = Camera::from_observer(&plan.scene.observer);
        if let Some([w, h]) = options.size {
            camera = camera.with_size(w, h);
        }
        let objects = plan
            .objects
            .iter()
            .enumerate()
            .map(|(i, obj)| {
                let spec = &plan.scene.objects[i];
                // A texture is looked up through the mesh's own coordinates.
                let exact = match (&spec.mesh, options.geometry) {
                    _ if obj.texture().is_some() => None,
                    (
                        MeshSource::Builtin {
                            shape: shape @ (Builtin::Sphere | Builtin::Cube),
                            ..
                        },
                        Geometry::Analytic,
                    ) => Some(*shape),
                    _ => None,
                };
                let surface = match exact {
                    Some(shape) => Surface::Exact {
                        shape,
                        scale: spec.scale,
                        rotation: spec.rotation(),
                    },
                    None => Surface::Mesh(Bvh::new(obj.rest_positions(), obj.triangles())),
                };
                TraceObject {
                    beta: obj.beta,
                    boost: Boost::new(obj.beta),
                    origin: obj.origin(),
                    motion: (!obj.motion().is_inertial()).then(|| obj.motion().clone()),
                    spin: spec.turn(plan.scene.c).map(|turn| SpinningBody {
                        origin: obj.origin(),
                        beta: obj.beta,
                        spin: turn,
                        acceleration: spec.motion.carrier(),
                    }),
                    contracted: effects.contraction,
                    radius: obj
                        .rest_positions()
                        .iter()
                        .map(|r| r.length())
                        .fold(0.0, f64::max)
                        * (1.0 + 1e-6)
                        + 1e-12,
                    surface,
                    triangles: obj.triangles().to_vec(),
                    normals: plan.rest_normals(i),
                    albedo: plan
                        .colours_per_vertex(i)
                        .then(|| plan.mesh(i).colors.clone().unwrap_or_default()),
                    texture: obj
                        .texture()
                        .map(|(t, uvs, factor)| (t.clone(), uvs.to_vec(), factor)),
                    emission: obj
                        .emission_texture()
                        .map(|(t, plan)| (t.clone(), plan.clone())),
                    colour: plan.point_colour_plan(i),
                }
            })
            .collect();
        Ok(Tracer {
            plan,
            camera,
            samples: options.samples,
            shading: options.shading,
            objects,
        })
    }

    /// The camera the tracer renders with.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The observer-frame unit direction through image point `p` (pixels, top-left origin), the
    /// camera as `look` and `up` orient it.
    pub fn direction(&self, p: DVec2) -> DVec3 {
        Self::direction_of(&self.camera, p)
    }

    /// The observer-frame unit direction through image point `p` of camera `c`.
    fn direction_of(c: &Camera, p: DVec2) -> DVec3 {
        let f = 1.0 / (c.fov_y / 2.0).tan();
        let aspect = f64::from(c.width) / f64::from(c.height);
        let x = (2.0 * p.x / f64::from(c.width) - 1.0) * aspect / f;
        let y = (1.0 - 2.0 * p.y / f64::from(c.height)) / f;
        (c.rotation * DVec3::new(x, y, -1.0)).normalize()
    }

    /// What the observer sees at proper time `tau` (scene time units) in the observer-frame
    /// unit direction `n`: the nearest emission on the past light cone, or `None`.
    pub fn ray(&self, tau: f64, n: DVec3) -> Option<Hit> {
        self.ray_from(&self.plan.observation(tau), n)
    }

    fn ray_from(&self, observation: &crate::frame::Observation, n: DVec3) -> Option<Hit> {
        let e_o = observation.event;
        // Into the world frame (which moves with −β_o relative to the observer).
        let (n_w, energy_w) = aberrate_backward(n, observation.beta.reversed());
        let mut best: Option<(f64, usize, f64, f64, SurfaceHit, DMat3)> = None;
        for (i, obj) in self.objects.iter().enumerate() {
            let limit = best.as_ref().map_or(f64::INFINITY, |b| b.0);
            // The ray's world event at observer-frame distance λ.
            let event = |lambda: f64| {
                Event::new(e_o.t - energy_w * lambda, e_o.x + n_w * (energy_w * lambda))
            };
            let seen = |velocity: DVec3| {
                let b = Beta::new(velocity).ok()?;
                Some(energy_w * aberrate_backward(n_w, b).1)
            };
            let marched = if let Some(body) = &obj.spin {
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
                if let Some((_, alpha)) = body.acceleration {
                    // Comoving time runs at most 1/(1 − α r) as fast as world time near the body:
                    // chords that turn it by at most 1/256 rad there.
                    let slowest = (1.0 - alpha * obj.radius).max(1e-3);
                    let max_chord = slowest / (256.0 * body.spin.max_rate() * energy_w).max(1e-300);
                    obj.march(q, at_hit, (0.0, f64::INFINITY), max_chord, limit)
                } else {
                    // In the origin's rest frame the ray is straight and the body stays inside
                    // its bounding sphere whatever its turn: march only where the ray is inside.
                    let (u, factor) = aberrate_backward(n_w, obj.beta);
                    let a = energy_w * factor;
                    let start = body.to_rest(e_o);
                    let Some((s0, s1)) = sphere_span(start.x, u, obj.radius) else {
                        continue;
                    };
                    // Chords short enough that the turn bends none of them by more than ~10⁻⁶
                    // of the radius (a turn of 1/256 rad per chord), so no grazing crossing is
                    // missed.
                    let max_chord = 1.0 / (256.0 * body.spin.max_rate() * a).max(1e-300);
                    obj.march(q, at_hit, (s0 / a, s1 / a), max_chord, limit)
                }
            } else if let Some(motion) = &obj.motion {
                let q = |lambda: f64| {
                    let e = event(lambda);
                    motion.rest_offset(e.x, e.t, obj.contracted)
                };
                let at_hit = |lambda: f64, h: &SurfaceHit| {
                    let state = motion.point(h.point, event(lambda).t, obj.contracted);
                    Some((seen(state.velocity)?, state.clock, DMat3::IDENTITY))
                };
                obj.march(q, at_hit, (0.0, f64::INFINITY), f64::INFINITY, limit)
            } else {
                let (u, factor) = aberrate_backward(n_w, obj.beta);
                let a = energy_w * factor;
                let start = obj.boost.apply(Event::new(e_o.t, e_o.x - obj.origin));
                if let Some(hit) = obj.intersect(start.x, u, limit * a) {
                    let lambda = hit.s / a;
                    if best.as_ref().is_none_or(|b| lambda < b.0) {
                        best = Some((lambda, i, a, start.t - hit.s, hit, DMat3::IDENTITY));
                    }
                }
                continue;
            };
            if let Some((lambda, a, clock, hit, turn)) = marched {
                best = Some((lambda, i, a, clock, hit, turn));
            }
        }
        let (light_time, object, a, clock, hit, turn) = best?;
        // A turning body's normals as it had turned at the emission.
        let hit = SurfaceHit {
            normal: turn * hit.normal,
            ..hit
        };
        let (rest_point, normal) = (hit.point, hit.normal);
        let obj = &self.objects[object];
        let doppler = 1.0 / a;
        let albedo_of = |v: u32| {
            obj.albedo
                .as_ref()
                .map_or(crate::shading::DEFAULT_ALBEDO, |c| c[v as usize])
        };
        let color = match (self.shading, hit.corners) {
            (Shading::Vertex, Some((t, w))) => (0..3)
                .map(|k| {
                    let v = t[k];
                    obj.colour
                        .observed_at(turn * obj.normals[v as usize], albedo_of(v), doppler)
                        * w[k]
                })
                .sum(),
            _ => {
                let uv = match (&obj.texture, hit.corners) {
                    (Some((_, uvs, _)), Some((t, w))) => {
                        Some((0..3).map(|k| uvs[t[k] as usize] * w[k]).sum::<DVec2>())
                    }
                    _ => None,
                };
                let albedo = match (&obj.texture, &obj.albedo, hit.corners, uv) {
                    // The texture at the hit's own coordinates.
                    (Some((texture, _, factor)), _, _, Some(uv)) => texture.sample(uv) * *factor,
                    (None, Some(colors), Some((t, w)), _) => {
                        (0..3).map(|k| colors[t[k] as usize] * w[k]).sum()
                    }
                    _ => crate::shading::DEFAULT_ALBEDO,
                };
                let glow = match (&obj.emission, uv) {
                    (Some((texture, plan)), Some(uv)) => {
                        plan.observed_at(normal, texture.sample(uv), doppler)
                    }
                    _ => DVec3::ZERO,
                };
                obj.colour.observed_at(normal, albedo, doppler) + glow
            }
        };
        // Clock hands: lit by the hit point's own clock reading at emission.
        let plan_object = &self.plan.objects[object];
        let color = if plan_object.has_patterns() {
            color + plan_object.pattern_colour(rest_point, clock / self.plan.scene.c, doppler)
        } else {
            color
        };
        Some(Hit {
            object,
            light_time,
            doppler,
            clock,
            rest_point,
            normal,
            color: if color.is_finite() {
                color
            } else {
                DVec3::ZERO
            },
        })
    }

    /// Traces frame `k`, rows in parallel, calling `on_row` after each row.
    pub fn trace(&self, k: u32, on_row: &(dyn Fn() + Sync)) -> TraceImage {
        let tau = self.plan.scene.time.observer_time(k);
        let observation = self.plan.observation(tau);
        // A turning camera points where it points in this frame.
        let camera = Camera {
            rotation: crate::camera::observer_rotation(&self.plan.scene.observer, tau),
            ..self.camera
        };
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        let s = self.samples;
        let n = f64::from(s * s);
        let rows: Vec<Vec<([f32; 3], f32, f32)>> = (0..h)
            .into_par_iter()
            .map(|y| {
                let row = (0..w)
                    .map(|x| {
                        let (mut rgb, mut hits, mut d) = (DVec3::ZERO, 0u32, 0.0);
                        for j in 0..s {
                            for i in 0..s {
                                let p = DVec2::new(
                                    x as f64 + (f64::from(i) + 0.5) / f64::from(s),
                                    y as f64 + (f64::from(j) + 0.5) / f64::from(s),
                                );
                                if let Some(hit) =
                                    self.ray_from(&observation, Self::direction_of(&camera, p))
                                {
                                    rgb += hit.color;
                                    hits += 1;
                                    d += hit.doppler;
                                }
                            }
                        }
                        let mean_d = if hits > 0 { d / f64::from(hits) } else { 0.0 };
                        (
                            (rgb / n).as_vec3().to_array(),
                            (f64::from(hits) / n) as f32,
                            mean_d as f32,
                        )
                    })
                    .collect();
                on_row();
                row
            })
            .collect();
        let mut img = TraceImage {
            width: w as u32,
            height: h as u32,
            color: Vec::with_capacity(w * h),
            coverage: Vec::with_capacity(w * h),
            doppler: Vec::with_capacity(w * h),
        };
        for (c, cov, d) in rows.into_iter().flatten() {
            img.color.push(c);
            img.coverage.push(cov);
            img.doppler.push(d);
        }
        img
    }
}

/// A rest-frame hit: distance, point, shading normal, and on a mesh the triangle's corners with
/// their barycentric weights.
#[derive(Debug, Clone, Copy)]
struct SurfaceHit {
    s: f64,
    point: DVec3,
    normal: DVec3,
    corners: Option<([u32; 3], [f64; 3])>,
}

/// Where the ray `o + s u` (unit `u`, s ≥ 0) is inside the sphere of `radius` about the origin:
/// (s_in, s_out), or `None` if it never is.
fn sphere_span(o: DVec3, u: DVec3, radius: f64) -> Option<(f64, f64)> {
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

impl TraceObject {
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
    fn march(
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

    /// Nearest rest-frame hit of the ray `o + s u` with s in (0, `limit`).
    fn intersect(&self, o: DVec3, u: DVec3, limit: f64) -> Option<SurfaceHit> {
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

/// How a rasterized frame of the mesh pipeline differs from the traced one (same frame, camera
/// and size).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agreement {
    /// Pixels the tracer sees covered (at least half of its samples hit).
    pub object_pixels: usize,
    /// Pixels whose coverage differs (covered in one image, not in the other), as a fraction of
    /// `object_pixels`.
    pub coverage_mismatch: f64,
    /// Interior pixels compared for colour: fully covered in both images, and so are their
    /// eight neighbours (no edge pixel, whose colour depends on anti-aliasing).
    pub compared_pixels: usize,
    /// Mean relative luminance error |Y_mesh − Y_traced| / max(Y_traced, Y_floor) over the
    /// compared pixels, Y = 0.2126 R + 0.7152 G + 0.0722 B (linear sRGB, ITU-R BT.709), Y_floor
    /// 1 % of the traced mean so that black pixels do not divide by zero.
    pub luminance_error_mean: f64,
    /// The 99th percentile of that error.
    pub luminance_error_p99: f64,
}

/// Compares a rasterized frame with the traced one.
///
/// # Panics
/// If the two images differ in size (a caller bug).
pub fn agreement(traced: &TraceImage, raster: &Image) -> Agreement {
    assert_eq!(
        (traced.width, traced.height),
        (raster.width, raster.height),
        "images of the same size"
    );
    let (w, h) = (traced.width as usize, traced.height as usize);
    let t_cov = |i: usize| traced.coverage[i] >= 0.5;
    let r_cov = |i: usize| raster.coverage[i] != 0;
    let object_pixels = (0..w * h).filter(|&i| t_cov(i)).count();
    let mismatched = (0..w * h).filter(|&i| t_cov(i) != r_cov(i)).count();
    let lum = |c: [f32; 3]| {
        0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2])
    };
    let mut pairs = Vec::new();
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let interior = (0..3).all(|dy| {
                (0..3).all(|dx| {
                    let j = (y + dy - 1) * w + x + dx - 1;
                    traced.coverage[j] == 1.0 && r_cov(j)
                })
            });
            if interior {
                let i = y * w + x;
                pairs.push((lum(raster.color[i]), lum(traced.color[i])));
            }
        }
    }
    let mean_traced = pairs.iter().map(|p| p.1).sum::<f64>() / pairs.len().max(1) as f64;
    let floor = (0.01 * mean_traced).max(f64::MIN_POSITIVE);
    let mut errors: Vec<f64> = pairs
        .iter()
        .map(|(m, t)| (m - t).abs() / t.max(floor))
        .collect();
    errors.sort_by(f64::total_cmp);
    let p99 = if errors.is_empty() {
        0.0
    } else {
        errors[((errors.len() - 1) as f64 * 0.99).round() as usize]
    };
    Agreement {
        object_pixels,
        coverage_mismatch: mismatched as f64 / object_pixels.max(1) as f64,
        compared_pixels: errors.len(),
        luminance_error_mean: errors.iter().sum::<f64>() / errors.len().max(1) as f64,
        luminance_error_p99: p99,
    }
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
}
