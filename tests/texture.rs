//! Textured surfaces: texture coordinates and images read from OBJ, glTF and scene files, the
//! observed texture baked per texel, written into frames, drawn by the preview — against the
//! reference tracer's exact D per sample and texture lookup per hit — and clear refusals.

use crate::common::*;
use relexport::mesh::{Builtin, Texture};
use relexport::trace::{Geometry, Shading, TraceOptions, Tracer};
use std::sync::Arc;

/// A chessboard plane of side 8 passing at 0.8c below the observer, lit by Betts' illuminant.
fn board_scene(frames: u32, extra: &str) -> String {
    format!(
        "name = \"textured board\"\n[time]\nstart = 0.0\nend = 2.0\nframes = {frames}\n\
         [observer]\nposition = [0.0, 6.0, 8.0]\nlook = [0.0, -0.6, -1.0]\nfov_deg = 60.0\n\
         resolution = [480, 270]\n\
         [[light]]\ndirection = [0.3, 1.0, 0.6]\nspectrum = \"rayleigh-jeans\"\nintensity = 0.9\n\
         [ambient]\nintensity = 0.25\n\
         [[object]]\nname = \"board\"\nmesh = \"builtin:plane\"\nsegments = 8\nscale = 4.0\n\
         position = [9.0, 0.0, -4.0]\nvelocity = [0.8, 0.0, 0.0]\n{extra}\n"
    )
}

fn chessboard() -> Vec<u8> {
    std::fs::read(repo().join("examples/meshes/chessboard.png")).unwrap()
}

/// A scene folder holding `scene.toml` and the chessboard texture.
fn board_folder(name: &str, text: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    std::fs::write(dir.join("chessboard.png"), chessboard()).unwrap();
    dir
}

/// Per-pixel colour difference of two images over the pixels both cover whose 3 × 3
/// neighbourhood both cover too (no silhouette pixel): Σ_channels |a − b| divided by the mean
/// luminance of `b` there, as (mean, median, 95th percentile, pixels compared).
pub fn colour_difference(
    a: &relexport::raster::Image,
    b: &relexport::raster::Image,
) -> (f64, f64, f64, usize) {
    let (w, h) = (a.width as usize, a.height as usize);
    let inside = |img: &relexport::raster::Image, x: usize, y: usize| {
        (0..3).all(|dy| (0..3).all(|dx| img.coverage[(y + dy - 1) * w + x + dx - 1] != 0))
    };
    let mut diffs = Vec::new();
    let mut luminance = 0.0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if inside(a, x, y) && inside(b, x, y) {
                let (p, q) = (a.color[y * w + x], b.color[y * w + x]);
                diffs.push((0..3).map(|c| f64::from((p[c] - q[c]).abs())).sum::<f64>());
                luminance +=
                    0.2126 * f64::from(q[0]) + 0.7152 * f64::from(q[1]) + 0.0722 * f64::from(q[2]);
            }
        }
    }
    assert!(!diffs.is_empty(), "no interior pixel in common");
    let n = diffs.len();
    let mean_y = luminance / n as f64;
    diffs.sort_by(f64::total_cmp);
    let mean = diffs.iter().sum::<f64>() / n as f64;
    (
        mean / mean_y,
        diffs[n / 2] / mean_y,
        diffs[n * 95 / 100] / mean_y,
        n,
    )
}

/// The reference tracer's frame `k`: one sample per pixel centre (as the preview samples), the
/// mesh's own surface, the colour model at each hit.
pub fn traced(plan: &relexport::Plan, k: u32) -> relexport::trace::TraceImage {
    Tracer::new(
        plan,
        &TraceOptions {
            samples: 1,
            size: None,
            geometry: Geometry::Mesh,
            shading: Shading::Smooth,
        },
    )
    .unwrap()
    .trace(k, &|| {})
}

fn trace(plan: &relexport::Plan, k: u32) -> relexport::raster::Image {
    traced(plan, k).to_image()
}

pub fn preview(plan: &relexport::Plan, k: u32) -> relexport::raster::Image {
    relexport_exporters::preview::render(plan, None, k, &Default::default())
}

/// The board's plan with its texture replaced by `texture`.
fn with_texture(plan: &relexport::Plan, texture: Texture) -> relexport::Plan {
    let mut meshes = plan.meshes();
    meshes[0].texture = Some(Arc::new(texture));
    plan_meshes(plan.scene.clone(), meshes)
}

/// The preview of the baked texture and the tracer's per-sample lookup with the exact D agree
/// across the moving board — and the comparison sees a texture drawn the wrong way round.
#[test]
fn a_moving_textured_board_agrees_with_the_reference_tracer_pixel_by_pixel() {
    let dir = board_folder(
        "texture-board",
        &board_scene(3, "texture = \"chessboard.png\""),
    );
    let loaded = relexport_exporters::export::load_scene(&dir.join("scene.toml")).unwrap();
    let plan = &loaded.plan;
    for k in [0, 1, 2] {
        let (exact, drawn) = (traced(plan, k), preview(plan, k));
        let a = relexport::trace::agreement(&exact, &drawn);
        assert!(
            a.object_pixels > 5000,
            "frame {k}: the board in view: {a:?}"
        );
        assert!(a.coverage_mismatch < 0.02, "frame {k}: {a:?}");
        let (mean, median, p95, n) = colour_difference(&drawn, &exact.to_image());
        assert!(n > 4000, "frame {k}: {n} pixels compared");
        // Most pixels agree to rounding; the rest lie on the squares' edges, where the mesh's
        // 0.5 px tolerance moves a sharp edge by part of a pixel.
        assert!(
            mean < 0.03 && median < 0.003 && p95 < 0.05,
            "frame {k}: colour difference mean {mean}, median {median}, p95 {p95}"
        );
    }
    // The same frame with the texture mirrored: the comparison must see it.
    let original = plan.meshes()[0].texture.clone().unwrap();
    let (w, h) = (original.width(), original.height());
    let mirrored: Vec<[f32; 3]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| original.texels()[(y * w + (w - 1 - x)) as usize])
        .collect();
    let wrong = with_texture(plan, Texture::new(w, h, mirrored).unwrap());
    let (mean, _, _, _) = colour_difference(&preview(&wrong, 1), &trace(plan, 1));
    assert!(mean > 0.2, "a mirrored texture differs by only {mean}");
}

/// At rest and facing the light, a texel's observed colour is what the same albedo gives an
/// untextured surface (Smits' seven basis spectra per texel against the one uplifted spectrum
/// of a uniform albedo).
#[test]
fn a_uniform_texture_at_rest_bakes_the_colour_of_the_same_albedo() {
    let albedo = [0.7f32, 0.35, 0.1];
    let text = |extra: &str| {
        format!(
            "[time]\nframes = 1\n[observer]\nposition = [0.0, 5.0, 0.0]\nlook = [0.0, -1.0, 0.0]\n\
             up = [0.0, 0.0, -1.0]\n[[light]]\ndirection = [0.0, 1.0, 0.0]\nintensity = 0.8\n\
             [ambient]\nintensity = 0.2\n[[object]]\nname = \"p\"\nmesh = \"builtin:plane\"\n{extra}\n"
        )
    };
    let plain = plan(&text(&format!("albedo = {:?}", albedo.map(f64::from))));
    let desc = relexport::scene::parse(&text(""), "t.toml").unwrap();
    let mut mesh = Builtin::Plane.textured_mesh(1).unwrap();
    mesh.texture = Some(Arc::new(Texture::new(4, 4, vec![albedo; 16]).unwrap()));
    let textured = plan_meshes(desc, vec![mesh]);
    let expected = plain.frame(0).objects[0].rgb_hdr[0];
    let baked = textured.frame(0).objects[0].texture.clone().unwrap();
    for t in baked.texels() {
        for c in 0..3 {
            assert!(
                (f64::from(t[c]) - expected[c]).abs() <= 1e-5 * expected.max_element(),
                "texel {t:?} against {expected}"
            );
        }
    }
}

/// Frames of a textured object: a validator-clean .glb with TEXCOORD_0, no COLOR_0 and the baked
/// texture as an embedded PNG of the source's size; the same bytes whatever the thread count.
#[test]
fn textured_frames_hold_their_baked_texture_and_are_deterministic() {
    let dir = board_folder(
        "texture-frames",
        &board_scene(3, "texture = \"chessboard.png\""),
    );
    let mut outs = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.join(format!("out{jobs}"));
        let o = relexport()
            .args(["export", "--quiet", "--jobs", jobs])
            .arg(dir.join("scene.toml"))
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outs.push(out);
    }
    let files: Vec<_> = (0..3)
        .map(|k| outs[0].join(format!("frame_{k:05}.glb")))
        .collect();
    for f in &files {
        let other = outs[1].join(f.file_name().unwrap());
        assert_eq!(
            std::fs::read(f).unwrap(),
            std::fs::read(other).unwrap(),
            "{f:?}"
        );
    }
    assert_valid_gltf(&files);
    let (doc, image) = frame_image(&files[1]);
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    assert!(
        prim.get(&gltf::Semantic::Colors(0)).is_none(),
        "COLOR_0 would tint the texture"
    );
    let uv = prim.get(&gltf::Semantic::TexCoords(0)).expect("TEXCOORD_0");
    let positions = prim.get(&gltf::Semantic::Positions).unwrap();
    assert_eq!(uv.count(), positions.count());
    let reader = prim.reader(|_| doc.blob.as_deref());
    assert!(reader
        .read_tex_coords(0)
        .unwrap()
        .into_f32()
        .all(|[u, v]| (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)));
    let material = prim.material();
    assert!(material.unlit());
    let texture = material
        .pbr_metallic_roughness()
        .base_color_texture()
        .unwrap();
    assert_eq!(texture.tex_coord(), 0);
    assert_eq!(image.dimensions(), (192, 192));
    // The board moves: its observed texture changes from frame to frame.
    assert_ne!(frame_image(&files[0]).1, frame_image(&files[2]).1);
}

/// An OBJ square with `vt` and an MTL `map_Kd` is the builtin plane with a scene texture: the same
/// texture coordinates and the same baked texture, byte for byte.
#[test]
fn an_obj_with_map_kd_bakes_what_the_builtin_plane_with_the_texture_bakes() {
    let obj = "mtllib board.mtl\nusemtl board\n\
               v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n\
               vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n\
               f 1/1 3/3 2/2\nf 1/1 4/4 3/3\n";
    let builtin =
        board_scene(2, "texture = \"chessboard.png\"").replace("segments = 8", "segments = 1");
    let from_obj = builtin
        .replace(
            "mesh = \"builtin:plane\"\nsegments = 1",
            "mesh = \"square.obj\"",
        )
        .replace("texture = \"chessboard.png\"", "");
    let dir = board_folder("texture-obj", &builtin);
    std::fs::write(dir.join("obj.toml"), from_obj).unwrap();
    std::fs::write(dir.join("square.obj"), obj).unwrap();
    std::fs::write(
        dir.join("board.mtl"),
        "newmtl board\nKd 1 1 1\nmap_Kd chessboard.png\n",
    )
    .unwrap();
    let a = relexport_exporters::export::load_scene(&dir.join("scene.toml")).unwrap();
    let b = relexport_exporters::export::load_scene(&dir.join("obj.toml")).unwrap();
    assert_eq!(a.plan.meshes()[0].uvs, b.plan.meshes()[0].uvs);
    for k in 0..2 {
        let (fa, fb) = (a.plan.frame(k), b.plan.frame(k));
        assert!(fa.objects[0].texture.is_some());
        assert_eq!(fa.objects[0].uvs, fb.objects[0].uvs, "frame {k}");
        assert_eq!(fa.objects[0].texture, fb.objects[0].texture, "frame {k}");
    }
}

/// A relexport frame is itself a textured glTF file: read back as a mesh, it has one texture
/// coordinate per vertex and the baked image.
#[test]
fn a_gltf_base_colour_texture_and_texcoord_0_are_read() {
    let dir = board_folder(
        "texture-gltf",
        &board_scene(2, "texture = \"chessboard.png\""),
    );
    let out = dir.join("out");
    let o = relexport()
        .args(["export", "--quiet"])
        .arg(dir.join("scene.toml"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let frame = out.join("frame_00001.glb");
    let (mesh, _) = relexport_exporters::mesh_import::load(&frame).unwrap();
    let uvs = mesh.uvs.as_ref().expect("TEXCOORD_0 read");
    assert_eq!(uvs.len(), mesh.positions.len());
    let t = mesh.texture.as_ref().expect("baseColorTexture read");
    assert_eq!((t.width(), t.height()), (192, 192));
    // The texels are the frame's PNG decoded from sRGB.
    let (_, image) = frame_image(&frame);
    let first = relexport::raster::srgb_decode(f64::from(image.get_pixel(0, 0)[0]) / 255.0);
    assert!((t.texel(0, 0).x - first).abs() < 1e-6);
}

/// A frame file's glTF document and its (first) image, decoded.
pub fn frame_image(path: &std::path::Path) -> (gltf::Gltf, image::RgbImage) {
    let doc = gltf::Gltf::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let blob = doc.blob.as_deref().unwrap();
    let img = doc.images().next().expect("an image");
    let gltf::image::Source::View { view, mime_type } = img.source() else {
        panic!("the image is not embedded")
    };
    assert_eq!(mime_type, "image/png");
    let bytes = &blob[view.offset()..view.offset() + view.length()];
    let decoded = image::load_from_memory(bytes).unwrap().to_rgb8();
    (doc, decoded)
}

fn refused(name: &str, text: &str, files: &[(&str, &[u8])]) -> String {
    let (o, out) = export_text(name, text, files);
    assert!(!o.status.success(), "{name}: accepted");
    assert!(
        !out.join("frame_00000.glb").exists(),
        "{name}: wrote a frame though refused"
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn png(width: u32, height: u32) -> Vec<u8> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(
            &vec![128u8; (3 * width * height) as usize],
            width,
            height,
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
    out
}

#[test]
fn bad_textures_are_refused_naming_the_object_and_the_file() {
    let with = |t: &str| board_scene(1, &format!("texture = \"{t}\""));
    let e = refused("tex-missing", &with("nope.png"), &[]);
    assert!(
        e.contains("\"board\"") && e.contains("nope.png") && e.contains("cannot read"),
        "{e}"
    );
    let e = refused(
        "tex-garbage",
        &with("bad.png"),
        &[("bad.png", b"these are not pixels")],
    );
    assert!(
        e.contains("bad.png") && e.contains("not a PNG or JPEG"),
        "{e}"
    );
    let wide = png(9000, 1);
    let e = refused("tex-wide", &with("wide.png"), &[("wide.png", &wide)]);
    assert!(e.contains("9000 × 1") && e.contains("8192"), "{e}");
    let e = refused("tex-gif", &with("board.gif"), &[]);
    assert!(
        e.contains("scene.toml:") && e.contains("not a .png or .jpg"),
        "{e}"
    );
    let cylinder = with("chessboard.png").replace("builtin:plane", "builtin:cylinder");
    let e = refused("tex-cylinder", &cylinder, &[]);
    assert!(
        e.contains("builtin:cylinder has no texture coordinates"),
        "{e}"
    );
    let banded = format!(
        "{}bands = [0.5, 0.5, 0.5, 0.5, 0.5]\n",
        with("chessboard.png")
    );
    let e = refused("tex-bands", &banded, &[]);
    assert!(e.contains("either a texture or bands"), "{e}");
    let clock = format!(
        "{}[[object.pattern]]\nlength = 1.0\nwidth = 0.1\nperiod = 4.0\nemission = {{ blackbody_k = 3000 }}\n",
        with("chessboard.png")
    );
    let e = refused("tex-pattern", &clock, &[]);
    assert!(e.contains("cannot carry clock patterns"), "{e}");
    // Texture coordinates that tile.
    let obj = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nvt 0 0\nvt 2.5 0\nvt 1 1\nf 1/1 3/3 2/2\n";
    let text = with("small.png").replace(
        "mesh = \"builtin:plane\"\nsegments = 8",
        "mesh = \"tri.obj\"",
    );
    let small = png(4, 4);
    let e = refused(
        "tex-tiling",
        &text,
        &[("tri.obj", obj.as_bytes()), ("small.png", &small)],
    );
    assert!(
        e.contains("tri.obj") && e.contains("outside [0, 1]") && e.contains("vertex 2"),
        "{e}"
    );
    // A scene texture on a mesh without coordinates.
    let obj = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nf 1 3 2\n";
    let e = refused(
        "tex-no-uv",
        &text,
        &[("tri.obj", obj.as_bytes()), ("small.png", &small)],
    );
    assert!(
        e.contains("tri.obj") && e.contains("texture coordinates"),
        "{e}"
    );
}

/// The bench's figures need a textured scene that is the example: it loads and bakes.
#[test]
fn the_textured_examples_load_and_bake() {
    for name in ["textured_globe.toml", "plate6_textured_board.toml"] {
        let loaded =
            relexport_exporters::export::load_scene(&repo().join("examples").join(name)).unwrap();
        let f = loaded.plan.frame(loaded.plan.scene.time.frames / 4);
        let textured: Vec<_> = f.objects.iter().filter(|o| o.texture.is_some()).collect();
        assert_eq!(textured.len(), 1, "{name}");
    }
}

/// Betts' board as one textured plane draws as the 36 tiles it replaces: per-texel colour of a
/// chessboard texture against per-vertex colour of uniformly coloured tiles, the same everywhere
/// but on the squares' edges (bilinear filtering across them).
#[test]
fn one_textured_plane_draws_as_the_tiles_it_replaces() {
    let render = |name: &str| {
        let loaded =
            relexport_exporters::export::load_scene(&repo().join("examples").join(name)).unwrap();
        relexport_exporters::preview::render(
            &loaded.plan,
            None,
            60,
            &relexport_exporters::preview::PreviewOptions {
                size: Some([480, 270]),
                ..Default::default()
            },
        )
        .to_srgb8(1.0)
    };
    let (tiles, textured) = (
        render("plate6_board.toml"),
        render("plate6_textured_board.toml"),
    );
    let diffs: Vec<u8> = tiles
        .chunks(3)
        .zip(textured.chunks(3))
        .map(|(a, b)| (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap())
        .collect();
    let lit = tiles.chunks(3).filter(|p| p.iter().any(|&c| c > 8)).count();
    assert!(lit > 20_000, "the board in view: {lit} pixels");
    let mean = diffs.iter().map(|&d| f64::from(d)).sum::<f64>() / diffs.len() as f64;
    let far = diffs.iter().filter(|&&d| d > 30).count() as f64 / lit as f64;
    // Measured: mean 0.35, 2.4 % of the lit pixels (on the squares' edges) off by more than 30.
    assert!(
        mean < 1.0 && far < 0.05,
        "mean {mean} levels, {far} of the lit pixels off by > 30"
    );
}

/// A square whose MTL gives an emissive texture (`map_Ke`) and no other light.
fn glowing_square(dir: &std::path::Path, velocity: &str) -> std::path::PathBuf {
    let obj = "mtllib glow.mtl\nusemtl glow\n\
               v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n\
               vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n\
               f 1/1 3/3 2/2\nf 1/1 4/4 3/3\n";
    std::fs::write(dir.join("square.obj"), obj).unwrap();
    std::fs::write(
        dir.join("glow.mtl"),
        "newmtl glow\nKd 0 0 0\nmap_Ke glow.png\n",
    )
    .unwrap();
    let scene = dir.join("glow.toml");
    std::fs::write(
        &scene,
        format!(
            "[time]\nframes = 2\nend = 1.0\n[observer]\nposition = [0.0, 6.0, 8.0]\n\
             look = [0.0, -0.6, -1.0]\nresolution = [480, 270]\n[ambient]\nintensity = 0.0\n\
             [[object]]\nname = \"glow\"\nmesh = \"square.obj\"\nscale = 4.0\nalbedo = [0.0, 0.0, 0.0]\n\
             position = [0.0, 0.0, -4.0]\nvelocity = {velocity}\n"
        ),
    )
    .unwrap();
    scene
}

/// An emissive texture at rest shows its own colour: a white texel emits daylight of luminance
/// 1, which is linear sRGB (1, 1, 1) (D65 is sRGB's white point); a grey one in proportion.
#[test]
fn an_emissive_texture_at_rest_shows_its_own_colour() {
    let dir = scratch("texture-glow");
    // Left half white, right half sRGB 188 (linear 0.5029).
    let (w, h) = (8u32, 4u32);
    let rgb: Vec<u8> = (0..w * h)
        .flat_map(|i| {
            if i % w < w / 2 {
                [255u8; 3]
            } else {
                [188u8; 3]
            }
        })
        .collect();
    let mut png_bytes = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png_bytes)
            .write_image(&rgb, w, h, image::ExtendedColorType::Rgb8)
            .unwrap();
    }
    std::fs::write(dir.join("glow.png"), png_bytes).unwrap();
    let scene = glowing_square(&dir, "[0.0, 0.0, 0.0]");
    let loaded = relexport_exporters::export::load_scene(&scene).unwrap();
    let baked = loaded.plan.frame(0).objects[0].texture.clone().unwrap();
    assert_eq!((baked.width(), baked.height()), (w, h));
    for y in 0..h {
        for x in 0..w {
            let expected = if x < w / 2 { 1.0 } else { 0.502_886_5 };
            let t = baked.texel(x, y);
            assert!(
                (t - glam::DVec3::splat(expected)).abs().max_element() < 5e-3 * expected,
                "texel ({x}, {y}): {t} against {expected}"
            );
        }
    }
}

/// A glowing square passing at 0.8c: the preview of its baked texture and the tracer's lookup
/// of the emissive texture at every hit, with the exact D, agree.
#[test]
fn a_moving_emissive_texture_agrees_with_the_reference_tracer() {
    let dir = scratch("texture-glow-moving");
    std::fs::write(dir.join("glow.png"), chessboard()).unwrap();
    let scene = glowing_square(&dir, "[0.8, 0.0, 0.0]");
    let loaded = relexport_exporters::export::load_scene(&scene).unwrap();
    let plan = &loaded.plan;
    let (exact, drawn) = (traced(plan, 1), preview(plan, 1));
    let a = relexport::trace::agreement(&exact, &drawn);
    assert!(a.object_pixels > 2000, "in view: {a:?}");
    let (mean, median, p95, _) = colour_difference(&drawn, &exact.to_image());
    assert!(
        mean < 0.03 && median < 0.003 && p95 < 0.05,
        "colour difference mean {mean}, median {median}, p95 {p95}"
    );
    // Lit by nothing else, it is its emission: an unlit black surface would be black.
    assert!(drawn.color.iter().any(|c| c.iter().sum::<f32>() > 0.1));
}

/// A .gltf square with a base colour and an emissive texture (times its emissive factor), every
/// buffer and image a data: URI: both textures are read, the emission scaled by the factor.
#[test]
fn a_gltf_emissive_texture_is_read_with_its_factor() {
    let dir = scratch("texture-gltf-glow");
    let positions: [[f32; 3]; 4] = [
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ];
    let uvs: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let indices: [u32; 6] = [0, 2, 1, 0, 3, 2];
    let mut bin = Vec::new();
    bin.extend(positions.iter().flatten().flat_map(|x| x.to_le_bytes()));
    bin.extend(uvs.iter().flatten().flat_map(|x| x.to_le_bytes()));
    bin.extend(indices.iter().flat_map(|x| x.to_le_bytes()));
    let grey = png(2, 2);
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32},
            {"buffer": 0, "byteOffset": 80, "byteLength": 24}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-1.0, 0.0, -1.0], "max": [1.0, 0.0, 1.0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "images": [{"uri": format!("data:image/png;base64,{}", base64(&grey))}],
        "textures": [{"source": 0}],
        "materials": [{
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
            "emissiveTexture": {"index": 0},
            "emissiveFactor": [0.5, 0.25, 0.0]
        }],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0
    });
    let path = dir.join("glow.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    let (mesh, _) = relexport_exporters::mesh_import::load(&path).unwrap();
    assert_eq!(mesh.uvs.as_ref().map(Vec::len), Some(4));
    let albedo = mesh.texture.as_ref().expect("baseColorTexture");
    let glow = mesh.emission_texture.as_ref().expect("emissiveTexture");
    // png() fills sRGB 128: linear 0.2158605, times the factor per channel.
    let a = albedo.texel(1, 1);
    let e = glow.texel(1, 1);
    assert!((a.x - 0.215_860_5).abs() < 1e-6, "{a}");
    for (got, f) in [(e.x, 0.5), (e.y, 0.25), (e.z, 0.0)] {
        assert!((got - 0.215_860_5 * f).abs() < 1e-6, "{e}");
    }
}

/// The textured globe at 0.9c (the scene the Blender, pyvista and POV-Ray tests render): the
/// preview and the reference tracer agree on it too.
#[test]
fn the_textured_globe_agrees_with_the_reference_tracer() {
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/textured_globe.toml"))
            .unwrap();
    let plan = &loaded.plan;
    for k in [6, 14] {
        let (exact, drawn) = (traced(plan, k), preview(plan, k));
        let a = relexport::trace::agreement(&exact, &drawn);
        assert!(
            a.object_pixels > 5000 && a.coverage_mismatch < 0.02,
            "frame {k}: {a:?}"
        );
        let (mean, median, p95, _) = colour_difference(&drawn, &exact.to_image());
        // Measured: mean 1.1 % and 0.9 %, median 0.08 % and 0.05 %, p95 5.9 % and 3.4 %.
        assert!(
            mean < 0.03 && median < 0.01 && p95 < 0.1,
            "frame {k}: colour difference mean {mean}, median {median}, p95 {p95}"
        );
    }
}
