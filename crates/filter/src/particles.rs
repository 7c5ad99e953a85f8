//! Particle storage: one contiguous buffer per state variable across particles
//! (structure of arrays), padded to whole [`Batch`]es.

use netobs_dynamics::VectorField;

use crate::aligned::{Aligned, aligned};
use crate::lanes::Lanes;
use crate::precision::{Batch, NormalPairs};

/// N_p particles of an n-dimensional state in the precision of `B`; variable v of
/// particle p lives at `states[v * stride + p]`. Slots p ≥ N_p are padding and
/// never carry weight.
#[derive(Debug, Clone)]
pub struct Particles<B: Batch = Lanes> {
    dim: usize,
    count: usize,
    stride: usize,
    states: Vec<B::Elem>,
    spare: Vec<B::Elem>,
    batch: Vec<B>,
    batch_rate: Vec<B>,
    noise: Vec<B>,
    finiteness: Aligned<f64>,
    /// The vector field's working memory (model files), reused every batch.
    scratch: Vec<B>,
}

impl<B: Batch> Particles<B> {
    /// `count` particles, all at `x0` (rounded to the precision).
    pub fn new(count: usize, x0: &[f64]) -> Self {
        let dim = x0.len();
        let stride = count.div_ceil(B::WIDTH) * B::WIDTH;
        let mut states = vec![B::elem(0.0); dim * stride];
        for (v, &x) in x0.iter().enumerate() {
            states[v * stride..(v + 1) * stride].fill(B::elem(x));
        }
        Particles {
            dim,
            count,
            stride,
            spare: states.clone(),
            states,
            batch: vec![B::constant(0.0); dim],
            batch_rate: vec![B::constant(0.0); dim],
            noise: vec![B::constant(0.0); dim.div_ceil(2) * 2],
            finiteness: aligned(stride, 0.0),
            scratch: Vec::new(),
        }
    }

    pub fn count(&self) -> usize {
        self.count
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Variable v of every particle (padding excluded).
    pub fn variable(&self, v: usize) -> &[B::Elem] {
        &self.states[v * self.stride..v * self.stride + self.count]
    }

    /// Variable v of every particle (padding excluded), to update in place.
    pub(crate) fn variable_mut(&mut self, v: usize) -> &mut [B::Elem] {
        &mut self.states[v * self.stride..v * self.stride + self.count]
    }

    /// Sets every variable of particle p to `value`.
    pub fn reset_particle(&mut self, p: usize, value: f64) {
        for v in 0..self.dim {
            self.states[v * self.stride + p] = B::elem(value);
        }
    }

    /// Per particle (padding excluded), a value that is finite iff its state is,
    /// as of the last [`Self::propagate`]: Σ_v x_v for f64 particles, Σ_v 0 · x_v
    /// for f32 ones ([`Batch::finiteness_term`]).
    pub fn finiteness(&self) -> &[f64] {
        &self.finiteness[..self.count]
    }

    /// One Euler step of every particle, x_p ← x_{a_p} + Δt f(x_{a_p}) + σ_w ξ_p
    /// with ξ ~ N(0, I), where a_p = `selection[p]`, the ancestors drawn by the
    /// resampling that ended the previous step (copying them is fused into this
    /// pass; one ancestor below N_p per particle), or p itself for `None`.
    /// Records each particle's
    /// [`Self::finiteness`]. The draws are taken batch by batch, a pair of
    /// variables per refill (padding lanes draw too, so the order never depends on
    /// N_p mod `B::WIDTH`).
    #[inline(always)]
    pub fn propagate<F: VectorField>(
        &mut self,
        selection: Option<&[usize]>,
        f: &F,
        dt: f64,
        sigma_w: &[f64],
        normals: &mut B::Normals,
    ) {
        let (stride, width, count) = (self.stride, B::WIDTH, self.count);
        if let Some(ancestors) = selection {
            assert_eq!(ancestors.len(), count, "one ancestor per particle");
            debug_assert!(ancestors.iter().all(|&a| a < count), "ancestors are particles");
        }
        for start in (0..stride).step_by(width) {
            match selection {
                Some(ancestors) => {
                    let batch = &ancestors[start.min(count)..(start + width).min(count)];
                    B::gather(&self.states, stride, start, batch, &mut self.batch);
                }
                None => {
                    for (v, x) in self.batch.iter_mut().enumerate() {
                        *x = B::load(&self.states[v * stride + start..]);
                    }
                }
            }
            f.eval_with(&self.batch, &mut self.batch_rate, &mut self.scratch);
            normals.fill(&mut self.noise);
            let target = if selection.is_some() {
                &mut self.spare
            } else {
                &mut self.states
            };
            let mut finiteness = B::constant(0.0);
            for (v, (((&x, &rate), &noise), &sigma)) in self
                .batch
                .iter()
                .zip(&self.batch_rate)
                .zip(&self.noise)
                .zip(sigma_w)
                .enumerate()
            {
                let next = x + rate.scale(dt) + noise.scale(sigma);
                finiteness += next.finiteness_term();
                next.store(&mut target[v * stride + start..]);
            }
            finiteness.store_f64(&mut self.finiteness[start..]);
        }
        if selection.is_some() {
            std::mem::swap(&mut self.states, &mut self.spare);
        }
    }
}

#[cfg(test)]
mod tests {
    use netobs_dynamics::stream::seeded;
    use netobs_dynamics::{KuramotoParams, Model};
    use netobs_topology::Graph;

    use super::*;
    use crate::lanes::Lanes32;
    use crate::precision::NormalPairs;

    /// Propagating with a selection gives, bit for bit, what copying the
    /// ancestors first and then propagating gives, for whole and partial last
    /// batches, in both precisions.
    fn fused_selection_is_copy_then_propagate<B: Batch>() {
        let g = Graph::from_spec_str("chain5").unwrap();
        let model = Model::Kuramoto(KuramotoParams::default().check(&g, 0).unwrap());
        for count in [1, 7, 17, 20, 33, 500] {
            let mut fused = Particles::<B>::new(count, &model.initial_state(1));
            let mut normals = B::Normals::from_rng(&mut seeded(1));
            // Spread the particles first.
            for _ in 0..5 {
                fused.propagate(None, &model, 0.1, &[0.3; 5], &mut normals);
            }
            let ancestors: Vec<usize> = (0..count).map(|p| (p * p + 3) % count).collect();
            let mut copied = fused.clone();
            for v in 0..copied.dim {
                for (p, &a) in ancestors.iter().enumerate() {
                    copied.states[v * copied.stride + p] = fused.states[v * fused.stride + a];
                }
            }
            let mut copied_normals = normals.clone();
            fused.propagate(Some(&ancestors), &model, 0.1, &[0.3; 5], &mut normals);
            copied.propagate(None, &model, 0.1, &[0.3; 5], &mut copied_normals);
            for v in 0..fused.dim {
                let (a, b): (Vec<f64>, Vec<f64>) = (
                    fused.variable(v).iter().map(|&x| x.into()).collect(),
                    copied.variable(v).iter().map(|&x| x.into()).collect(),
                );
                assert!(
                    a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                    "N_p {count}, variable {v}"
                );
            }
            assert_eq!(fused.finiteness(), copied.finiteness());
        }
    }

    #[test]
    fn fused_selection_f64() {
        fused_selection_is_copy_then_propagate::<Lanes>();
    }

    #[test]
    fn fused_selection_f32() {
        fused_selection_is_copy_then_propagate::<Lanes32>();
    }
}
