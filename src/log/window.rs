//! Sums of one joint over a window of steps (a phase, the learning or the frozen part of a
//! run): the tracking error, τc and the applied τ, and what they give (RMS e, the τc share).

/// One joint's sums over a window of steps. Allocation-free; `Copy`.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Window {
    n: u64,
    e2: f64,
    tc2: f64,
    t2: f64,
}

impl Window {
    /// Adds a step with tracking error `e` (rad), PD torque `tau_c` and applied torque `tau`
    /// (N m).
    pub(crate) fn push(&mut self, e: f64, tau_c: f64, tau: f64) {
        self.n += 1;
        self.e2 += e * e;
        self.tc2 += tau_c * tau_c;
        self.t2 += tau * tau;
    }

    /// Steps added.
    pub(crate) fn n(&self) -> u64 {
        self.n
    }

    /// RMS of e (rad); `None` before the first step.
    pub(crate) fn rms_e(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.e2 / self.n as f64).sqrt())
    }

    /// RMS(τc)/RMS(τ); `None` before the first step or where τ was 0 throughout.
    pub(crate) fn tau_c_share(&self) -> Option<f64> {
        (self.n > 0 && self.t2 > 0.0).then(|| (self.tc2 / self.t2).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::Window;

    #[test]
    fn rms_and_share_by_hand() {
        let mut w = Window::default();
        assert_eq!((w.rms_e(), w.tau_c_share()), (None, None));
        w.push(0.3, 1.0, 2.0);
        w.push(-0.4, -1.0, 0.0);
        assert_eq!(w.n(), 2);
        assert!((w.rms_e().unwrap() - (0.25f64 / 2.0).sqrt()).abs() < 1e-16);
        assert!((w.tau_c_share().unwrap() - (2.0f64 / 4.0).sqrt()).abs() < 1e-16);
        let mut still = Window::default();
        still.push(0.1, 0.0, 0.0);
        assert_eq!(still.tau_c_share(), None, "τ = 0 throughout: no share");
    }
}
