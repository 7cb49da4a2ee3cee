//! The one tolerance ([`Tolerance`]): pixels on the observer camera's image plane or an angle on
//! the sky, measured on mapped points; and the Taylor bound that proves an edge or face within it
//! without mapping a point.

use crate::camera::{Camera, Projector};
use glam::DVec3;

/// What an error of "1" means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// `px` pixels on the image plane of `camera` (angles behind the camera converted with the
    /// central pixel density).
    Pixels {
        /// Allowed deviation, pixels.
        px: f64,
        /// The observer camera.
        camera: Camera,
    },
    /// An angle on the observer's sky, radians.
    Angle {
        /// Allowed deviation, radians.
        radians: f64,
    },
}

impl Tolerance {
    /// The same tolerance `factor` times looser.
    pub fn scaled(self, factor: f64) -> Tolerance {
        match self {
            Tolerance::Pixels { px, camera } => Tolerance::Pixels {
                px: px * factor,
                camera,
            },
            Tolerance::Angle { radians } => Tolerance::Angle {
                radians: radians * factor,
            },
        }
    }

    /// Deviation of `m` from the segment `a`–`b` as seen from the origin, in units of the
    /// tolerance (≤ 1 is within tolerance). Zero when a point is at the observer.
    pub fn edge_error(&self, a: DVec3, b: DVec3, m: DVec3) -> f64 {
        self.prepared().edge_error(a, b, m)
    }

    /// Deviation between two points as seen from the origin (the true image of a surface point
    /// and where the flat rendering puts it), in units of the tolerance.
    pub fn point_error(&self, rendered: DVec3, truth: DVec3) -> f64 {
        self.prepared().point_error(rendered, truth)
    }

    /// The tolerance with the camera's constants computed once, for many measurements.
    pub fn prepared(&self) -> PreparedTolerance {
        match *self {
            Tolerance::Pixels { px, camera } => PreparedTolerance {
                pixels: Some((camera.projector(), px, camera.focal_px())),
                radians: 0.0,
            },
            Tolerance::Angle { radians } => PreparedTolerance {
                pixels: None,
                radians,
            },
        }
    }

    /// An upper bound, in units of the tolerance, on [`Tolerance::edge_error`] and
    /// [`Tolerance::point_error`] when the true image lies within `deviation` (apparent length)
    /// of `chord`, the point of the rendered edge or face it is compared with (for an edge, a
    /// point of the segment between its mapped ends); `None` when no finite bound holds.
    ///
    /// On the sky the deviation subtends at most δ/(|x| − δ) radians. On the image plane the
    /// projection's derivative at a point x with view depth w is at most f|x|/w² pixels per
    /// length (f the focal length in pixels), so over the ball of radius δ about the chord point
    /// the image moves at most δ f (|x| + δ)/(w − δ)² pixels; where the chord point is behind
    /// the camera only the angular measure can apply.
    pub fn deviation_bound(&self, chord: DVec3, deviation: f64) -> Option<f64> {
        let b = Bounder::new(self);
        b.bound(b.view(chord), deviation)
    }
}

/// A [`Tolerance`] with the camera's constants computed once ([`Tolerance::prepared`]); it
/// measures exactly as the tolerance does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedTolerance {
    /// The projection, the tolerance in pixels and the focal length in pixels.
    pub(super) pixels: Option<(Projector, f64, f64)>,
    /// The angular tolerance (without pixels).
    pub(super) radians: f64,
}

impl PreparedTolerance {
    /// [`Tolerance::edge_error`].
    pub fn edge_error(&self, a: DVec3, b: DVec3, m: DVec3) -> f64 {
        if !(a.length() > 1e-12 && b.length() > 1e-12 && m.length() > 1e-12) {
            return 0.0;
        }
        if let Some((camera, px, _)) = &self.pixels {
            if let (Some(pa), Some(pb), Some(pm)) = (
                camera.project_near_view(a),
                camera.project_near_view(b),
                camera.project_near_view(m),
            ) {
                return point_segment_distance(pm, pa, pb) / px;
            }
        }
        let (an, bn, mn) = (a.normalize(), b.normalize(), m.normalize());
        // Angle from m̂ to the arc â–b̂: to the great circle when m̂ projects inside the arc,
        // else to the nearer end.
        let n = an.cross(bn);
        let angle = if n.length() > 1e-15 {
            let n = n.normalize();
            let inside = an.cross(mn).dot(n) >= 0.0 && mn.cross(bn).dot(n) >= 0.0;
            if inside {
                mn.dot(n).clamp(-1.0, 1.0).asin().abs()
            } else {
                an.angle_between(mn).min(bn.angle_between(mn))
            }
        } else {
            an.angle_between(mn)
        };
        self.angle_units(angle)
    }

    /// [`Tolerance::point_error`].
    pub fn point_error(&self, rendered: DVec3, truth: DVec3) -> f64 {
        if !(rendered.length() > 1e-12 && truth.length() > 1e-12) {
            return 0.0;
        }
        if let Some((camera, px, _)) = &self.pixels {
            if let (Some(a), Some(b)) = (
                camera.project_near_view(rendered),
                camera.project_near_view(truth),
            ) {
                return a.distance(b) / px;
            }
        }
        self.angle_units(rendered.angle_between(truth))
    }

    fn angle_units(&self, angle: f64) -> f64 {
        match self.pixels {
            Some((_, px, focal)) => angle * focal / px,
            None => angle / self.radians,
        }
    }
}

/// [`Tolerance::deviation_bound`] with its constants computed once, on points already in view
/// coordinates (camera axes for [`Tolerance::Pixels`]; the observer's for [`Tolerance::Angle`]).
pub(super) struct Bounder {
    pub(super) inverse: glam::DQuat,
    /// Tolerance units per radian.
    pub(super) per_radian: f64,
    /// Tolerance units per pixel; `None` for angles.
    pub(super) per_pixel: Option<(f64, f64)>,
    pub(super) near: f64,
}

impl Bounder {
    pub(super) fn new(tolerance: &Tolerance) -> Bounder {
        match *tolerance {
            Tolerance::Angle { radians } => Bounder {
                inverse: glam::DQuat::IDENTITY,
                per_radian: 1.0 / radians,
                per_pixel: None,
                near: 0.0,
            },
            Tolerance::Pixels { px, camera } => Bounder {
                inverse: camera.rotation.inverse(),
                per_radian: camera.focal_px() / px,
                per_pixel: Some((camera.focal_px(), 1.0 / px)),
                near: camera.near,
            },
        }
    }

    pub(super) fn view(&self, x: DVec3) -> DVec3 {
        if self.per_pixel.is_some() {
            self.inverse * x
        } else {
            x
        }
    }

    /// [`Bounder::bound`] for every chord point of a region whose points have view depth at
    /// least `depth` and distance from the observer between `near` and `far`.
    pub(super) fn bound_region(
        &self,
        depth: f64,
        near: f64,
        far: f64,
        deviation: f64,
    ) -> Option<f64> {
        let Some((focal, per_pixel)) = self.per_pixel else {
            return (deviation >= 0.0 && near - deviation > 1e-12)
                .then(|| deviation / (near - deviation) * self.per_radian);
        };
        // In front of the camera every point is at least its depth away.
        if !(deviation >= 0.0 && depth - deviation > self.near.max(1e-12)) {
            return None;
        }
        let angle_units = deviation / (depth - deviation) * self.per_radian;
        let on_image = deviation * focal * (far + deviation) / (depth - deviation).powi(2);
        Some((on_image * per_pixel).max(angle_units))
    }

    pub(super) fn bound(&self, chord: DVec3, deviation: f64) -> Option<f64> {
        let distance = chord.length();
        if !(deviation >= 0.0 && distance - deviation > 1e-12) {
            return None;
        }
        let angle_units = deviation / (distance - deviation) * self.per_radian;
        let Some((focal, per_pixel)) = self.per_pixel else {
            return Some(angle_units);
        };
        let depth = -chord.z;
        if depth <= self.near {
            return Some(angle_units);
        }
        if depth - deviation <= self.near {
            return None;
        }
        let on_image = deviation * focal * (distance + deviation) / (depth - deviation).powi(2);
        Some((on_image * per_pixel).max(angle_units))
    }
}

pub(super) fn point_segment_distance(p: glam::DVec2, a: glam::DVec2, b: glam::DVec2) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}
