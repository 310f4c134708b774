//! Exponential decays of the transient terms of (20) and (27), stepped without `exp`.

/// Exponential decays e^{−λ_i τ} of the transient terms of (20) and (27) at the RK4 stage
/// times, advanced by exact multiplications with e^{−λ_i h/2} and re-evaluated with `exp`
/// every [`crate::inputs::excitation::RESYNC_STEPS`] steps: 0 instead of 4·K `exp` calls per step,
/// the same bits natively and in WebAssembly.
#[derive(Clone, Debug)]
pub struct Decay<const K: usize> {
    rates: [f64; K],
    half: [f64; K],
    now: [f64; K],
    h: f64,
    steps: u64,
}

impl<const K: usize> Decay<K> {
    /// Decays with rates `rates` (1/s) for step `h` (s), at τ = 0.
    pub fn new(rates: [f64; K], h: f64) -> Self {
        Self {
            rates,
            half: rates.map(|l| libm::exp(-0.5 * l * h)),
            now: [1.0; K],
            h,
            steps: 0,
        }
    }

    /// τ at the start of the current step (s).
    pub fn tau(&self) -> f64 {
        self.steps as f64 * self.h
    }

    /// e^{−λ τ} at the current step's start.
    pub fn now(&self) -> &[f64; K] {
        &self.now
    }

    /// e^{−λ (τ + `STAGE_OFFSET[stage]`·h)}.
    #[inline]
    pub fn stage(&self, stage: usize) -> [f64; K] {
        let mut e = self.now;
        let n = [0, 1, 1, 2][stage];
        for _ in 0..n {
            for i in 0..K {
                e[i] *= self.half[i];
            }
        }
        e
    }

    /// Moves to the next step. Decays below 1e-250 are set to 0: their terms are far below
    /// any measurable length, and subnormal arithmetic is slow on every target.
    pub fn advance(&mut self) {
        self.now = self.stage(3).map(|e| if e < 1e-250 { 0.0 } else { e });
        self.steps += 1;
        if self
            .steps
            .is_multiple_of(crate::inputs::excitation::RESYNC_STEPS)
        {
            let tau = self.tau();
            self.now = self
                .rates
                .map(|l| libm::exp(-l * tau))
                .map(|e| if e < 1e-250 { 0.0 } else { e });
        }
    }
}
