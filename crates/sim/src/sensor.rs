//! The attitude sensor's state during a run: samples taken, in flight and delivered, held
//! between deliveries (zero-order hold). Preallocated; deterministic per seed.

use std::collections::VecDeque;

use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use softgrasp_spatial::so3;

use crate::SensorSettings;

/// The most samples a sensor may have in flight, `(latency + longest step) × rate`: its queue
/// is preallocated.
pub const MAX_SAMPLES_IN_FLIGHT: f64 = 1e6;

/// `(latency + h_max) × rate`: the samples in flight over a step of `h_max`.
pub(crate) fn samples_in_flight(settings: &SensorSettings, h_max: f64) -> f64 {
    (settings.latency + h_max) * settings.rate
}

/// Samples of [`SensorSettings`] between the start of a run and now.
#[derive(Debug, Clone)]
pub(crate) struct SensorState {
    settings: SensorSettings,
    /// `(delivery time, measured attitude)`, oldest first; the front one is delivered.
    queue: VecDeque<(f64, Matrix3<f64>)>,
    /// The end of the last accepted step: deliveries up to it are seen from it on; later ones
    /// only strictly after their time, so that a step ending at a delivery integrates up to
    /// it with the value held before (the left limit).
    released: f64,
    /// Start time and count of samples taken (sample `k` is at `start + k / rate`).
    start: f64,
    taken: u64,
    rng: ChaCha8Rng,
}

impl SensorState {
    /// A sensor that has seen nothing yet (and reserves nothing); [`SensorState::reset`]
    /// starts it.
    pub(crate) fn new(settings: SensorSettings) -> Self {
        Self {
            settings,
            queue: VecDeque::new(),
            released: f64::NEG_INFINITY,
            start: 0.0,
            taken: 0,
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
        }
    }

    /// Room for every sample in flight when steps are at most `h_max` long, so that sampling
    /// never allocates: `(latency + h_max) × rate` (at most [`MAX_SAMPLES_IN_FLIGHT`], which
    /// [`crate::Simulator::new`] checks) and the one held.
    pub(crate) fn reserve_for_step(&mut self, h_max: f64) {
        let in_flight = samples_in_flight(&self.settings, h_max).min(MAX_SAMPLES_IN_FLIGHT);
        let needed = in_flight.ceil() as usize + 3;
        self.queue.reserve(needed.saturating_sub(self.queue.len()));
    }

    /// Starts over at time `t` with attitude `R_WO`: the controller sees `R_WO` until the first
    /// sample (taken now) is delivered; the noise stream restarts from the seed.
    pub(crate) fn reset(&mut self, t: f64, R_WO: &Matrix3<f64>) {
        self.queue.clear();
        self.queue.push_back((f64::NEG_INFINITY, *R_WO));
        self.rng = ChaCha8Rng::seed_from_u64(self.settings.seed);
        (self.start, self.taken) = (t, 0);
        self.released = t;
        self.sample(t, R_WO, t, R_WO);
    }

    /// Takes the samples due in `(t0, t1]` (and at `t0 = t1`) from a step that went from
    /// `R0` at `t0` to `R1` at `t1`, each at its own time on the geodesic between the two, and
    /// drops those no reading at `t ≥ t1` can see.
    pub(crate) fn sample(&mut self, t0: f64, R0: &Matrix3<f64>, t1: f64, R1: &Matrix3<f64>) {
        let eps = 1e-12 * t1.abs().max(1.0);
        let step = so3::log(&(R1 * R0.transpose()));
        while self.next_sample() <= t1 + eps {
            let t_k = self.next_sample();
            let s = if t1 > t0 { ((t_k - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 1.0 };
            let R_true = so3::exp(&(step * s)) * R0;
            let n = Vector3::from_fn(|_, _| StandardNormal.sample(&mut self.rng));
            let R_measured = so3::exp(&(n * self.settings.noise)) * R_true;
            if self.queue.len() == self.queue.capacity() {
                // Full only if the steps are longer than reserved for: drop the oldest.
                self.queue.pop_front();
            }
            self.queue.push_back((t_k + self.settings.latency, R_measured));
            self.taken += 1;
        }
        while self.queue.len() >= 2 && self.queue[1].0 <= t1 + eps {
            self.queue.pop_front();
        }
        // (A backward step takes no sample and releases nothing new.)
        self.released = self.released.max(t1);
    }

    /// Time of the next sample, `start + taken / rate`.
    fn next_sample(&self) -> f64 {
        self.start + self.taken as f64 / self.settings.rate
    }

    /// The attitude the controller sees at `t`: the last sample delivered before `t` (or at
    /// `t`, once a step has ended there), the oldest held if none is yet; `None` before
    /// [`SensorState::reset`]. Changes nothing, so stages and retried steps at earlier times
    /// read consistently.
    pub(crate) fn read(&self, t: f64) -> Option<Matrix3<f64>> {
        let eps = 1e-12 * t.abs().max(1.0);
        let seen = |t_d: f64| t_d < t - eps || t_d <= self.released + eps;
        let delivered = self.queue.iter().rev().find(|(t_d, _)| seen(*t_d));
        delivered.or(self.queue.front()).map(|(_, R)| *R)
    }
}
