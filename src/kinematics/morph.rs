//! Shape animation in the origin's rest frame: morph-target weights keyed in the origin's proper
//! time, interpolated linearly (glTF's `LINEAR` weights).
//!
//! In the rest frame S′ of the origin, the body point with rest offset r and target
//! displacements δᵢ (after scale and rotation) is at
//!
//! ```text
//! x′(t′) = r + Σᵢ wᵢ(t′) δᵢ,
//! ```
//!
//! t′ the origin's proper time (S′'s time, reading 0 at world time 0) and wᵢ linear between keys
//! t_k and held outside them. So between two keys every point moves in a straight line at the
//! constant velocity u_k = Σᵢ (wᵢ,k+1 − wᵢ,k) δᵢ / (t_k+1 − t_k), and its own clock runs at
//! √(1 − |u_k|²) of the origin's; a key interval where some point's |u_k| reaches 1 is not a
//! motion a body can make. The animation is read at the rest-frame time of each point's own
//! event: a point emitting at S′ time t′ shows the shape of t′, so the seen animation of an
//! approaching body runs fast by its Doppler factor and its far side lags its near side.

use super::spin::key_interval;
use glam::DVec3;

/// Morph-target weights keyed in the origin's proper time (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MorphWeights {
    /// Key times (origin proper time, internal units), strictly increasing.
    times: Vec<f64>,
    /// Per key, one weight per target (`targets` of them), flattened.
    weights: Vec<f64>,
    /// The number of targets.
    targets: usize,
}

impl MorphWeights {
    /// Keys of `targets` weights each at `times` (internal units). `None` unless there is at
    /// least one key, the times are finite and strictly increasing and every key has `targets`
    /// finite weights.
    pub fn new(times: &[f64], weights: &[Vec<f64>], targets: usize) -> Option<MorphWeights> {
        let valid = !times.is_empty()
            && times.len() == weights.len()
            && times.iter().all(|t| t.is_finite())
            && times.windows(2).all(|w| w[0] < w[1])
            && weights
                .iter()
                .all(|w| w.len() == targets && w.iter().all(|x| x.is_finite()));
        valid.then(|| MorphWeights {
            times: times.to_vec(),
            weights: weights.concat(),
            targets,
        })
    }

    /// The key times (internal units).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The number of targets.
    pub fn targets(&self) -> usize {
        self.targets
    }

    fn key(&self, k: usize) -> &[f64] {
        &self.weights[k * self.targets..(k + 1) * self.targets]
    }

    /// Target `i`'s weight at time `t`.
    pub fn weight(&self, i: usize, t: f64) -> f64 {
        match key_interval(&self.times, t) {
            Err(k) => self.key(k)[i],
            Ok((k, dt)) => {
                let s = dt / (self.times[k + 1] - self.times[k]);
                let (a, b) = (self.key(k)[i], self.key(k + 1)[i]);
                a + (b - a) * s
            }
        }
    }

    /// Σᵢ wᵢ(t) δᵢ for one point's displacements `deltas` (one per target).
    pub fn offset(&self, deltas: &[DVec3], t: f64) -> DVec3 {
        debug_assert_eq!(deltas.len(), self.targets);
        match key_interval(&self.times, t) {
            Err(k) => sum(self.key(k), deltas),
            Ok((k, dt)) => {
                let s = dt / (self.times[k + 1] - self.times[k]);
                self.key(k)
                    .iter()
                    .zip(self.key(k + 1))
                    .zip(deltas)
                    .fold(DVec3::ZERO, |acc, ((a, b), d)| acc + *d * (a + (b - a) * s))
            }
        }
    }

    /// The velocity Σᵢ ẇᵢ(t) δᵢ of the point with displacements `deltas` (zero outside the
    /// keys).
    pub fn velocity(&self, deltas: &[DVec3], t: f64) -> DVec3 {
        match key_interval(&self.times, t) {
            Err(_) => DVec3::ZERO,
            Ok((k, _)) => self.interval_velocity(deltas, k),
        }
    }

    /// u_k: the velocity between key `k` and key `k + 1`.
    pub fn interval_velocity(&self, deltas: &[DVec3], k: usize) -> DVec3 {
        let span = self.times[k + 1] - self.times[k];
        self.key(k)
            .iter()
            .zip(self.key(k + 1))
            .zip(deltas)
            .fold(DVec3::ZERO, |acc, ((a, b), d)| acc + *d * ((b - a) / span))
    }

    /// The largest |Σᵢ wᵢ δᵢ| at any key: how far the animation takes the point from where it
    /// rests (the offset is linear between keys, so its extreme is at one).
    pub fn reach(&self, deltas: &[DVec3]) -> f64 {
        (0..self.times.len())
            .map(|k| sum(self.key(k), deltas).length())
            .fold(0.0, f64::max)
    }
}

fn sum(weights: &[f64], deltas: &[DVec3]) -> DVec3 {
    weights
        .iter()
        .zip(deltas)
        .fold(DVec3::ZERO, |acc, (w, d)| acc + *d * *w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_interpolate_linearly_and_hold_outside_the_keys() {
        let w = MorphWeights::new(&[1.0, 3.0], &[vec![0.0, 1.0], vec![1.0, 0.0]], 2).unwrap();
        let d = [DVec3::X, DVec3::Y];
        assert_eq!(w.offset(&d, 0.0), DVec3::Y);
        assert_eq!(w.offset(&d, 5.0), DVec3::X);
        assert!((w.offset(&d, 2.5) - DVec3::new(0.75, 0.25, 0.0)).length() < 1e-15);
        assert!((w.weight(0, 2.5) - 0.75).abs() < 1e-15);
        // (1, 0) − (0, 1) over 2 time units.
        assert!((w.velocity(&d, 2.0) - DVec3::new(0.5, -0.5, 0.0)).length() < 1e-15);
        assert_eq!(w.velocity(&d, 4.0), DVec3::ZERO);
        assert!((w.interval_velocity(&d, 0).length() - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((w.reach(&d) - 1.0).abs() < 1e-15);
        assert!(MorphWeights::new(&[1.0, 1.0], &[vec![0.0], vec![1.0]], 1).is_none());
        assert!(MorphWeights::new(&[1.0], &[vec![0.0, f64::NAN]], 2).is_none());
    }
}
