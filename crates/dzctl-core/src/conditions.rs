//! The theorems' sufficient conditions, reported (never enforced).
//!
//! Theorem 2 needs `k_c1 k_c2 ≥ 1/(4β2)` for some `β2 ∈ (0, 1)` (eq. 96), hence `k_c1 k_c2 > 1/4`;
//! `k_f ≥ μ_f + ε` with an unknown `μ_f > 0` (eq. 90), hence at least `k_f > ε`; and `−f_1a` of
//! known sign and away from zero, since the law divides by it (eq. 67). Its proof covers moments
//! without input saturation only. A controller whose parameters miss a condition still runs: the
//! guarantee just does not apply, and the report says so with the numbers.

/// Whether a condition holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The condition holds.
    Holds,
    /// The condition fails.
    Fails,
    /// Not enough information (e.g. the range of `f_1a` is unknown).
    Unknown,
}

/// One sufficient condition, evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    /// Short identifier, e.g. `"kc1_kc2"`.
    pub id: &'static str,
    /// The condition as written, with its equation.
    pub statement: &'static str,
    /// The value that was checked.
    pub value: f64,
    /// The bound it is compared with.
    pub bound: f64,
    /// The outcome.
    pub verdict: Verdict,
}

/// All conditions of Theorems 1 and 2 that depend on user choices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConditionReport {
    /// `k_c1 k_c2 ≥ 1/(4β2)` (eq. 96).
    pub kc_product: Condition,
    /// `k_f > ε` (necessary for `k_f ≥ μ_f + ε`, eq. 90).
    pub kf_above_eps: Condition,
    /// `min(−f_1a) ≥ f1a_floor > 0` over the supplied range of `f_1a` (eq. 67 divides by it).
    pub f1a_sign: Condition,
}

impl ConditionReport {
    /// The conditions in a fixed order.
    #[must_use]
    pub fn all(&self) -> [Condition; 3] {
        [self.kc_product, self.kf_above_eps, self.f1a_sign]
    }

    /// True when every condition holds.
    #[must_use]
    pub fn all_hold(&self) -> bool {
        self.all().iter().all(|c| c.verdict == Verdict::Holds)
    }
}

/// Evaluates the conditions for `p`.
///
/// `beta2` is the proof's β2 ∈ (0, 1); `None` uses the weakest requirement, the limit β2 → 1,
/// i.e. `k_c1 k_c2 > 1/4`. `neg_f1a_range` is `(min, max)` of `−f_1a` over the operating range
/// (a simulator can take it along a trajectory); `None` leaves that condition unknown.
#[must_use]
pub fn condition_report(
    p: &crate::Params,
    beta2: Option<f64>,
    neg_f1a_range: Option<(f64, f64)>,
) -> ConditionReport {
    let prod = p.k_c1 * p.k_c2;
    let kc_product = match beta2 {
        Some(b2) if b2 > 0.0 && b2 < 1.0 => Condition {
            id: "kc1_kc2",
            statement: "k_c1*k_c2 >= 1/(4*beta2) (eq. 96)",
            value: prod,
            bound: 1.0 / (4.0 * b2),
            verdict: if prod >= 1.0 / (4.0 * b2) {
                Verdict::Holds
            } else {
                Verdict::Fails
            },
        },
        _ => Condition {
            id: "kc1_kc2",
            statement: "k_c1*k_c2 > 1/4 (eq. 96 with beta2 < 1)",
            value: prod,
            bound: 0.25,
            verdict: if prod > 0.25 {
                Verdict::Holds
            } else {
                Verdict::Fails
            },
        },
    };
    let kf_above_eps = Condition {
        id: "kf_gt_eps",
        statement: "k_f > eps (necessary for k_f >= mu_f + eps, eq. 90)",
        value: p.k_f,
        bound: p.eps,
        verdict: if p.k_f > p.eps {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    };
    let f1a_sign = match neg_f1a_range {
        Some((lo, _hi)) if lo.is_finite() => Condition {
            id: "neg_f1a_positive",
            statement: "-f_1a >= f1a_floor > 0 over the operating range (eq. 67 divides by -f_1a)",
            value: lo,
            bound: p.f1a_floor,
            verdict: if lo >= p.f1a_floor {
                Verdict::Holds
            } else {
                Verdict::Fails
            },
        },
        _ => Condition {
            id: "neg_f1a_positive",
            statement: "-f_1a >= f1a_floor > 0 over the operating range (eq. 67 divides by -f_1a)",
            value: f64::NAN,
            bound: p.f1a_floor,
            verdict: Verdict::Unknown,
        },
    };
    ConditionReport {
        kc_product,
        kf_above_eps,
        f1a_sign,
    }
}
