//! What `relexport check` and `export --timings` print: the plan, object by object, and where
//! an export's time went.

use super::{ExportSummary, LoadedScene, MemoryEstimate};

/// The `export --timings` table: the stages' times (summed over frames, per frame and as a
/// share of the frames' total) under the whole command's elapsed time.
pub fn timings_table(
    loaded: &LoadedScene,
    summary: &ExportSummary,
    threads: usize,
    whole: std::time::Duration,
) -> String {
    use std::fmt::Write;
    let t = &summary.timings;
    let s = &t.stages;
    let frames = summary.written.max(1) as f64;
    let rows = [
        ("solve", s.solve),
        ("colour", s.colour),
        ("subdivision decisions", s.decisions),
        ("refinement", s.refinement),
        ("texture bake", s.bake),
        ("encode", t.encode),
        ("write", t.write),
    ];
    let sum: f64 = rows.iter().map(|(_, d)| d.as_secs_f64()).sum();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "timings: whole command {:.3} s ({} frame(s), {threads} worker thread(s))",
        whole.as_secs_f64(),
        summary.written
    );
    let _ = writeln!(
        out,
        "  load scene and meshes   {:9.3} s",
        loaded.load_time.as_secs_f64()
    );
    let _ = writeln!(
        out,
        "  plan                    {:9.3} s",
        loaded.plan_time.as_secs_f64()
    );
    let _ = writeln!(
        out,
        "  per frame (worker time summed over frames; {:.3} s in all):",
        sum
    );
    for (name, d) in rows {
        let d = d.as_secs_f64();
        let _ = writeln!(
            out,
            "    {name:<22}{d:9.3} s {:9.2} ms/frame {:5.1} %",
            1e3 * d / frames,
            if sum > 0.0 { 100.0 * d / sum } else { 0.0 }
        );
    }
    out
}

fn on_off(b: bool) -> &'static str {
    if b {
        "on"
    } else {
        "off"
    }
}

/// What `relexport check` prints: the scene's settings and, per object, γ and the stages that
/// run.
pub fn describe_plan(loaded: &LoadedScene) -> String {
    use std::fmt::Write;
    let mut w = String::new();
    let s = &loaded.plan.scene;
    writeln!(w, "scene \"{}\" ({})", s.name, loaded.path.display()).unwrap();
    writeln!(
        w,
        "  c = {}   frames = {}   observer time {} .. {}   fps = {}",
        s.c, s.time.frames, s.time.start, s.time.end, s.time.fps
    )
    .unwrap();
    let e = &s.effects;
    writeln!(
        w,
        "  effects: contraction {}, light delay {}, doppler {}, searchlight {}, illumination aberration {}",
        on_off(e.contraction),
        on_off(e.light_delay),
        on_off(e.doppler),
        on_off(e.searchlight),
        on_off(e.illumination_aberration)
    ).unwrap();
    let o = &s.observer;
    let motion = match &o.motion {
        None => String::new(),
        Some(m) => {
            let kind = if matches!(m, relexport::kinematics::Motion::Accelerated(_)) {
                "accelerated"
            } else {
                "keyframed"
            };
            let speed = |k: u32| {
                loaded
                    .plan
                    .observation(s.time.observer_time(k))
                    .beta
                    .speed()
            };
            format!(
                "  ({kind}; position and β at world time 0; |β| {:.6} at the first frame, {:.6} at the last)",
                speed(0),
                speed(s.time.frames - 1)
            )
        }
    };
    writeln!(
        w,
        "  observer: position {:?}  β = {:?}  |β| = {}  γ = {:.6}{motion}",
        o.position.to_array(),
        o.beta.vector().to_array(),
        o.beta.speed(),
        o.beta.lorentz_factor()
    )
    .unwrap();
    writeln!(
        w,
        "  camera: look {:?}  up {:?}  fov {}°  {}×{}",
        o.look.to_array(),
        o.up.to_array(),
        o.fov_deg,
        o.resolution[0],
        o.resolution[1]
    )
    .unwrap();
    let a = &s.accuracy;
    if a.subdivide {
        writeln!(
            w,
            "  subdivision: tolerance {}, {} topology, max_depth {}, max_triangles {} per frame",
            match a.tolerance {
                relexport::scene::ToleranceSpec::Pixels(px) => format!("{px} px"),
                relexport::scene::ToleranceSpec::Arcmin(am) => format!("{am} arcmin"),
            },
            match a.topology {
                relexport::scene::Topology::Adaptive => "adaptive",
                relexport::scene::Topology::Fixed => "fixed",
            },
            a.max_depth,
            a.max_triangles
        )
        .unwrap();
    } else {
        writeln!(w, "  subdivision: off").unwrap();
    }
    writeln!(
        w,
        "  colour: {} model, exposure {}, shift_compress {}, {} light(s), ambient {}",
        match s.colour.model {
            relexport::scene::ColourModel::Spectral => "spectral",
            relexport::scene::ColourModel::Bands => "five-band",
        },
        s.colour.exposure,
        s.colour.shift_compress,
        s.lighting.lights.len(),
        s.lighting.ambient
    )
    .unwrap();
    writeln!(w, "  objects:").unwrap();
    for (i, (obj, spec)) in loaded.plan.objects.iter().zip(&s.objects).enumerate() {
        let st = obj.stages;
        let morph = loaded.plan.mesh(i).morph.as_deref();
        let per_frame = if st.static_relative {
            "static relative to observer: geometry computed once, clock advanced per frame"
                .to_string()
        } else {
            let mut v = Vec::new();
            let motion = obj.motion();
            let spin = match (&spec.spin, spec.rotation_keys.len()) {
                (Some(p), _) => Some(format!(
                    "spin (a turn per {} of proper time; light-cone solve on each point's helix, \
                     shading with its turned normal)",
                    p.period.abs()
                )),
                (None, 0) => morph.map(|m| {
                    format!(
                        "shape animation ({} morph targets, {} keys from {} to {} of proper time; \
                         light-cone solve on each vertex's path, shading with its bent normal, \
                         no subdivision)",
                        m.target_count(),
                        m.times.len(),
                        m.times[0],
                        m.times[m.times.len() - 1]
                    )
                }),
                (None, n) => Some(format!(
                    "rotation keys ({n}, slerped in proper time; light-cone solve on each point's \
                     arcs, shading with its turned normal)"
                )),
            };
            match motion {
                relexport::kinematics::Motion::Inertial(_) if spin.is_some() => {}
                relexport::kinematics::Motion::Inertial(_) => {
                    if st.contraction {
                        v.push("contraction (once)");
                    }
                    v.push(if st.light_delay {
                        "light-cone solve (closed form)"
                    } else {
                        "simultaneous picture"
                    });
                }
                relexport::kinematics::Motion::Accelerated(_) => {
                    v.push("uniform proper acceleration (Born-rigid)");
                }
                relexport::kinematics::Motion::Keyframes(_) => v.push("keyframed path"),
            }
            if spin.is_some() && !motion.is_inertial() {
                v.push(
                    "turning in its comoving frames (light-cone solve on each point's world line)",
                );
            } else if !motion.is_inertial() {
                v.push(if st.light_delay {
                    "light-cone solve (bracketed Newton per vertex)"
                } else {
                    "simultaneous picture (bracketed Newton per vertex)"
                });
            }
            if let Some(spin) = &spin {
                v.push(spin);
            }
            v.push("boost to observer");
            v.push("Doppler factor");
            v.push("clock");
            v.push(if obj.colour().is_constant() {
                "colour (once)"
            } else {
                "colour from D"
            });
            if obj.has_patterns() {
                v.push("clock patterns");
            }
            if s.accuracy.subdivide && morph.is_none() {
                v.push("adaptive subdivision");
            }
            format!("per frame: {}", v.join(", "))
        };
        writeln!(
            w,
            "    {:<20} {:>7} vertices {:>7} triangles  |β| = {:<10.6} γ = {:<10.6} {}{}",
            format!("\"{}\"", obj.name),
            obj.vertex_count(),
            obj.triangle_count(),
            obj.beta.speed(),
            obj.gamma,
            per_frame,
            if obj.motion().is_inertial() {
                ""
            } else {
                " (β and γ at world time 0)"
            }
        )
        .unwrap();
        if let Some((texture, _, _)) = obj.texture() {
            writeln!(
                w,
                "      texture {} × {}{}: the observed texture baked per texel {}",
                texture.width(),
                texture.height(),
                obj.emission_texture()
                    .map_or(String::new(), |(t, _)| format!(
                        " with an emissive texture {} × {}",
                        t.width(),
                        t.height()
                    )),
                if obj.colour().is_constant() {
                    "once"
                } else {
                    "every frame"
                }
            )
            .unwrap();
        }
    }
    let workers = rayon::current_num_threads();
    let memory = MemoryEstimate::of(&loaded.plan, workers);
    writeln!(w, "  memory: {}", memory.describe()).unwrap();
    w
}
