//! Particle storage: one contiguous buffer per state variable across particles
//! (structure of arrays), padded to whole [`Lanes`] batches.

use netobs_dynamics::{Scalar, VectorField};

use crate::lanes::{LANES, Lanes};
use crate::normal::{BLOCK, NormalLanes};

/// N_p particles of an n-dimensional state; variable v of particle p lives at
/// `states[v * stride + p]`. Slots p ≥ N_p are padding and never carry weight.
#[derive(Debug, Clone)]
pub struct Particles {
    dim: usize,
    count: usize,
    stride: usize,
    states: Vec<f64>,
    spare: Vec<f64>,
    batch: Vec<Lanes>,
    batch_rate: Vec<Lanes>,
    noise: Vec<f64>,
}

impl Particles {
    /// `count` particles, all at `x0`.
    pub fn new(count: usize, x0: &[f64]) -> Self {
        let dim = x0.len();
        let stride = count.div_ceil(LANES) * LANES;
        let mut states = vec![0.0; dim * stride];
        for (v, &x) in x0.iter().enumerate() {
            states[v * stride..(v + 1) * stride].fill(x);
        }
        Particles {
            dim,
            count,
            stride,
            spare: states.clone(),
            states,
            batch: vec![Lanes::constant(0.0); dim],
            batch_rate: vec![Lanes::constant(0.0); dim],
            noise: vec![0.0; (dim * LANES).div_ceil(BLOCK) * BLOCK],
        }
    }

    pub fn count(&self) -> usize {
        self.count
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Variable v of every particle (padding excluded).
    pub fn variable(&self, v: usize) -> &[f64] {
        &self.states[v * self.stride..v * self.stride + self.count]
    }

    /// Sets every variable of particle p to `value`.
    pub fn reset_particle(&mut self, p: usize, value: f64) {
        for v in 0..self.dim {
            self.states[v * self.stride + p] = value;
        }
    }

    #[inline(always)]
    /// Per-particle Σ_v x_v into `out` (non-finite iff some variable is, barring overflow).
    pub fn state_sums(&self, out: &mut [f64]) {
        out[..self.count].fill(0.0);
        for v in 0..self.dim {
            for (o, &x) in out[..self.count].iter_mut().zip(self.variable(v)) {
                *o += x;
            }
        }
    }

    /// One Euler step of every particle: x ← x + Δt f(x) + σ_w ξ, ξ ~ N(0, I),
    /// the draws taken batch by batch, variable by variable, lane by lane
    /// (padding lanes draw too, so the order never depends on N_p mod LANES).
    #[inline(always)]
    pub fn propagate<F: VectorField>(&mut self, f: &F, dt: f64, sigma_w: f64, normals: &mut NormalLanes) {
        let stride = self.stride;
        for start in (0..stride).step_by(LANES) {
            for v in 0..self.dim {
                let at = v * stride + start;
                self.batch[v] = Lanes(self.states[at..at + LANES].try_into().expect("LANES-sized slice"));
            }
            f.eval(&self.batch, &mut self.batch_rate);
            for block in self.noise.chunks_exact_mut(BLOCK) {
                normals.fill_block(block.try_into().expect("BLOCK-sized chunk"));
            }
            // Every input read into registers before the one store: the buffers
            // are heap blocks the compiler cannot prove disjoint, and this order
            // lets it vectorise the lane loop anyway.
            let noise = self.noise.chunks_exact(LANES);
            for (v, ((x, rate), noise)) in self.batch.iter().zip(&self.batch_rate).zip(noise).enumerate() {
                let (x, rate) = (x.0, rate.0);
                let noise: [f64; LANES] = noise.try_into().expect("LANES-sized chunk");
                let mut next = [0.0; LANES];
                for l in 0..LANES {
                    next[l] = x[l] + dt * rate[l] + sigma_w * noise[l];
                }
                let at = v * stride + start;
                self.states[at..at + LANES].copy_from_slice(&next);
            }
        }
    }

    #[inline(always)]
    /// Replaces particle p by a copy of particle `ancestors[p]`.
    pub fn select(&mut self, ancestors: &[usize]) {
        let stride = self.stride;
        for v in 0..self.dim {
            let from = &self.states[v * stride..(v + 1) * stride];
            let to = &mut self.spare[v * stride..(v + 1) * stride];
            for (slot, &a) in to.iter_mut().zip(ancestors) {
                *slot = from[a];
            }
        }
        std::mem::swap(&mut self.states, &mut self.spare);
    }
}
