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
//! rest-frame time t′₀ − s, and meets the rest-frame mesh (through a BVH, [`crate::occlusion::bvh`]; the ray queries are [`crate::occlusion`]'s) or the exact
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
//! then. An object lit point by point (point lamps, shadows, a changing rest frame) is lit at
//! each sample's own emission event through the plan's [`crate::frame::LightField`], its shadow
//! rays tested against this tracer's surfaces (exact builtins with [`Geometry::Analytic`]). Not
//! modelled: inter-reflection (the mesh pipeline has none either), and the
//! `contraction = false` / `light_delay = false` teaching switches (a tracer of the real light
//! cone has no such switches; [`Tracer::new`] refuses such scenes).

use crate::camera::Camera;
use crate::kinematics::{aberrate_backward, Beta, Event};
use crate::mesh::Builtin;
use crate::occlusion::{Bodies, RayHit};
use crate::raster::Image;
use crate::scene::MeshSource;
use crate::shading::ColourPlan;
use crate::shading::Incidence;
use crate::Plan;
use glam::{DVec2, DVec3};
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

/// How one body looks: what the tracer needs besides its geometry.
#[derive(Debug, Clone)]
struct Look {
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
    bodies: Bodies,
    looks: Vec<Look>,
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
        let bodies = plan.bodies(|i| {
            let spec = &plan.scene.objects[i];
            // A texture is looked up through the mesh's own coordinates.
            match (&spec.mesh, options.geometry) {
                _ if plan.objects[i].texture().is_some() => None,
                (MeshSource::Builtin { shape, .. }, Geometry::Analytic)
                    if matches!(shape, Builtin::Sphere | Builtin::Cube) =>
                {
                    Some((*shape, spec.scale, spec.rotation()))
                }
                _ => None,
            }
        });
        let looks = plan
            .objects
            .iter()
            .enumerate()
            .map(|(i, obj)| Look {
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
            })
            .collect();
        Ok(Tracer {
            plan,
            camera,
            samples: options.samples,
            shading: options.shading,
            bodies,
            looks,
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
        let RayHit {
            lambda: light_time,
            body: object,
            energy: a,
            clock,
            surface: hit,
            turn,
        } = self
            .bodies
            .nearest(e_o, n_w, energy_w, (0.0, f64::INFINITY))?;
        let (rest_point, normal) = (hit.point, hit.normal);
        let obj = &self.looks[object];
        let normals = &self.bodies.bodies[object].normals;
        let doppler = 1.0 / a;
        let albedo_of = |v: u32| {
            obj.albedo
                .as_ref()
                .map_or(crate::shading::DEFAULT_ALBEDO, |c| c[v as usize])
        };
        // The hit's emission event, and how its lights reach it there (its own shadow rays
        // against this tracer's surfaces).
        let e = Event::new(
            e_o.t - energy_w * light_time,
            e_o.x + n_w * (energy_w * light_time),
        );
        let shade = |normal: DVec3, albedo: DVec3| match self.plan.light_field() {
            Some(field) if obj.colour.is_lit_per_point() => {
                let plan_object = &self.plan.objects[object];
                let velocity = plan_object
                    .motion()
                    .point(rest_point, e.t, self.plan.scene.effects.contraction)
                    .velocity;
                let beta = Beta::new(velocity).unwrap_or(Beta::ZERO);
                let mut inc = vec![Incidence::DARK; field.len()];
                let occluders = field.shadows_on().then_some(&self.bodies);
                // A hit on a facet sends its own body's shadow ray from Hanika's offset point.
                let rest = match hit.corners {
                    Some((t, w)) => crate::occlusion::terminator_offset(
                        plan_object.rest_positions(),
                        normals,
                        t,
                        w,
                    ),
                    None => rest_point,
                };
                let own = crate::frame::Own {
                    index: object,
                    rest,
                    turn,
                    facet: hit.corners.and_then(|(t, _)| {
                        crate::occlusion::facet_of(plan_object.rest_positions(), t)
                    }),
                };
                field.incidences_against(occluders, e, beta, normal, Some(own), &mut inc);
                obj.colour.observed_lit(normal, albedo, doppler, &inc)
            }
            _ => obj.colour.observed_at(normal, albedo, doppler),
        };
        let color = match (self.shading, hit.corners) {
            (Shading::Vertex, Some((t, w))) => (0..3)
                .map(|k| {
                    let v = t[k];
                    shade(turn * normals[v as usize], albedo_of(v)) * w[k]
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
                shade(normal, albedo) + glow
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

/// How a rasterized frame and the traced one agree about the shadows on one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowOverlap {
    /// Intersection over union of the pixels dark in each image, among the pixels the raster
    /// draws with the mesh and the tracer covers fully. Dark: luminance below half the 75th
    /// percentile of the traced image's luminance on those pixels.
    pub iou: f64,
    /// Those pixels dark in the traced image.
    pub traced_dark: usize,
    /// Per pixel (row-major), whether it is on the mesh in both and dark in the traced image and
    /// in the raster: `None` off the mesh.
    pub dark: Vec<Option<(bool, bool)>>,
}

/// Compares the shadows that a rasterized frame and the traced one draw on mesh `mesh` (the
/// raster's coverage names it as `mesh + 1`).
///
/// # Panics
/// If the two images differ in size (a caller bug).
pub fn shadow_overlap(traced: &TraceImage, raster: &Image, mesh: u32) -> ShadowOverlap {
    assert_eq!(
        (traced.width, traced.height),
        (raster.width, raster.height),
        "images of one size"
    );
    let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let on = |i: usize| raster.coverage[i] == mesh + 1 && traced.coverage[i] == 1.0;
    let mut lit: Vec<f32> = (0..raster.coverage.len())
        .filter(|&i| on(i))
        .map(|i| lum(traced.color[i]))
        .collect();
    lit.sort_by(f32::total_cmp);
    let threshold = lit.get(lit.len() * 3 / 4).map_or(0.0, |l| 0.5 * l);
    let dark: Vec<Option<(bool, bool)>> = (0..raster.coverage.len())
        .map(|i| {
            on(i).then(|| {
                (
                    lum(traced.color[i]) < threshold,
                    lum(raster.color[i]) < threshold,
                )
            })
        })
        .collect();
    let count =
        |f: fn(bool, bool) -> bool| dark.iter().flatten().filter(|(a, b)| f(*a, *b)).count();
    let (both, either) = (count(|a, b| a && b), count(|a, b| a || b));
    ShadowOverlap {
        iou: both as f64 / either.max(1) as f64,
        traced_dark: count(|a, _| a),
        dark,
    }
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
