//! Shape animation: morph targets and their weights keyed in time (glTF 2.0 §3.7.2.2, "Morph
//! Targets", and §3.11, "Animations", with `LINEAR` interpolation).
//!
//! The mesh at time τ has its vertex v at
//!
//! ```text
//! p_v(τ) = p_v + Σᵢ wᵢ(τ) δ_v,i,
//! ```
//!
//! δ_v,i the displacement of v in target i and wᵢ(τ) the weights, interpolated linearly between
//! keys and held before the first key and after the last. Meshes know nothing of motion: τ is
//! just the animation's clock, which the frame stage reads as the object's proper time.

use super::MeshError;
use glam::DVec3;

/// Morph targets and the keyed weights that animate them.
#[derive(Debug, Clone, PartialEq)]
pub struct MorphTargets {
    /// Per target, the displacement of every vertex (mesh coordinates).
    pub displacements: Vec<Vec<DVec3>>,
    /// Key times (scene time units), strictly increasing.
    pub times: Vec<f64>,
    /// Per key, one weight per target.
    pub weights: Vec<Vec<f64>>,
}

impl MorphTargets {
    /// Number of targets.
    pub fn target_count(&self) -> usize {
        self.displacements.len()
    }

    /// The displacement of every vertex with `weights` (one per target) applied.
    pub fn displaced(&self, positions: &[DVec3], weights: &[f64]) -> Vec<DVec3> {
        positions
            .iter()
            .enumerate()
            .map(|(v, p)| {
                self.displacements
                    .iter()
                    .zip(weights)
                    .fold(*p, |p, (d, w)| p + d[v] * *w)
            })
            .collect()
    }

    /// The targets of a mesh renumbered so that its vertex j is the old vertex `origin[j]`.
    pub fn gathered(&self, origin: &[usize]) -> MorphTargets {
        MorphTargets {
            displacements: self
                .displacements
                .iter()
                .map(|d| origin.iter().map(|&v| d[v]).collect())
                .collect(),
            times: self.times.clone(),
            weights: self.weights.clone(),
        }
    }

    /// Checks the targets against a mesh of `vertices` vertices.
    ///
    /// # Errors
    /// [`MeshError::Morph`] naming the target, key or vertex that is wrong.
    pub fn validate(&self, vertices: usize) -> Result<(), MeshError> {
        let bad = |reason: String| Err(MeshError::Morph { reason });
        if self.displacements.is_empty() {
            return bad("no morph target".to_string());
        }
        for (i, d) in self.displacements.iter().enumerate() {
            if d.len() != vertices {
                return bad(format!(
                    "target {i} displaces {} vertices of {vertices}",
                    d.len()
                ));
            }
            if let Some(v) = d.iter().position(|x| !x.is_finite()) {
                return bad(format!(
                    "target {i}: vertex {v} has a non-finite displacement"
                ));
            }
        }
        if self.times.is_empty() || self.times.len() != self.weights.len() {
            return bad(format!(
                "{} key times for {} weight keys (at least one key is needed)",
                self.times.len(),
                self.weights.len()
            ));
        }
        for (k, (t, w)) in self.times.iter().zip(&self.weights).enumerate() {
            if !t.is_finite() || (k > 0 && *t <= self.times[k - 1]) {
                return bad(format!(
                    "key {k}: time {t} is not finite or not after the previous key"
                ));
            }
            if w.len() != self.displacements.len() || w.iter().any(|x| !x.is_finite()) {
                return bad(format!(
                    "key {k}: {} weights for {} targets, or a non-finite weight",
                    w.len(),
                    self.displacements.len()
                ));
            }
        }
        Ok(())
    }
}
