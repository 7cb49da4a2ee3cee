//! Criterion micro-benchmarks of the per-vertex kernels: the closed-form light-cone solve, a
//! whole frame's geometry, spectral colour, and the rasterizer. `relexport-bench` (tests/bench/src) measures
//! the same things at scale with side-by-side ratios; these give statistically careful timings of
//! the inner loops.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::DVec3;
use relexport::kinematics::Beta;
use relexport::lightcone::retarded_offset;
use relexport::mesh::Builtin;
use relexport::scene::{MeshSource, ObjectSpec, SceneDescription, TimeSpec};
use relexport::Plan;
use std::hint::black_box;

/// A 256-segment sphere passing at 0.8c, three frames, no subdivision; colour off unless asked.
fn plan(colour: bool) -> Plan {
    let mesh = MeshSource::Builtin {
        shape: Builtin::Sphere,
        segments: 256,
    };
    let ball = ObjectSpec::new("ball", mesh).moving(
        DVec3::new(-8.0, 0.0, -20.0),
        Beta::new(DVec3::new(0.8, 0.0, 0.0)).unwrap(),
    );
    let mut desc = SceneDescription::new(vec![ball]);
    desc.time = TimeSpec::new(0.0, 2.0, 3);
    desc.effects.doppler = colour;
    desc.effects.searchlight = colour;
    desc.accuracy.subdivide = false;
    let desc = desc.checked().unwrap();
    Plan::try_new(desc, vec![Builtin::Sphere.mesh(256).unwrap()]).unwrap()
}

fn kernels(c: &mut Criterion) {
    let beta = Beta::new(DVec3::new(0.8, 0.1, -0.3)).unwrap();
    let points: Vec<DVec3> = (0..4096)
        .map(|i| {
            DVec3::new(
                i as f64 * 0.01 - 20.0,
                (i % 17) as f64,
                -10.0 - (i % 5) as f64,
            )
        })
        .collect();
    let mut g = c.benchmark_group("lightcone");
    g.throughput(Throughput::Elements(points.len() as u64));
    g.bench_function("retarded_offset", |b| {
        b.iter(|| {
            points
                .iter()
                .map(|p| retarded_offset(black_box(*p), beta))
                .sum::<f64>()
        })
    });
    g.finish();

    for (name, colour) in [
        ("frame geometry", false),
        ("frame geometry + spectral colour", true),
    ] {
        let p = plan(colour);
        let n = p.objects[0].vertex_count() as u64;
        let mut f = p.frame(1);
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(n));
        g.bench_function("sphere 256", |b| {
            b.iter(|| p.frame_into(1, black_box(&mut f)))
        });
        g.finish();
    }

    let p = plan(true);
    let f = p.frame(1);
    let mut g = c.benchmark_group("raster");
    g.throughput(Throughput::Elements(p.objects[0].triangle_count() as u64));
    g.bench_function("sphere 256 at 1280x720", |b| {
        b.iter(|| relexport_exporters::preview::render_frame(&p, black_box(&f), Some([1280, 720])))
    });
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
