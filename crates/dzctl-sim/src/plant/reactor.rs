//! The stirred batch reactor of Section 5, eqs. (98)–(101).

use super::check::{err, finite, nonneg, positive, signal};
use super::{zero_signal, Plant, PlantError, Units, MAX_PLANT_STATES};
use crate::signal::Signal;
use dzctl_core::KnownTerms;
use serde::{Deserialize, Serialize};

/// How the reactor's volume is modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumeModel {
    /// dv/dt = Q_bf (eq. 98b).
    Integrated,
    /// v = v(t0): the paper's approximation "v ≈ v|t0 if Q_bf is small".
    Constant,
}

/// The volume `v_m` the controller is told (eq. 100).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KnownVolume {
    /// A constant (L); the paper's `v_m = v ≈ v(t0)`.
    Value(f64),
    /// The plant's own volume v(t) (`v_m = v`, eq. 100): the integrated state with
    /// `volume = "integrated"`, `v0` with `volume = "constant"`. Written `v_m = "plant"`.
    Plant,
}

impl Serialize for KnownVolume {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            KnownVolume::Value(v) => s.serialize_f64(*v),
            KnownVolume::Plant => s.serialize_str("plant"),
        }
    }
}

impl<'de> Deserialize<'de> for KnownVolume {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = KnownVolume;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a volume (a number) or \"plant\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<KnownVolume, E> {
                Ok(KnownVolume::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<KnownVolume, E> {
                Ok(KnownVolume::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<KnownVolume, E> {
                Ok(KnownVolume::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<KnownVolume, E> {
                if v == "plant" {
                    Ok(KnownVolume::Plant)
                } else {
                    Err(E::custom(format!(
                        "v_m = \"{v}\": expected a volume (a number) or \"plant\""
                    )))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `[plant]` with `kind = "reactor"`: the batch reactor of eqs. (98)–(101) as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReactorSpec {
    /// τ_v (min), the valve time constant of eq. (98c).
    pub tau_v: f64,
    /// C̄_bi (mol/L), the mean influent base concentration.
    pub c_bi_mean: f64,
    /// A_cbi (relative), amplitude of the influent oscillation; |A_cbi| < 1.
    pub a_cbi: f64,
    /// τ_cbi (min), period of the influent oscillation.
    pub tau_cbi: f64,
    /// Initial volume v(t0) (L).
    pub v0: f64,
    /// `integrated` (dv/dt = Q_bf, eq. 98b) or `constant`.
    #[serde(default = "default_volume")]
    pub volume: VolumeModel,
    /// C_im, the known C_bi of eq. (100) (defaults to `c_bi_mean`).
    pub c_im: Option<f64>,
    /// v_m, the known volume of eq. (100): a number, or `"plant"` for the plant's volume v(t)
    /// (defaults to `v0`).
    pub v_m: Option<KnownVolume>,
    /// C_b(t0) = x1(t0) (mol/L).
    pub c_b0: f64,
    /// Q_bf(t0) = x2(t0) (L/min).
    pub q_bf0: f64,
    /// δ_1a(t), added to eq. (98a).
    #[serde(default = "zero_signal")]
    pub delta_1a: Signal,
    /// δ_2b(t), added to eq. (98c).
    #[serde(default = "zero_signal")]
    pub delta_2b: Signal,
}

fn default_volume() -> VolumeModel {
    VolumeModel::Integrated
}

impl ReactorSpec {
    /// Validates the fields and builds the reactor.
    ///
    /// # Errors
    /// A [`PlantError`] naming the field: τ_v, C̄_bi, τ_cbi, v0, C_im or a constant v_m not
    /// finite and positive, |A_cbi| ≥ 1 (C_bi would not stay positive), C_b(t0) negative,
    /// Q_bf(t0) not finite, or a bad δ signal.
    pub fn build(&self) -> Result<BatchReactor, PlantError> {
        positive("tau_v", self.tau_v)?;
        positive("c_bi_mean", self.c_bi_mean)?;
        finite("a_cbi", self.a_cbi)?;
        if self.a_cbi.abs() >= 1.0 {
            return Err(err(
                "a_cbi",
                format!(
                    "a_cbi = {} must satisfy |a_cbi| < 1 (C_bi stays positive)",
                    self.a_cbi
                ),
            ));
        }
        positive("tau_cbi", self.tau_cbi)?;
        positive("v0", self.v0)?;
        let c_im = self.c_im.unwrap_or(self.c_bi_mean);
        positive("c_im", c_im)?;
        let v_m = self.v_m.unwrap_or(KnownVolume::Value(self.v0));
        if let KnownVolume::Value(v) = v_m {
            positive("v_m", v)?;
        }
        nonneg("c_b0", self.c_b0)?;
        finite("q_bf0", self.q_bf0)?;
        signal("delta_1a", &self.delta_1a)?;
        signal("delta_2b", &self.delta_2b)?;
        Ok(BatchReactor {
            tau_v: self.tau_v,
            c_bi_mean: self.c_bi_mean,
            a_cbi: self.a_cbi,
            tau_cbi: self.tau_cbi,
            c_im,
            v_m,
            volume: self.volume,
            c_b0: self.c_b0,
            q_bf0: self.q_bf0,
            v0: self.v0,
            delta_1a: self.delta_1a.clone(),
            delta_2b: self.delta_2b.clone(),
        })
    }
}

/// Base-concentration dynamics with valve lag:
///
/// ```text
/// dC_b/dt  = (C_bi − C_b) Q_bf / v + δ_1a          (98a)
/// dv/dt    = Q_bf                                   (98b)
/// dQ_bf/dt = (Q_b − Q_bf)/τ_v + δ_2b                (98c)
/// C_bi(t)  = C̄_bi (1 + A_cbi sin(2π t/τ_cbi))
/// ```
///
/// mapped to Model (1) by eq. (99): `x1 = C_b`, `x2 = Q_bf`, `u = Q_b`, `b = 1/τ_v`,
/// `f_1ao = −(C_bi − C_b)/v`, `f_2o = −x2/τ_v`, `f_1b = f_2c = 0`; the known term is
/// `f_1a = −(C_im − x1)/v_m` (eq. 100). States: `[C_b, Q_bf, v]`.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchReactor {
    /// Valve time constant τ_v (min).
    pub tau_v: f64,
    /// Mean influent base concentration C̄_bi (mol/L).
    pub c_bi_mean: f64,
    /// Relative amplitude A_cbi of the influent oscillation.
    pub a_cbi: f64,
    /// Period τ_cbi of the influent oscillation (min).
    pub tau_cbi: f64,
    /// Known influent concentration C_im used in f_1a (mol/L).
    pub c_im: f64,
    /// Known volume v_m used in f_1a (L); the paper takes `v_m = v ≈ v(t0)`.
    pub v_m: KnownVolume,
    /// Volume model.
    pub volume: VolumeModel,
    /// Initial C_b (mol/L).
    pub c_b0: f64,
    /// Initial valve flow Q_bf (L/min).
    pub q_bf0: f64,
    /// Initial volume (L).
    pub v0: f64,
    /// Modelling error δ_1a(t) added to eq. (98a) (mol/(L·min)).
    pub delta_1a: Signal,
    /// Modelling error δ_2b(t) added to eq. (98c) (L/min²).
    pub delta_2b: Signal,
}

impl BatchReactor {
    /// Influent concentration C_bi(t).
    #[must_use]
    pub fn c_bi(&self, t: f64) -> f64 {
        self.c_bi_mean * (1.0 + self.a_cbi * (2.0 * std::f64::consts::PI * t / self.tau_cbi).sin())
    }

    fn volume(&self, x: &[f64]) -> f64 {
        match self.volume {
            VolumeModel::Integrated => x[2],
            VolumeModel::Constant => self.v0,
        }
    }
}

impl Plant for BatchReactor {
    fn dim(&self) -> usize {
        3
    }

    fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
        let mut x = [0.0; MAX_PLANT_STATES];
        x[..3].copy_from_slice(&[self.c_b0, self.q_bf0, self.v0]);
        x
    }

    fn derivative(&self, t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        let v = self.volume(x);
        dx[0] = (self.c_bi(t) - x[0]) * x[1] / v + self.delta_1a.eval(t);
        dx[1] = (u - x[1]) / self.tau_v + self.delta_2b.eval(t);
        dx[2] = match self.volume {
            VolumeModel::Integrated => x[1],
            VolumeModel::Constant => 0.0,
        };
    }

    /// Eq. (100): `f_1a = −(C_im − x1)/v_m`, with `v_m` a constant or the plant's volume
    /// (`x[2]` when integrated, `v0` when constant).
    fn known(&self, _t: f64, x: &[f64]) -> KnownTerms {
        let v_m = match self.v_m {
            KnownVolume::Value(v) => v,
            KnownVolume::Plant => self.volume(x),
        };
        KnownTerms {
            f_1a: -(self.c_im - x[0]) / v_m,
            f_1b: 0.0,
            f_2c: 0.0,
        }
    }

    fn extra_names(&self) -> &'static [&'static str] {
        &["v", "c_bi"]
    }

    fn extra_values(&self, t: f64, x: &[f64], out: &mut [f64]) {
        out[0] = self.volume(x);
        out[1] = self.c_bi(t);
    }

    fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        let mut b = self.delta_1a.breakpoints(horizon);
        b.extend(self.delta_2b.breakpoints(horizon));
        b
    }

    fn has_jumps(&self) -> bool {
        self.delta_1a.jumps() || self.delta_2b.jumps()
    }

    fn output_nondecreasing(&self, u_min: f64) -> bool {
        // dC_b/dt = (C_bi − C_b) Q_bf/v ≥ 0 while C_bi > C_b and Q_bf ≥ 0; Q_bf stays ≥ 0 when
        // it starts so and u ≥ 0, with no modelling errors.
        matches!(self.delta_1a, Signal::Zero)
            && matches!(self.delta_2b, Signal::Zero)
            && u_min >= 0.0
            && self.q_bf0 >= 0.0
            && self.c_bi_mean * (1.0 - self.a_cbi.abs()) > 0.0
    }

    fn units(&self) -> Units {
        Units {
            x1: "C_b (mol/L)",
            x2: "Q_bf (L/min)",
            u: "Q_b (L/min)",
            time: "t (min)",
        }
    }
}
