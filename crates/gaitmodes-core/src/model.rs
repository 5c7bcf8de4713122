//! The body-coupled oscillator model of Tero et al.
//!
//! ```text
//! N_i       = -g + Σ_X n_iX μ_X
//! dθ_i/dt   = ω(t) + N_i cos θ_i + ξ_i(t)
//! d²μ_X/dt² = -γ_X dμ_X/dt - k_X μ_X + Σ_i n_iX sin θ_i        X ∈ {P, T, B}
//! ```
//!
//! Legs are ordered LF, RF, LH, RH and modes P (roll), T (twist), B (pitch).
//! The state vector is `[θ_LF, θ_RF, θ_LH, θ_RH, μ_P, μ_T, μ_B, μ̇_P, μ̇_T, μ̇_B]`.

use std::fmt;

pub mod drift;

/// Number of legs.
pub const LEGS: usize = 4;
/// Number of body modes.
pub const MODES: usize = 3;
/// Length of the state vector.
pub const DIM: usize = LEGS + 2 * MODES;

/// Leg names in state order.
pub const LEG_NAMES: [&str; LEGS] = ["LF", "RF", "LH", "RH"];
/// Mode names in state order.
pub const MODE_NAMES: [&str; MODES] = ["P", "T", "B"];

/// The paper's coupling signs `n_iX` (rows LF, RF, LH, RH; columns P, T, B).
pub const PAPER_COUPLING: [[f64; MODES]; LEGS] = [
    [-1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, 1.0],
    [1.0, -1.0, 1.0],
];

/// Parameters of one trajectory (everything but ω(t)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Body weight term `g` in `N_i = -g + …`.
    pub g: f64,
    /// Damping `γ_X` of the modes P, T, B.
    pub gamma: [f64; MODES],
    /// Stiffness `k_X` of the modes P, T, B.
    pub k: [f64; MODES],
    /// Noise intensity `σ`: each step adds `σ √dt · N(0, 1)` to every phase.
    pub sigma: f64,
    /// Coupling matrix `n_iX`.
    pub n: [[f64; MODES]; LEGS],
}

impl Params {
    /// The paper's horse (Fig. 1c–e): `γ_P = 2.0, γ_T = 1.8`.
    pub fn horse() -> Self {
        Self {
            g: 0.5,
            gamma: [2.0, 1.8, 4.0],
            k: [3.9, 4.0, 16.0],
            sigma: 0.0,
            n: PAPER_COUPLING,
        }
    }

    /// The paper's camel (Fig. 1f–h): `γ_P = 1.8, γ_T = 2.0`.
    pub fn camel() -> Self {
        Self {
            gamma: [1.8, 2.0, 4.0],
            ..Self::horse()
        }
    }

    /// Check ranges: every value finite, `γ_X ≥ 0`, `k_X > 0`, `σ ≥ 0`.
    pub fn validate(&self) -> Result<(), ModelError> {
        let finite = |name: String, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ModelError::Param {
                    name,
                    value: v,
                    allowed: "a finite number".into(),
                })
            }
        };
        finite("g".into(), self.g)?;
        finite("sigma".into(), self.sigma)?;
        for x in 0..MODES {
            let m = MODE_NAMES[x];
            finite(format!("gamma_{m}"), self.gamma[x])?;
            finite(format!("k_{m}"), self.k[x])?;
            if self.gamma[x] < 0.0 {
                return Err(ModelError::Param {
                    name: format!("gamma_{m}"),
                    value: self.gamma[x],
                    allowed: ">= 0".into(),
                });
            }
            if self.k[x] <= 0.0 {
                return Err(ModelError::Param {
                    name: format!("k_{m}"),
                    value: self.k[x],
                    allowed: "> 0 (the body mode needs a restoring force)".into(),
                });
            }
            for i in 0..LEGS {
                finite(format!("n[{},{}]", LEG_NAMES[i], m), self.n[i][x])?;
            }
        }
        if self.sigma < 0.0 {
            return Err(ModelError::Param {
                name: "sigma".into(),
                value: self.sigma,
                allowed: ">= 0".into(),
            });
        }
        Ok(())
    }

    /// The drift `f(y)` of the model at frequency `omega`, written into `dy`:
    /// the kernel's own right-hand side ([`drift`]), on one trajectory.
    #[inline(always)]
    pub fn drift(&self, omega: f64, y: &[f64; DIM], dy: &mut [f64; DIM]) {
        *dy = drift::drift_one(self, omega, y);
    }
}

impl Default for Params {
    fn default() -> Self {
        Self::horse()
    }
}

/// Errors of input validation and integration.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// A parameter outside its allowed range.
    Param {
        /// The parameter's name as users write it.
        name: String,
        /// The value given.
        value: f64,
        /// The allowed range in words.
        allowed: String,
    },
    /// Inputs of inconsistent shape.
    Shape(String),
    /// The run was stopped by [`crate::engine::interrupt`] (Ctrl-C); its
    /// partial results were discarded.
    Interrupted,
    /// A numerical failure: a state that went non-finite.
    NonFinite(String),
}

/// A number as a person reads it: `0.01`, `1.5`, but `1e300` and `1e-12`,
/// never three hundred digits.
struct Short(f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Param {
                name,
                value,
                allowed,
            } => write!(f, "{name} = {}: allowed {allowed}", Short(*value)),
            ModelError::Shape(s) => write!(f, "{s}"),
            ModelError::Interrupted => write!(f, "interrupted"),
            ModelError::NonFinite(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for ModelError {}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(p: Params) -> String {
        p.validate().unwrap_err().to_string()
    }

    #[test]
    fn validation_names_the_parameter_and_its_range() {
        assert!(Params::horse().validate().is_ok());
        // No damping is allowed (it is the step check's business); no
        // stiffness is not.
        let undamped = Params {
            gamma: [0.0, 1.8, 4.0],
            ..Params::horse()
        };
        assert!(undamped.validate().is_ok());
        let h = Params::horse();
        assert_eq!(
            error(Params { g: f64::NAN, ..h }),
            "g = NaN: allowed a finite number"
        );
        assert_eq!(
            error(Params { sigma: -0.5, ..h }),
            "sigma = -0.5: allowed >= 0"
        );
        assert_eq!(
            error(Params {
                sigma: f64::INFINITY,
                ..h
            }),
            "sigma = inf: allowed a finite number"
        );
        assert_eq!(
            error(Params {
                gamma: [2.0, -0.1, 4.0],
                ..h
            }),
            "gamma_T = -0.1: allowed >= 0"
        );
        assert_eq!(
            error(Params {
                k: [3.9, 4.0, 0.0],
                ..h
            }),
            "k_B = 0: allowed > 0 (the body mode needs a restoring force)"
        );
        assert_eq!(
            error(Params {
                k: [f64::NEG_INFINITY, 4.0, 16.0],
                ..h
            }),
            "k_P = -inf: allowed a finite number"
        );
        let mut n = PAPER_COUPLING;
        n[2][1] = f64::NAN;
        assert_eq!(
            error(Params { n, ..h }),
            "n[LH,T] = NaN: allowed a finite number"
        );
        assert_eq!(
            ModelError::Shape("bad shape".into()).to_string(),
            "bad shape"
        );
    }
}
