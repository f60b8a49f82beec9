//! Appendix A: the base concentration that gives a target pH in presence of acid and buffer.
//!
//! The charge balance printed in Appendix A contains no base concentration, so it cannot be
//! solved for the base, and its carbonate term lacks the factor 2 of the CO₃²⁻ charge. We use the
//! physically correct balance (strong base MOH fully dissociated, a weak monoprotic acid HA, a
//! carbonate buffer added as the salt MHCO₃):
//!
//! ```text
//! [H⁺] + C_b + M_u  =  K_w/[H⁺] + A_tot K_a/(K_a + [H⁺])
//!                      + B_u (K_b1 [H⁺] + 2 K_b1 K_b2)/([H⁺]² + K_b1 [H⁺] + K_b1 K_b2)
//! ```
//!
//! cations on the left (H⁺, the base's M⁺ and the buffer salt's M⁺ at concentration `M_u`),
//! anions on the right (OH⁻, A⁻, HCO₃⁻, 2·CO₃²⁻). For a target pH it is linear in `C_b`:
//! [`PhModel::base_for_ph`] returns it in closed form.

use serde::{Deserialize, Serialize};

/// Chemistry of the case-2 reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhModel {
    /// Target pH.
    pub ph_target: f64,
    /// Water ion product K_w (mol²/L²).
    pub k_w: f64,
    /// Acid dissociation constant K_a (mol/L).
    pub k_a: f64,
    /// First carbonate dissociation constant K_b1 (mol/L).
    pub k_b1: f64,
    /// Second carbonate dissociation constant K_b2 (mol/L).
    pub k_b2: f64,
    /// Total buffer (carbonate) concentration B_u (mol/L).
    pub b_u: f64,
    /// Cation concentration from the buffer salt M_u (mol/L); `B_u` for MHCO₃.
    pub m_u: f64,
}

impl PhModel {
    /// The base concentration C_b that gives `ph_target` with total acid `a_tot`.
    #[must_use]
    pub fn base_for_ph(&self, a_tot: f64) -> f64 {
        let (slope, offset) = self.base_line();
        slope * a_tot + offset
    }

    /// At the target pH the balance is affine in A_tot: `C_b = slope·A_tot + offset` with
    /// `slope = K_a/(K_a + H)` and `offset = K_w/H + carbonate charge − H − M_u`,
    /// `H = 10^(−pH)`. Computed once, it makes the command cheap to evaluate.
    #[must_use]
    pub fn base_line(&self) -> (f64, f64) {
        let h = 10f64.powf(-self.ph_target);
        let slope = self.k_a / (self.k_a + h);
        let offset = self.charge_excess(h, 0.0) - h - self.m_u;
        (slope, offset)
    }

    /// Anion charge: `K_w/H + A_tot K_a/(K_a+H) + carbonate_charge(H)`.
    fn charge_excess(&self, h: f64, a_tot: f64) -> f64 {
        self.k_w / h + a_tot * self.k_a / (self.k_a + h) + self.carbonate_charge(h)
    }

    /// Charge carried by the buffer's anions, `[HCO₃⁻] + 2[CO₃²⁻]`
    /// `= B_u (K_b1 H + 2 K_b1 K_b2)/(H² + K_b1 H + K_b1 K_b2)`.
    fn carbonate_charge(&self, h: f64) -> f64 {
        self.b_u * (self.k_b1 * h + 2.0 * self.k_b1 * self.k_b2)
            / (h * h + self.k_b1 * h + self.k_b1 * self.k_b2)
    }

    /// The pH reached with base `c_b` and acid `a_tot`: the root of the charge balance in
    /// `[H⁺]`, found by bisection on `log10 [H⁺]` (the balance is monotone in `[H⁺]`).
    #[must_use]
    pub fn ph_for_base(&self, c_b: f64, a_tot: f64) -> f64 {
        // residual(h) = h + c_b + m_u − anions(h): increasing in h.
        let res = |ph: f64| {
            let h = 10f64.powf(-ph);
            h + c_b + self.m_u - self.charge_excess(h, a_tot)
        };
        let (mut lo, mut hi) = (0.0_f64, 14.0_f64); // res(lo=pH 0) > 0, res(hi) < 0
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if res(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Checks that every constant is finite and positive (`m_u` may be zero) and the pH in (0, 14).
    ///
    /// # Errors
    /// `(field, message)` for the first offending constant.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (f, v) in [
            ("k_w", self.k_w),
            ("k_a", self.k_a),
            ("k_b1", self.k_b1),
            ("k_b2", self.k_b2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((f, format!("{f} = {v} must be a finite number > 0")));
            }
        }
        for (f, v) in [("b_u", self.b_u), ("m_u", self.m_u)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((f, format!("{f} = {v} must be a finite number >= 0")));
            }
        }
        if !(self.ph_target.is_finite() && self.ph_target > 0.0 && self.ph_target < 14.0) {
            return Err((
                "ph_target",
                format!("ph_target = {} must lie in (0, 14)", self.ph_target),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> PhModel {
        PhModel {
            ph_target: 6.1,
            k_w: 1e-14,
            k_a: 1.75e-5,
            k_b1: 4.47e-7,
            k_b2: 5.62e-11,
            b_u: 1e-3,
            m_u: 1e-3,
        }
    }

    #[test]
    fn base_for_ph_solves_the_charge_balance() {
        let m = model();
        for a in [0.002, 0.005, 0.012] {
            let cb = m.base_for_ph(a);
            let ph = m.ph_for_base(cb, a);
            assert!((ph - 6.1).abs() < 1e-9, "a={a}: pH {ph}");
        }
    }

    #[test]
    fn more_acid_needs_more_base() {
        let m = model();
        let lo = m.base_for_ph(0.002);
        let hi = m.base_for_ph(0.012);
        // d C_b / d A_tot = K_a/(K_a + H) < 1
        let slope = (hi - lo) / 0.01;
        let h = 10f64.powf(-6.1);
        assert!((slope - m.k_a / (m.k_a + h)).abs() < 1e-12);
        assert!(lo > 0.0 && hi < 0.012);
    }

    #[test]
    fn carbonate_carries_two_charges() {
        let m = model();
        // At high pH all carbonate is CO3^2-: the buffer term tends to 2 B_u (relative error
        // H/K_b2); between the two pK values it is HCO3^-: B_u.
        let high = m.carbonate_charge(1e-16);
        assert!((high - 2.0 * m.b_u).abs() < 1e-5 * m.b_u, "{high}");
        let mid = m.carbonate_charge((m.k_b1 * m.k_b2).sqrt());
        assert!((mid - m.b_u).abs() < 1e-3 * m.b_u, "{mid}");
        // at low pH the buffer is H2CO3 and carries no charge
        assert!(m.carbonate_charge(1e-2) < 1e-4 * m.b_u);
    }
}
