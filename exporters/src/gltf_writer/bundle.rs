//! Many frames in one .glb, shown one at a time by a STEP animation of node scale
//! ([`BundleWriter`]).

use super::builder::{raw, Builder};
use super::encoded::EncodedFrame;
use gltf_json as json;
use relexport::Plan;

/// Name of frame k's node in a bundle: `frame_00000`.
pub fn bundle_node_name(k: u32) -> String {
    format!("frame_{k:05}")
}

/// Many frames in one .glb, shown one at a time by a STEP animation of node scale (see the
/// module docs). Push frames in increasing index order, then [`BundleWriter::write`].
#[derive(Default)]
pub struct BundleWriter {
    frames: Vec<EncodedFrame>,
    bytes: usize,
}

impl BundleWriter {
    /// An empty bundle.
    pub fn new() -> BundleWriter {
        BundleWriter::default()
    }

    /// Bytes of the binary chunk so far.
    pub fn byte_size(&self) -> usize {
        self.bytes
    }

    /// Frames pushed so far (first, last), if any.
    pub fn range(&self) -> Option<(u32, u32)> {
        Some((self.frames.first()?.index, self.frames.last()?.index))
    }

    /// Adds a frame: it becomes a node `frame_NNNNN` whose children are its objects.
    pub fn push(&mut self, frame: EncodedFrame) {
        assert!(
            self.frames.last().is_none_or(|f| f.index < frame.index),
            "bundle frames must be pushed in increasing order"
        );
        self.bytes += frame.byte_size();
        self.frames.push(frame);
    }

    /// Writes the .glb: the frame nodes, the camera and the animation.
    ///
    /// Frame k is visible from (k − ½)/fps (from 0 for the first frame of the bundle) until
    /// (k + ½)/fps (forever for the last frame of the scene).
    ///
    /// # Panics
    /// If no frame was pushed (a caller bug).
    pub fn write(&self, plan: &Plan, w: &mut impl std::io::Write) -> std::io::Result<()> {
        let (first, last) = self.range().expect("a bundle holds at least one frame");
        let fps = plan.scene.time.fps;
        let last_of_scene = plan.scene.time.frames - 1;
        let (show, hide) = ([1.0f32; 3], [0.0f32; 3]);
        // The key times and values of every frame node, kept alive for the borrowed pieces.
        let keys: Vec<(Vec<f32>, Vec<[f32; 3]>)> = self
            .frames
            .iter()
            .map(|f| {
                let k = f.index;
                let on = ((f64::from(k) - 0.5) / fps) as f32;
                let off = ((f64::from(k) + 0.5) / fps) as f32;
                let (mut times, mut scales) = if k == 0 {
                    (vec![0.0], vec![show])
                } else {
                    (vec![0.0, on], vec![hide, show])
                };
                if k < last_of_scene {
                    times.push(off);
                    scales.push(hide);
                }
                (times, scales)
            })
            .collect();
        // A turning camera: its rotation at each frame's observation, from when the frame shows.
        let turn_times: Vec<f32> = keys
            .iter()
            .map(|(times, scales)| {
                let shown = scales.iter().position(|s| *s == show).expect("shown");
                times[shown]
            })
            .collect();
        let turn_rotations: Vec<f32> = self
            .frames
            .iter()
            .flat_map(|f| {
                let q = relexport::camera::observer_rotation(&plan.scene.observer, f.observer_time);
                [q.x as f32, q.y as f32, q.z as f32, q.w as f32]
            })
            .collect();
        let mut b = Builder::new();
        let mut nodes = Vec::with_capacity(self.frames.len() + 1);
        let mut channels = Vec::new();
        let mut samplers = Vec::new();
        for (i, (frame, (times, scales))) in self.frames.iter().zip(&keys).enumerate() {
            let children: Vec<_> = frame
                .objects
                .iter()
                .map(|obj| {
                    b.object_node(
                        obj.view(frame.index, None),
                        format!("{}_{:05}", obj.name, frame.index),
                    )
                })
                .collect();
            // Only the first frame shows in a viewer that does not play the animation.
            let node = b.root.push(json::Node {
                name: Some(bundle_node_name(frame.index)),
                children: Some(children),
                scale: (i > 0).then_some([0.0; 3]),
                extras: raw({
                    let mut extras = serde_json::json!({
                        "frame": frame.index,
                        "observer_time": frame.observer_time,
                    });
                    if plan.scene.observer.motion.is_some() {
                        extras["observer_beta"] =
                            serde_json::json!(frame.observer_beta.vector().to_array());
                    }
                    extras
                }),
                ..Default::default()
            });
            nodes.push(node);
            b.step_channel(
                node,
                json::animation::Property::Scale,
                (times, scales.as_flattened(), json::accessor::Type::Vec3),
                &mut samplers,
                &mut channels,
            );
        }
        let camera = b.camera_node(plan, None);
        nodes.push(camera);
        if !plan.scene.observer.turns.is_empty() {
            b.step_channel(
                camera,
                json::animation::Property::Rotation,
                (&turn_times, &turn_rotations, json::accessor::Type::Vec4),
                &mut samplers,
                &mut channels,
            );
        }
        b.root.push(json::Animation {
            name: Some("relexport frames".to_string()),
            channels,
            samplers,
            extensions: None,
            extras: None,
        });
        b.finish(
            &plan.scene.name,
            nodes,
            serde_json::json!({ "frames": [first, last], "fps": fps }),
            w,
        )
    }
}
