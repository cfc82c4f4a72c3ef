//! Figures the panel shows: rolling means of the frame time, the simulation time per step and
//! the renderer's CPU time, kept apart so simulation and rendering can be told apart.

use std::collections::VecDeque;

use isoblob_sim::StepMetrics;

/// How many samples each rolling mean keeps.
const WINDOW: usize = 60;

/// The last [`WINDOW`] values of one figure.
#[derive(Clone, Debug, Default)]
pub struct Rolling {
    values: VecDeque<f64>,
}

impl Rolling {
    pub fn push(&mut self, v: f64) {
        if self.values.len() == WINDOW {
            self.values.pop_front();
        }
        self.values.push_back(v);
    }

    /// Mean of the kept values (0 when there are none).
    pub fn mean(&self) -> f64 {
        if self.values.is_empty() {
            0.0
        } else {
            self.values.iter().sum::<f64>() / self.values.len() as f64
        }
    }

    pub fn clear(&mut self) {
        self.values.clear();
    }
}

/// CPU times of drawing one frame, in milliseconds, as the window measures them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderTimes {
    /// The world renderer's `prepare`: tessellation and uploads.
    pub prepare_ms: f64,
    /// egui: running the UI, tessellating it and uploading its buffers.
    pub ui_ms: f64,
    /// Triangles the world renderer drew.
    pub triangles: u32,
}

/// Everything the statistics section reads.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub frame_ms: Rolling,
    pub step_ms: Rolling,
    pub steps_per_frame: Rolling,
    pub prepare_ms: Rolling,
    pub ui_ms: Rolling,
    pub triangles: u32,
    /// The last step's metrics.
    pub last: StepMetrics,
    /// Largest `|area / rest - 1|` of any object since the scene was loaded or reset.
    pub area_error_seen: f64,
}

impl Stats {
    pub fn record_step(&mut self, m: &StepMetrics) {
        self.step_ms.push(m.step_ms);
        self.area_error_seen = self.area_error_seen.max(m.area_error_max);
        self.last = *m;
    }

    pub fn record_frame(&mut self, frame_ms: f64, steps: u32) {
        self.frame_ms.push(frame_ms);
        self.steps_per_frame.push(steps as f64);
    }

    pub fn record_render(&mut self, t: RenderTimes) {
        self.prepare_ms.push(t.prepare_ms);
        self.ui_ms.push(t.ui_ms);
        self.triangles = t.triangles;
    }

    /// Forgets the simulation's figures (a new scene or a reset), keeping the frame figures.
    pub fn restart(&mut self, m: &StepMetrics) {
        self.step_ms.clear();
        self.area_error_seen = m.area_error_max;
        self.last = *m;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rolling_means_forget_old_values() {
        let mut r = Rolling::default();
        assert_eq!(r.mean(), 0.0);
        for _ in 0..WINDOW {
            r.push(10.0);
        }
        for _ in 0..WINDOW {
            r.push(2.0);
        }
        assert_eq!(r.mean(), 2.0);
    }
}
