//! The observer's pinhole camera: a rectilinear projection from the observer frame to pixels,
//! shared by the preview rasterizer and by the subdivision tolerance (which is measured in
//! pixels of this camera).
//!
//! A point with camera coordinates (x, y, z) (camera looking along −z, +y up) lands at
//! u = W/2 · (1 + f x/(a w)), v = H/2 · (1 − f y/w), w = −z, f = 1/tan(φ/2), a = W/H, φ the
//! vertical field of view.

use glam::{DMat3, DQuat, DVec2, DVec3, DVec4};

/// The camera orientation in the observer frame: the rotation taking the camera's local axes
/// (looking along −Z, +Y up — the glTF convention) to `look` and `up`.
pub fn camera_rotation(look: DVec3, up: DVec3) -> DQuat {
    let back = -look.normalize();
    let right = up.cross(back).normalize();
    let up = back.cross(right);
    DQuat::from_mat3(&DMat3::from_cols(right, up, back)).normalize()
}

/// A pinhole camera at the observer frame's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Rotation from camera axes (−Z forward, +Y up) to observer-frame axes.
    pub rotation: DQuat,
    /// Vertical field of view in radians, in (0, π).
    pub fov_y: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Near clipping distance along the view axis (scene length units). Default value: 1e-3.
    pub near: f64,
}

/// The observer's camera rotation at observer proper time `tau`: from `look` and `up`, or
/// slerped between the keys of a turning camera ([`crate::scene::ObserverSpec::turns`]) and held
/// beyond them.
pub fn observer_rotation(o: &crate::scene::ObserverSpec, tau: f64) -> DQuat {
    let key = |i: usize| camera_rotation(o.turns[i].1, o.turns[i].2);
    match o.turns.iter().position(|(t, _, _)| *t > tau) {
        None if o.turns.is_empty() => camera_rotation(o.look, o.up),
        None => key(o.turns.len() - 1),
        Some(0) => key(0),
        Some(i) => {
            let (t0, t1) = (o.turns[i - 1].0, o.turns[i].0);
            key(i - 1).slerp(key(i), (tau - t0) / (t1 - t0)).normalize()
        }
    }
}

impl Camera {
    /// The camera of a scene's observer, at its resolution, oriented by `look` and `up` (for a
    /// turning camera, see [`Camera::from_observer_at`]).
    pub fn from_observer(o: &crate::scene::ObserverSpec) -> Camera {
        Camera {
            rotation: camera_rotation(o.look, o.up),
            fov_y: o.fov_deg.to_radians(),
            width: o.resolution[0],
            height: o.resolution[1],
            near: 1e-3,
        }
    }

    /// The camera of a scene's observer at observer proper time `tau` ([`observer_rotation`]).
    pub fn from_observer_at(o: &crate::scene::ObserverSpec, tau: f64) -> Camera {
        Camera {
            rotation: observer_rotation(o, tau),
            ..Camera::from_observer(o)
        }
    }

    /// The same camera at another image size (same field of view).
    pub fn with_size(self, width: u32, height: u32) -> Camera {
        Camera {
            width,
            height,
            ..self
        }
    }

    /// Focal length in pixels: f · H/2, the pixel density per radian at the image centre.
    pub fn focal_px(&self) -> f64 {
        f64::from(self.height) / 2.0 / (self.fov_y / 2.0).tan()
    }

    /// Pixel coordinates of an observer-frame point, or `None` when it is not in front of the
    /// near plane.
    pub fn project(&self, p: DVec3) -> Option<DVec2> {
        self.projector().project(p)
    }

    /// Pixel coordinates of a point that projects within one image size of the image (a guard
    /// band around it), else `None`: beyond that, pixel distances on the image plane grow
    /// without bound towards the camera plane and mean nothing for the picture.
    pub fn project_near_view(&self, p: DVec3) -> Option<DVec2> {
        self.projector().project_near_view(p)
    }

    /// Homogeneous clip coordinates (x, y, unused, w) of an observer-frame point.
    pub fn clip(&self, p: DVec3) -> DVec4 {
        self.projector().clip(p)
    }

    /// [`Camera::clip`] with its constants computed once, for many points.
    pub fn clipper(&self) -> impl Fn(DVec3) -> DVec4 {
        let projector = self.projector();
        move |p| projector.clip(p)
    }

    /// The projection with its constants (inverse rotation, 1/tan(φ/2), aspect) computed once,
    /// for many points; it gives exactly what [`Camera::project`] gives.
    pub fn projector(&self) -> Projector {
        Projector {
            inverse: self.rotation.inverse(),
            f: 1.0 / (self.fov_y / 2.0).tan(),
            aspect: f64::from(self.width) / f64::from(self.height),
            width: f64::from(self.width),
            height: f64::from(self.height),
            near: self.near,
        }
    }
}

/// A [`Camera`]'s projection, prepared ([`Camera::projector`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projector {
    inverse: DQuat,
    f: f64,
    aspect: f64,
    width: f64,
    height: f64,
    near: f64,
}

impl Projector {
    /// [`Camera::clip`].
    #[inline]
    pub fn clip(&self, p: DVec3) -> DVec4 {
        let v = self.inverse * p;
        DVec4::new(self.f * v.x / self.aspect, self.f * v.y, 0.0, -v.z)
    }

    /// [`Camera::project`].
    #[inline]
    pub fn project(&self, p: DVec3) -> Option<DVec2> {
        let c = self.clip(p);
        (c.w > self.near).then(|| {
            DVec2::new(
                self.width * 0.5 * (1.0 + c.x / c.w),
                self.height * 0.5 * (1.0 - c.y / c.w),
            )
        })
    }

    /// [`Camera::project_near_view`].
    #[inline]
    pub fn project_near_view(&self, p: DVec3) -> Option<DVec2> {
        let (w, h) = (self.width, self.height);
        self.project(p)
            .filter(|q| q.x >= -w && q.x <= 2.0 * w && q.y >= -h && q.y <= 2.0 * h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_rotation_maps_axes() {
        let look = DVec3::new(1.0, 0.0, -1.0).normalize();
        let q = camera_rotation(look, DVec3::Y);
        assert!((q * DVec3::NEG_Z - look).length() < 1e-12);
        assert!((q * DVec3::Y - DVec3::Y).length() < 1e-12);
    }
}
