/// Frame times `t0 + j * interval`, `j = 0, 1, ...` (each a product, so no drift from sums),
/// for writing trajectories at exact times by dense output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameClock {
    t0: f64,
    interval: f64,
    next: usize,
}

impl FrameClock {
    /// Frames every `interval` seconds from `t0`; the next frame is frame 1.
    pub fn new(t0: f64, interval: f64) -> Self {
        Self {
            t0,
            interval,
            next: 1,
        }
    }

    /// Index of the next frame.
    pub fn next_index(&self) -> usize {
        self.next
    }

    /// Time of the next frame (s).
    pub fn next_time(&self) -> f64 {
        self.t0 + self.next as f64 * self.interval
    }

    /// Move past the next frame.
    pub fn advance(&mut self) {
        self.next += 1;
    }

    /// Whether the next frame falls in a step ending at `t_new` (s): at or before it, up to a
    /// rounding slack of `1e-9` frame intervals, so a frame on `t_new` is not pushed past it.
    pub fn due_by(&self, t_new: f64) -> bool {
        self.next_time() <= t_new + 1e-9 * self.interval
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_times_are_products_not_sums() {
        let mut c = FrameClock::new(0.0, 0.1);
        let mut sum = 0.1;
        for _ in 0..9 {
            sum += 0.1;
            c.advance();
        }
        // Frame 10 is at 10 * 0.1 = 1.0 exactly; ten added tenths are 0.9999999999999999.
        assert_eq!(c.next_index(), 10);
        assert_eq!(c.next_time(), 1.0);
        assert_ne!(sum, 1.0);
        assert!(c.due_by(1.0));
        assert!(!c.due_by(0.99));
    }
}
