//! One frame as a POV-Ray 3.7 scene, and the files that render a whole sequence.
//!
//! POV-Ray is left-handed (x right, y up, z into the picture). Positions are first taken into
//! the observer camera's axes (x right, y up, looking along −z, right-handed) and then z is
//! negated, so the POV-Ray camera sits at the origin looking along +z with `up y`,
//! `right x·W/H` and `direction z·0.5/tan(φ/2)` — the same vertical field of view φ. Each object
//! is a `mesh2` with one texture per vertex (its display colour, COLOR_0, as an `emission`
//! finish), which POV-Ray interpolates across faces; `assumed_gamma 1.0` keeps colours linear. A
//! textured object is a `mesh2` with `uv_vectors` and one `uv_mapping` texture: its observed
//! texture baked for the frame, an 8-bit sRGB PNG beside the scene
//! (`frame_NNNNN_texture_III.png`, III the object's index; POV-Ray's image v runs up, glTF's
//! down), interpolated bilinearly, as an `emission` finish.
//! Render a frame with `povray -D +W640 +H360 frame_00000.pov`, the sequence with
//! `povray -D sequence.ini`.

use crate::ExportError;
use relexport::{Frame, Plan};
use std::fmt::Write;

fn num(x: f64) -> String {
    // Shortest round-trip form; POV-Ray reads exponents.
    let v = x as f32;
    format!("{v:?}")
}

/// One frame for POV-Ray: the scene and the images it reads (file name, PNG bytes).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PovFrame {
    /// The scene (`frame_NNNNN.pov`).
    pub scene: String,
    /// The baked textures of its textured objects, named as the scene names them.
    pub images: Vec<(String, Vec<u8>)>,
}

impl PovFrame {
    /// Writes the texture images into `dir` (each atomically), before the scene that reads
    /// them; returns their file names, in object order, for the manifest. The scene itself is
    /// the caller's to write.
    ///
    /// # Errors
    /// I/O errors, with the path.
    pub fn write(&self, dir: &std::path::Path) -> Result<Vec<String>, ExportError> {
        self.images
            .iter()
            .map(|(name, png)| {
                crate::files::write_atomic(&dir.join(name), png)?;
                Ok(name.clone())
            })
            .collect()
    }
}

/// The file a frame's scene reads object `object`'s baked texture from.
pub fn texture_file_name(frame: u32, object: usize) -> String {
    format!("frame_{frame:05}_texture_{object:03}.png")
}

/// The POV-Ray scene of a computed frame.
///
/// # Errors
/// [`ExportError::NonFinite`] when a value is not finite (nothing is written).
pub fn frame_pov(plan: &Plan, frame: &Frame) -> Result<PovFrame, ExportError> {
    let mut images = Vec::new();
    let o = &plan.scene.observer;
    let to_camera = relexport::camera::observer_rotation(o, frame.observer_time).inverse();
    let (w, h) = (o.resolution[0], o.resolution[1]);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// relexport frame {} of \"{}\", observer time {}\n// {}\n#version 3.7;\nglobal_settings {{ assumed_gamma 1.0 }}\nbackground {{ rgb 0 }}\n\
         camera {{\n  perspective\n  location <0, 0, 0>\n  up y\n  right x*{}\n  direction z*{}\n}}",
        frame.index,
        plan.scene.name.replace(['"', '\n'], " "),
        frame.observer_time,
        crate::gltf_writer::GENERATOR,
        num(f64::from(w) / f64::from(h)),
        num(0.5 / (o.fov_deg.to_radians() / 2.0).tan()),
    );
    for (i, (obj, data)) in plan.objects.iter().zip(&frame.objects).enumerate() {
        let tris = data.triangles(obj);
        let _ = writeln!(
            s,
            "// object \"{}\"\nmesh2 {{\n  vertex_vectors {{\n    {},",
            obj.name.replace('\n', " "),
            data.positions.len()
        );
        for (i, p) in data.positions.iter().enumerate() {
            let c = to_camera * *p;
            if !c.is_finite() {
                return Err(ExportError::NonFinite {
                    frame: frame.index,
                    object: obj.name.clone(),
                    vertex: i,
                    what: "position",
                    value: c.x + c.y + c.z,
                });
            }
            let _ = writeln!(s, "    <{}, {}, {}>,", num(c.x), num(c.y), num(-c.z));
        }
        if let (Some(uvs), Some(texture)) = (&data.uvs, &data.texture) {
            let _ = writeln!(s, "  }}\n  uv_vectors {{\n    {},", uvs.len());
            for uv in uvs.iter() {
                let _ = writeln!(s, "    <{}, {}>,", num(uv.x), num(1.0 - uv.y));
            }
            let _ = writeln!(s, "  }}\n  face_indices {{\n    {},", tris.len());
            for t in tris {
                let _ = writeln!(s, "    <{}, {}, {}>,", t[0], t[1], t[2]);
            }
            let name = texture_file_name(frame.index, i);
            let _ = writeln!(
                s,
                "  }}\n  uv_mapping\n  texture {{ pigment {{ image_map {{ png \"{name}\" interpolate 2 }} }} finish {{ emission 1 diffuse 0 ambient 0 }} }}\n}}"
            );
            images.push((name, crate::gltf_writer::texture_png(texture)));
            continue;
        }
        let _ = writeln!(s, "  }}\n  texture_list {{\n    {},", data.rgb_hdr.len());
        for c in (0..data.rgb_hdr.len()).map(|i| data.display_color(i)) {
            let _ = writeln!(
                s,
                "    texture {{ pigment {{ rgb <{}, {}, {}> }} finish {{ emission 1 diffuse 0 ambient 0 }} }}",
                num(c.x),
                num(c.y),
                num(c.z)
            );
        }
        let _ = writeln!(s, "  }}\n  face_indices {{\n    {},", tris.len());
        for t in tris {
            let _ = writeln!(
                s,
                "    <{}, {}, {}>, {}, {}, {},",
                t[0], t[1], t[2], t[0], t[1], t[2]
            );
        }
        let _ = writeln!(s, "  }}\n}}");
    }
    Ok(PovFrame { scene: s, images })
}

/// `sequence.pov`: includes the frame file named by POV-Ray's `frame_number`.
pub fn sequence_pov() -> String {
    "// Renders frame_NNNNN.pov for POV-Ray's frame_number; driven by sequence.ini.\n\
     #version 3.7;\n#include concat(\"frame_\", str(frame_number, -5, 0), \".pov\")\n"
        .to_string()
}

/// `sequence.ini`: renders frames `first..=last` at the scene's resolution as `render_NN.png`.
pub fn sequence_ini(plan: &Plan, first: u32, last: u32) -> String {
    let o = &plan.scene.observer;
    format!(
        "; Render the whole sequence: povray -D sequence.ini (PNG frames: render_NN.png)\n\
         Input_File_Name=sequence.pov\nOutput_File_Name=render_\nOutput_File_Type=N\n\
         Initial_Frame={first}\nFinal_Frame={last}\nWidth={}\nHeight={}\nAntialias=On\nDisplay=Off\n\
         File_Gamma=sRGB\n",
        o.resolution[0], o.resolution[1]
    )
}
