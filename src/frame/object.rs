//! One object, prepared once: rest-frame offsets (scale, then rotation), the contraction axis,
//! the colour plan, clock patterns, the texture plan and which per-frame stages run.

use super::lighting::{lit_per_point, LitPlan};
use super::spin::{MorphPlan, SpinPlan};
use super::{ObjectFrame, ObserverPlan, Plan, SharedColors, PARALLEL_CHUNK};
use crate::kinematics::{Beta, MorphWeights, Motion, SpinningBody};
use crate::mesh::{Mesh, MorphTargets, Texture};
use crate::scene::{ObjectSpec, PatternSpec, SceneDescription};
use crate::shading::{ColourPlan, SurfaceInput, TableCache};
use crate::subdivision::{Decisions, MeshEdges, RestMesh};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::sync::Arc;

/// Which per-frame stages run for one object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObjectStages {
    /// The object is Lorentz-contracted (contraction on and the object moves in the world frame).
    pub contraction: bool,
    /// Emission events are found on the past light cone (else: simultaneous picture).
    pub light_delay: bool,
    /// The object is at rest relative to the observer: its geometry is computed once.
    pub static_relative: bool,
}

/// One object, prepared once.
#[derive(Debug, Clone)]
pub struct ObjectPlan {
    /// Object name.
    pub name: String,
    /// Velocity in the world frame.
    pub beta: Beta,
    /// Its Lorentz factor.
    pub gamma: f64,
    /// The stages that run per frame.
    pub stages: ObjectStages,
    pub(super) origin: DVec3,
    /// Rest-frame offsets from the origin (after scale and rotation).
    pub(super) rest: Vec<DVec3>,
    /// Direction of motion and the contraction 1 − 1/γ applied along it (0 without contraction).
    pub(super) contraction_axis: (DVec3, f64),
    pub(super) triangles: Arc<Vec<[u32; 3]>>,
    /// The edges of `triangles`, numbered once, when the object can be subdivided (else empty).
    pub(super) edges: MeshEdges,
    /// Per-vertex colour from the Doppler factor.
    pub(super) colour: ColourPlan,
    /// Colours (HDR) when they cannot change between frames.
    pub(super) constant: Option<SharedColors>,
    /// Frame computed once for objects static relative to the observer, with its observer time.
    pub(super) cached: Option<(f64, ObjectFrame)>,
    /// With fixed topology: the union of every frame's refinement.
    pub(super) fixed: Option<Decisions>,
    /// How the object moves; anything but inertial goes through the general light-cone solve.
    pub(super) motion: crate::kinematics::Motion,
    /// Whether offsets are contracted (the `contraction` effect).
    pub(super) contracted: bool,
    /// Clock-hand patterns, each with its emission's colour plan.
    pub(super) patterns: Vec<(PatternSpec, ColourPlan)>,
    /// What a textured object bakes from.
    pub(super) texture: Option<TexturePlan>,
    /// A spinning object's rotation, normals and colour model per point.
    pub(super) spinning: Option<SpinPlan>,
    /// Lit point by point (point lamps, shadows, a changing rest frame): its colour model and
    /// what its points bring.
    pub(super) lit: Option<LitPlan>,
}

/// A textured object's texture, its coordinates and normals, and its colour model for surface
/// points.
#[derive(Debug, Clone)]
pub(super) struct TexturePlan {
    /// The albedo texture.
    pub(super) albedo: Arc<Texture>,
    /// An emissive texture and the colour model of its texels.
    pub(super) emission: Option<(Arc<Texture>, ColourPlan)>,
    /// The object's `albedo`, multiplying every texel (white without one).
    pub(super) factor: DVec3,
    pub(super) uvs: Arc<Vec<DVec2>>,
    pub(super) normals: Arc<Vec<DVec3>>,
    /// The colour model at any surface point ([`ColourPlan::observed_at`]).
    pub(super) point: ColourPlan,
    /// The baked texture when colours cannot change between frames.
    pub(super) constant: Option<Arc<Texture>>,
}

impl ObjectPlan {
    /// Vertex count.
    pub fn vertex_count(&self) -> usize {
        self.rest.len()
    }

    /// The HDR colours of every vertex when they cannot change between frames: the very buffer
    /// every frame's [`ObjectFrame::rgb_hdr`] then shares.
    pub fn constant_colors(&self) -> Option<&Arc<Vec<DVec3>>> {
        self.constant.as_ref()
    }

    /// Triangle count.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Triangles (vertex indices, counter-clockwise seen from outside in the rest frame).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Rest-frame vertex positions relative to the object origin, after scale and rotation.
    pub fn rest_positions(&self) -> &[DVec3] {
        &self.rest
    }

    /// Position of the object's origin at world time 0 (internal units).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// A textured object's albedo texture, its vertices' texture coordinates and the factor
    /// multiplying every texel (the object's `albedo`, or white).
    pub fn texture(&self) -> Option<(&Arc<Texture>, &[DVec2], DVec3)> {
        self.texture
            .as_ref()
            .map(|t| (&t.albedo, t.uvs.as_slice(), t.factor))
    }

    /// A textured object's emissive texture and the colour model of its texels
    /// ([`ColourPlan::texel_emission`]).
    pub fn emission_texture(&self) -> Option<(&Arc<Texture>, &ColourPlan)> {
        self.texture
            .as_ref()
            .and_then(|t| t.emission.as_ref())
            .map(|(t, p)| (t, p))
    }

    /// The colour plan.
    pub fn colour(&self) -> &ColourPlan {
        &self.colour
    }

    /// How the object moves.
    pub fn motion(&self) -> &crate::kinematics::Motion {
        &self.motion
    }

    /// The rest-frame mesh with its edge table, as subdivision sees it (the edge table is empty
    /// when the object is never subdivided).
    pub fn rest_mesh(&self) -> RestMesh<'_> {
        RestMesh {
            positions: &self.rest,
            triangles: &self.triangles,
            edges: &self.edges,
        }
    }

    /// Whether the object carries clock patterns.
    pub fn has_patterns(&self) -> bool {
        !self.patterns.is_empty()
    }

    /// The emitted colour of the object's lit patterns at rest point `r` whose clock read
    /// `clock` (scene time units) at emission, seen with Doppler factor `d`.
    pub fn pattern_colour(&self, r: DVec3, clock: f64, d: f64) -> DVec3 {
        self.patterns
            .iter()
            .filter(|(p, _)| p.covers(r, clock))
            .map(|(_, plan)| plan.observed_at(DVec3::Y, crate::shading::DEFAULT_ALBEDO, d))
            .sum()
    }
}

/// The colour plan's inputs for an object: its own albedo, bands or emission, else the mesh's
/// per-vertex colours, else [`crate::shading::DEFAULT_ALBEDO`].
pub(super) fn surface_input<'a>(
    spec: &ObjectSpec,
    mesh: &'a Mesh,
    normals: &'a [DVec3],
) -> SurfaceInput<'a> {
    // A textured mesh's colours are its texture at its vertices (times the albedo).
    let uniform = (spec.albedo.is_some() && mesh.texture.is_none())
        || spec.bands.is_some()
        || mesh.colors.is_none();
    SurfaceInput {
        normals,
        albedo: if uniform && spec.bands.is_none() {
            Some(spec.albedo.unwrap_or(crate::shading::DEFAULT_ALBEDO))
        } else {
            None
        },
        bands: spec.bands,
        vertex_albedo: if uniform {
            None
        } else {
            mesh.colors.as_deref()
        },
        emission: spec.emission,
        beta: spec.beta,
    }
}

impl Plan {
    /// A colour plan of object `i` for arbitrary surface points
    /// ([`ColourPlan::observed_at`]): the same model as the object's own plan, with every basis
    /// spectrum kept whichever way its vertices face; for an object lit point by point, its
    /// plan for [`ColourPlan::observed_lit`] ([`ColourPlan::lit_points`]).
    pub fn point_colour_plan(&self, i: usize) -> ColourPlan {
        let spec = &self.scene.objects[i];
        let mut surface = surface_input(spec, &self.meshes[i], &[]);
        if surface.vertex_albedo.is_some() {
            surface.vertex_albedo = Some(&[]);
        }
        if self.objects[i].lit.is_some() {
            return ColourPlan::lit_points(
                &surface,
                &self.scene.lighting,
                &self.scene.colour,
                &self.scene.effects,
                &mut TableCache::default(),
            );
        }
        ColourPlan::new(
            &surface,
            &self.scene.lighting,
            &self.scene.colour,
            &self.scene.effects,
            &mut TableCache::default(),
        )
    }

    /// Whether object `i` takes its albedo from its mesh's per-vertex colours.
    pub fn colours_per_vertex(&self, i: usize) -> bool {
        surface_input(&self.scene.objects[i], &self.meshes[i], &[])
            .vertex_albedo
            .is_some()
    }
}

/// Rest-frame unit normals of an object's vertices (after scale and rotation): normals
/// transform with the inverse transpose of scale-then-rotate.
pub(super) fn rest_normals(spec: &ObjectSpec, mesh: &Mesh) -> Vec<DVec3> {
    let rotation = spec.rotation();
    let smooth;
    let normals = match &mesh.normals {
        Some(n) => n,
        None => {
            smooth = mesh.smooth_normals();
            &smooth
        }
    };
    normals
        .par_iter()
        .with_min_len(PARALLEL_CHUNK)
        .map(|n| {
            (rotation * (*n / spec.scale))
                .try_normalize()
                .unwrap_or(DVec3::Y)
        })
        .collect()
}

pub(super) fn plan_object(
    index: usize,
    spec: &ObjectSpec,
    mesh: &Mesh,
    scene: &SceneDescription,
    observer: &ObserverPlan,
    cache: &mut TableCache,
) -> ObjectPlan {
    let effects = &scene.effects;
    let rotation = spec.rotation();
    let beta = spec.beta;
    let gamma = beta.lorentz_factor();
    let contraction = effects.contraction && !beta.is_zero();
    let dir = beta.direction();
    let rest: Vec<DVec3> = mesh
        .positions
        .par_iter()
        .with_min_len(PARALLEL_CHUNK)
        .map(|p| rotation * (*p * spec.scale))
        .collect();
    // The mesh's own triangles, unless a mirroring scale turns the winding inside out: then
    // counter-clockwise restored in a copy.
    let mut triangles = mesh.triangles.clone();
    if spec.scale.x * spec.scale.y * spec.scale.z < 0.0 {
        Arc::make_mut(&mut triangles)
            .iter_mut()
            .for_each(|t| t.swap(1, 2));
    }
    let normals = rest_normals(spec, mesh);
    let surface = surface_input(spec, mesh, &normals);
    let colour = ColourPlan::new(&surface, &scene.lighting, &scene.colour, effects, cache);
    let lit = lit_per_point(scene, index).then(|| LitPlan {
        index,
        point: ColourPlan::lit_points(&surface, &scene.lighting, &scene.colour, effects, cache),
        normals: Arc::new(normals.clone()),
        facets: Arc::new(crate::occlusion::vertex_facets(&rest, &triangles, &normals)),
        albedo: match surface.vertex_albedo {
            Some(per_vertex) => Ok(Arc::new(per_vertex.to_vec())),
            None => Err(surface.albedo.unwrap_or(crate::shading::DEFAULT_ALBEDO)),
        },
    });
    let texture = match (&mesh.texture, &mesh.uvs) {
        (Some(albedo), Some(uvs)) => {
            let points = SurfaceInput {
                normals: &[],
                vertex_albedo: Some(&[]),
                ..surface
            };
            let point = if lit.is_some() {
                ColourPlan::lit_points(&points, &scene.lighting, &scene.colour, effects, cache)
            } else {
                ColourPlan::new(&points, &scene.lighting, &scene.colour, effects, cache)
            };
            let emission = mesh.emission_texture.as_ref().map(|glow| {
                let plan = ColourPlan::texel_emission(
                    &scene.lighting,
                    &scene.colour,
                    effects,
                    beta,
                    cache,
                );
                (glow.clone(), plan)
            });
            let mut plan = TexturePlan {
                albedo: albedo.clone(),
                emission,
                factor: spec.albedo.unwrap_or(DVec3::ONE),
                uvs: Arc::new(uvs.clone()),
                normals: Arc::new(normals.clone()),
                point,
                constant: None,
            };
            if plan.point.is_constant()
                && spec.turn(scene.c).is_none()
                && mesh.morph.is_none()
                && lit.is_none()
            {
                // D does not matter: bake once, at D = 1.
                let ones = vec![1.0; normals.len()];
                plan.constant = Some(Arc::new(plan.bake(
                    &triangles,
                    &plan.uvs,
                    &plan.normals,
                    &ones,
                    None,
                )));
            }
            Some(plan)
        }
        _ => None,
    };
    // Each pattern's emission, seen like any emitter (lights do not light it).
    let dark = crate::scene::Lighting {
        lights: Vec::new(),
        ambient: 0.0,
    };
    let patterns: Vec<(PatternSpec, ColourPlan)> = spec
        .patterns
        .iter()
        .map(|p| {
            let surface = SurfaceInput {
                normals: &[],
                albedo: Some(DVec3::ZERO),
                bands: None,
                vertex_albedo: None,
                emission: Some(p.emission),
                beta,
            };
            (
                *p,
                ColourPlan::new(&surface, &dark, &scene.colour, effects, cache),
            )
        })
        .collect();
    let turn = spec.turn(scene.c);
    let morph = mesh
        .morph
        .as_ref()
        .map(|m| morph_plan(spec, mesh, m, scene.c));
    let animated = turn.is_some() || morph.is_some();
    let spinning = animated.then(|| SpinPlan {
        body: SpinningBody {
            origin: spec.position,
            beta,
            spin: turn.unwrap_or(crate::kinematics::Turn::Still),
            acceleration: spec.motion.carrier(),
        },
        c: scene.c,
        galilean: observer.galilean,
        normals: Arc::new(normals.clone()),
        albedo: match surface.vertex_albedo {
            Some(per_vertex) => Ok(Arc::new(per_vertex.to_vec())),
            None => Err(surface.albedo.unwrap_or(crate::shading::DEFAULT_ALBEDO)),
        },
        point: ColourPlan::new(
            &SurfaceInput {
                normals: &[],
                vertex_albedo: surface.vertex_albedo.map(|_| &[][..]),
                ..surface
            },
            &scene.lighting,
            &scene.colour,
            effects,
            cache,
        ),
        morph,
    });
    // A turning body's shading changes between frames whatever its Doppler colour does, and so
    // does the light a point brings.
    let constant =
        (colour.is_constant() && patterns.is_empty() && spinning.is_none() && lit.is_none())
            .then(|| colour.shared_rest_colors());
    let observer_inertial = match &observer.world_line {
        Motion::Inertial(o) => Some(o.beta),
        _ => None,
    };
    let static_relative = observer_inertial.is_some_and(|b| b.vector() == beta.vector())
        && !observer.galilean
        && spec.motion.is_inertial()
        && spec.patterns.is_empty()
        && !animated
        && lit.is_none();
    let accuracy = &scene.accuracy;
    // Subdivision maps rest points, which carry no shape animation of their own.
    let subdivided = accuracy.subdivide
        && accuracy.max_depth > 0
        && !observer.galilean
        && !static_relative
        && mesh.morph.is_none();
    let edges = if subdivided {
        MeshEdges::new(&rest, &triangles)
    } else {
        MeshEdges::default()
    };
    ObjectPlan {
        name: spec.name.clone(),
        beta,
        gamma,
        stages: ObjectStages {
            contraction,
            light_delay: effects.light_delay,
            static_relative,
        },
        origin: spec.position,
        rest,
        contraction_axis: (dir, if contraction { 1.0 - 1.0 / gamma } else { 0.0 }),
        triangles,
        edges,
        colour,
        constant,
        cached: None,
        fixed: None,
        motion: spec.motion.clone(),
        contracted: effects.contraction,
        patterns,
        texture,
        spinning,
        lit,
    }
}

/// A shape-animated mesh's targets in the rest frame of `spec` (scale, then rotation), keyed in
/// internal units, with each target's change of the smooth normals.
fn morph_plan(spec: &ObjectSpec, mesh: &Mesh, morph: &MorphTargets, c: f64) -> MorphPlan {
    let rotation = spec.rotation();
    let targets = morph.target_count();
    let n = mesh.positions.len();
    let rest_normal = |v: DVec3| {
        (rotation * (v / spec.scale))
            .try_normalize()
            .unwrap_or(DVec3::Y)
    };
    let smooth_at = |positions: Vec<DVec3>| -> Vec<DVec3> {
        Mesh {
            positions,
            triangles: mesh.triangles.clone(),
            ..Mesh::default()
        }
        .smooth_normals()
        .into_iter()
        .map(rest_normal)
        .collect()
    };
    let base = smooth_at(mesh.positions.clone());
    let bent: Vec<Vec<DVec3>> = (0..targets)
        .map(|i| {
            let mut w = vec![0.0; targets];
            w[i] = 1.0;
            smooth_at(morph.displaced(&mesh.positions, &w))
        })
        .collect();
    let mut deltas = Vec::with_capacity(n * targets);
    let mut normal_deltas = Vec::with_capacity(n * targets);
    for v in 0..n {
        for (d, normals) in morph.displacements.iter().zip(&bent) {
            deltas.push(rotation * (d[v] * spec.scale));
            normal_deltas.push(normals[v] - base[v]);
        }
    }
    let times: Vec<f64> = morph.times.iter().map(|t| t * c).collect();
    MorphPlan {
        weights: MorphWeights::new(&times, &morph.weights, targets)
            .expect("weights validated with the mesh"),
        deltas: Arc::new(deltas),
        normal_deltas: Arc::new(normal_deltas),
    }
}

impl TexturePlan {
    /// The observed texture of a mesh of `triangles` over `uvs` with per-vertex `normals` and
    /// Doppler factors `doppler`, lit point by point through `lit` if the object is.
    pub(super) fn bake(
        &self,
        triangles: &[[u32; 3]],
        uvs: &[DVec2],
        normals: &[DVec3],
        doppler: &[f64],
        lit: Option<crate::shading::TexelLight<'_>>,
    ) -> Texture {
        crate::shading::bake(
            &crate::shading::BakeInput {
                albedo: &self.albedo,
                emission: self.emission.as_ref().map(|(t, p)| (t.as_ref(), p)),
                factor: self.factor,
                uvs,
                normals,
                doppler,
                triangles,
                lit,
            },
            &self.point,
        )
    }
}
