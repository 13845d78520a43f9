//! Gain schedules: a gain that depends on the size of the error.

use super::LawError;

/// An adaptive gain `λ(x)` of the error size `x` (ViSP's `vpAdaptiveGain`, generalised).
///
/// `λ(x) = λ∞ + (λ₀ − λ∞)·exp(−λ'₀·x / |λ₀ − λ∞|)`, so `λ(0) = λ₀`,
/// `λ(x → ∞) = λ∞` and `|dλ/dx|(0) = λ'₀`. With `λ₀ > λ∞` this is exactly
/// ViSP's formula (a high gain near the goal speeds up the end of the
/// convergence); with `λ₀ < λ∞` the gain drops near the goal, which lowers
/// the noise floor (the stationary pose jitter under white image noise scales
/// with `√λ`). `λ₀ = λ∞` is a constant gain.
///
/// Units: gains in 1/s; `x` is the RMS point error of the law (normalized
/// image units; for the Fourier law `‖e_F‖/N`, equal to it by Parseval with
/// all frequencies), so `λ'₀` is in 1/s per normalized unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveGain {
    at_zero: f64,
    at_infinity: f64,
    slope_at_zero: f64,
}

impl AdaptiveGain {
    /// A schedule with `λ(0) = at_zero`, `λ(∞) = at_infinity`, `|λ'(0)| = slope_at_zero`.
    ///
    /// Every parameter must be a positive finite number.
    pub fn new(at_zero: f64, at_infinity: f64, slope_at_zero: f64) -> Result<Self, LawError> {
        super::check_gain("at_zero", at_zero)?;
        super::check_gain("at_infinity", at_infinity)?;
        if !(slope_at_zero.is_finite() && slope_at_zero > 0.0) {
            return Err(LawError::BadGain {
                name: "slope_at_zero",
                value: slope_at_zero,
            });
        }
        Ok(Self {
            at_zero,
            at_infinity,
            slope_at_zero,
        })
    }

    /// `λ₀`, the gain at zero error (1/s).
    pub fn at_zero(&self) -> f64 {
        self.at_zero
    }

    /// `λ∞`, the gain for a large error (1/s).
    pub fn at_infinity(&self) -> f64 {
        self.at_infinity
    }

    /// `λ'₀ = |dλ/dx|` at `x = 0`.
    pub fn slope_at_zero(&self) -> f64 {
        self.slope_at_zero
    }

    /// `λ(x)` for an error size `x`, which must be a finite non-negative number
    /// (the checked [`AdaptiveGain::value`], for callers outside a law).
    pub fn checked_value(&self, x: f64) -> Result<f64, LawError> {
        if x.is_finite() && x >= 0.0 {
            Ok(self.value(x))
        } else {
            Err(LawError::BadErrorSize { value: x })
        }
    }

    /// `λ(x)` for an error size `x ≥ 0` (a non-finite or negative `x` gives `λ∞`
    /// for `+∞`/NaN and `λ₀` below zero: the value is always within `[min, max]`
    /// of the two gains).
    pub fn value(&self, x: f64) -> f64 {
        let span = self.at_zero - self.at_infinity;
        if span == 0.0 {
            return self.at_zero;
        }
        if x.is_nan() || x == f64::INFINITY {
            return self.at_infinity;
        }
        let x = x.max(0.0);
        self.at_infinity + span * (-self.slope_at_zero * x / span.abs()).exp()
    }
}

/// The gain of a law: a constant λ or an adaptive schedule (which then replaces
/// it), and the λ of the last velocity call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Gain {
    constant: f64,
    adaptive: Option<AdaptiveGain>,
    applied: f64,
}

impl Gain {
    /// A constant gain `λ` (positive, finite), no schedule.
    pub(crate) fn new(constant: f64) -> Result<Self, LawError> {
        super::check_gain("gain", constant)?;
        Ok(Self {
            constant,
            adaptive: None,
            applied: constant,
        })
    }

    pub(crate) fn constant(&self) -> f64 {
        self.constant
    }

    pub(crate) fn set_constant(&mut self, gain: f64) -> Result<(), LawError> {
        self.constant = super::check_gain("gain", gain)?;
        Ok(())
    }

    pub(crate) fn adaptive(&self) -> Option<AdaptiveGain> {
        self.adaptive
    }

    pub(crate) fn set_adaptive(&mut self, schedule: Option<AdaptiveGain>) {
        self.adaptive = schedule;
    }

    pub(crate) fn applied(&self) -> f64 {
        self.applied
    }

    /// Restores the applied gain of an earlier call.
    pub(crate) fn restore_applied(&mut self, applied: f64) {
        self.applied = applied;
    }

    /// `λ` for a call: the schedule's value at the RMS point error `rms()` (evaluated
    /// only with a schedule: it is an O(N) norm on the control path), or the
    /// constant; remembered as the applied gain.
    pub(crate) fn for_error(&mut self, rms: impl FnOnce() -> f64) -> f64 {
        self.applied = match self.adaptive {
            Some(schedule) => schedule.value(rms()),
            None => self.constant,
        };
        self.applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn end_values_and_slope() -> Result<(), LawError> {
        let g = AdaptiveGain::new(0.1, 0.5, 20.0)?;
        assert!((g.value(0.0) - 0.1).abs() < 1e-15);
        assert!((g.value(1e3) - 0.5).abs() < 1e-15);
        let h = 1e-7;
        let slope = (g.value(h) - g.value(0.0)) / h;
        assert!((slope - 20.0).abs() < 1e-4, "{slope}");
        // ViSP's form for λ₀ > λ∞: (λ₀ − λ∞)·exp(−λ'₀·x/(λ₀ − λ∞)) + λ∞.
        let v = AdaptiveGain::new(4.0, 0.4, 30.0)?;
        for x in [0.0, 0.01, 0.1, 1.0] {
            let visp = (4.0 - 0.4) * (-30.0 * x / (4.0 - 0.4_f64)).exp() + 0.4;
            assert!((v.value(x) - visp).abs() < 1e-14);
        }
        assert_eq!(v.value(f64::NAN), 0.4);
        assert!(matches!(
            v.checked_value(f64::NAN),
            Err(LawError::BadErrorSize { .. })
        ));
        assert!(v.checked_value(-1.0).is_err() && v.checked_value(f64::INFINITY).is_err());
        assert_eq!(v.checked_value(0.0).ok(), Some(v.value(0.0)));
        Ok(())
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(AdaptiveGain::new(0.0, 0.5, 1.0).is_err());
        assert!(AdaptiveGain::new(0.1, f64::NAN, 1.0).is_err());
        assert!(AdaptiveGain::new(0.1, 0.5, -1.0).is_err());
    }

    proptest! {
        #[test]
        fn monotone_and_bounded(l0 in 0.01f64..5.0, li in 0.01f64..5.0, s in 0.01f64..100.0,
                                a in 0.0f64..10.0, b in 0.0f64..10.0) {
            let g = AdaptiveGain::new(l0, li, s).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let (lo, hi) = (l0.min(li), l0.max(li));
            let (va, vb) = (g.value(a), g.value(b));
            prop_assert!(va >= lo - 1e-12 && va <= hi + 1e-12);
            // moves monotonically from λ₀ toward λ∞
            if a <= b {
                prop_assert!((vb - li).abs() <= (va - li).abs() + 1e-12);
            }
        }
    }
}
