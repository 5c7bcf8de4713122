//! A gait controller: the model advanced one step at a time, its body
//! feedback optionally taken from a measured body, and its leg phases mapped
//! to joint targets.
//!
//! Each step runs the engine's own kernel on one trajectory
//! ([`run_one`](crate::engine::run_one)) from the carried state, so that a
//! stepper at a constant ω gives the bits of one `run_batch` of the same
//! length, for every method.

use std::f64::consts::{PI, TAU};

use ndarray::Array3;

use crate::engine::{run_one, Carry, Origin, RunConfig, Simd, Stats};
use crate::integrate::{check_step, Method};
use crate::model::{ModelError, Params, DIM, LEGS, MODES};
use crate::schedule::Schedule;

/// Events of one kind a leg can have in one step and still be reported (a
/// step moves a phase by far less than a half-cycle).
const RING: usize = 4;

/// The measured body, in model units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Body {
    /// The three mode deflections μ_P, μ_T, μ_B (roll, twist, pitch).
    Modes([f64; MODES]),
    /// The height offset at each shoulder and hip (LF, RF, LH, RH): the
    /// feedback is `N_i = −g + h_i`.
    Heights([f64; LEGS]),
}

/// What one step gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOut {
    /// Time at the end of the step.
    pub t: f64,
    /// ω at the end of the step.
    pub omega: f64,
    /// Phases wrapped to [0, 2π).
    pub phase: [f64; LEGS],
    /// Unwrapped phases.
    pub phase_unwrapped: [f64; LEGS],
    /// Stance (sin θ ≤ 0) at the end of the step.
    pub stance: [bool; LEGS],
    /// Time of a touchdown within the step, per leg (NaN: none).
    pub touchdown: [f64; LEGS],
    /// Time of a lift-off within the step, per leg (NaN: none).
    pub liftoff: [f64; LEGS],
    /// The body modes μ_X at the end of the step (held: the measured ones).
    pub mu: [f64; MODES],
    /// Their rates dμ_X/dt.
    pub dmu: [f64; MODES],
    /// The state went non-finite.
    pub failed: bool,
}

/// The model advanced step by step.
#[derive(Clone, Debug)]
pub struct Stepper {
    params: Params,
    method: Method,
    seed: u64,
    id: u32,
    simd: Simd,
    carry: Carry,
    step: u64,
    origin: Origin,
    dt: f64,
    omega: f64,
    /// `[n | 1]⁻¹`, to turn heights into modes and a weight change; `None`
    /// when the coupling's columns and the heave do not span the legs.
    heights_inv: Option<[[f64; LEGS]; LEGS]>,
    td: Array3<f64>,
    lo: Array3<f64>,
}

/// The largest ω·dt a step may take: a stride (2π/ω) of at least 4π ≈ 12.6
/// steps (the batch runs' bound too, checked by their caller).
pub const MAX_OMEGA_DT: f64 = 0.5;

/// The largest body deflection or height a step may be given (model units;
/// the model's own are about 1): beyond it the feedback is no measurement.
pub const MAX_BODY: f64 = 1e3;

/// ω of a step of `dt`: at least 0 and at most [`MAX_OMEGA_DT`]` / dt`.
fn step_omega(w: f64, dt: f64) -> Result<f64, ModelError> {
    if w.is_finite() && w >= 0.0 && w * dt <= MAX_OMEGA_DT {
        return Ok(w);
    }
    Err(ModelError::Param {
        name: "omega".into(),
        value: w,
        allowed: format!(
            "0 <= omega <= {:.6} at dt = {dt} (omega*dt <= {MAX_OMEGA_DT}); lower dt for a \
             faster omega",
            MAX_OMEGA_DT / dt
        ),
    })
}

/// A body value: finite and within [`MAX_BODY`].
fn body_value(name: &str, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() && v.abs() <= MAX_BODY {
        return Ok(v);
    }
    Err(ModelError::Param {
        name: name.into(),
        value: v,
        allowed: format!("a finite number, |value| <= {MAX_BODY:e} (model units)"),
    })
}

fn finite(name: &str, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ModelError::Param {
            name: name.into(),
            value: v,
            allowed: "a finite number".into(),
        })
    }
}

/// The inverse of a 4×4 matrix by Gauss–Jordan with partial pivoting
/// (`None` when a pivot is below 1e-12 of the largest entry).
fn invert4(a: [[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return None;
    }
    let mut m = a;
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
            .unwrap_or(c);
        if m[p][c].abs() < 1e-12 * scale {
            return None;
        }
        m.swap(c, p);
        inv.swap(c, p);
        let d = m[c][c];
        for j in 0..4 {
            m[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..4 {
            if r != c {
                let f = m[r][c];
                for j in 0..4 {
                    m[r][j] -= f * m[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    Some(inv)
}

impl Stepper {
    /// A stepper at step 0 from state `y0` (phases unwrapped), with ω = `omega`
    /// until a step changes it. `id` keys the noise as a batch's trajectory id.
    pub fn new(
        params: Params,
        method: Method,
        seed: u64,
        id: u32,
        y0: &[f64; DIM],
        omega: f64,
    ) -> Result<Self, ModelError> {
        params.validate()?;
        if !(omega.is_finite() && omega >= 0.0) {
            return Err(ModelError::Param {
                name: "omega".into(),
                value: omega,
                allowed: "a finite number >= 0 (a leg frequency)".into(),
            });
        }
        for (j, &v) in y0.iter().enumerate() {
            finite(&format!("init[{j}]"), v)?;
        }
        let mut a = [[1.0; 4]; 4];
        for i in 0..LEGS {
            a[i][..MODES].copy_from_slice(&params.n[i]);
        }
        Ok(Self {
            params,
            method,
            seed,
            id,
            simd: Simd::detect(),
            carry: Carry::fresh(y0),
            step: 0,
            origin: Origin::ZERO,
            dt: f64::NAN,
            omega,
            heights_inv: invert4(a),
            td: Array3::from_elem((1, LEGS, RING), f64::NAN),
            lo: Array3::from_elem((1, LEGS, RING), f64::NAN),
        })
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The time now.
    pub fn time(&self) -> f64 {
        if self.step == self.origin.step {
            self.origin.time
        } else {
            self.origin.at(self.step, self.dt)
        }
    }

    /// The step length of the last step (NaN before the first).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The clock: the step and time where the current step length began.
    pub fn origin(&self) -> Origin {
        self.origin
    }

    /// ω now (the value the next step starts from).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The state, phases unwrapped.
    pub fn state(&self) -> [f64; DIM] {
        self.carry.state()
    }

    /// The carried state (what a batch run continued from here would take).
    pub fn carry(&self) -> &Carry {
        &self.carry
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Whether heights can be given as the body (the coupling's columns and
    /// the heave span the four legs).
    pub fn takes_heights(&self) -> bool {
        self.heights_inv.is_some()
    }

    /// One step of length `dt`. With `omega`, ω moves linearly over the step
    /// from its value now to `omega` at the step's end (a constant ω stays
    /// exactly constant); without, it holds. With `body`, the body modes are
    /// the measured ones, held over the step, and their own equations are
    /// not integrated; the feedback is `N_i = −g + Σ_X n_iX μ_X` from them
    /// (for [`Body::Heights`], `−g + h_i`).
    pub fn step(
        &mut self,
        dt: f64,
        omega: Option<f64>,
        body: Option<Body>,
    ) -> Result<StepOut, ModelError> {
        if dt != self.dt {
            check_step(self.method, &self.params, dt)?;
        }
        // Both ends of the step's linear ω (the start is the last step's end).
        step_omega(self.omega, dt)?;
        let w1 = step_omega(omega.unwrap_or(self.omega), dt)?;
        let mut params = self.params;
        let held = body.is_some();
        match body {
            None => {}
            Some(Body::Modes(mu)) => {
                for (x, &v) in mu.iter().enumerate() {
                    body_value(&format!("body mode {x}"), v)?;
                }
                self.carry.y[LEGS..LEGS + MODES].copy_from_slice(&mu);
                self.carry.y[LEGS + MODES..].fill(0.0);
            }
            Some(Body::Heights(h)) => {
                for (i, &v) in h.iter().enumerate() {
                    body_value(&format!("body height {i}"), v)?;
                }
                let inv = self.heights_inv.ok_or_else(|| ModelError::Param {
                    name: "body".into(),
                    value: f64::NAN,
                    allowed: "the three mode deflections: this coupling's columns and the \
                              heave do not span the four legs, so heights do not fix them"
                        .into(),
                })?;
                // h = n μ + c·1: the modes, and c moves the weight term.
                let sol: [f64; 4] = std::array::from_fn(|r| (0..4).map(|j| inv[r][j] * h[j]).sum());
                self.carry.y[LEGS..LEGS + MODES].copy_from_slice(&sol[..MODES]);
                self.carry.y[LEGS + MODES..].fill(0.0);
                params.g -= sol[3];
            }
        }
        if dt != self.dt {
            // A new step length: the clock goes on from here.
            self.origin = Origin {
                step: self.step,
                time: self.time(),
            };
            self.dt = dt;
        }
        let t0 = self.time();
        let schedule = if w1 == self.omega {
            Schedule::constant(w1)
        } else {
            Schedule::new(
                vec![t0, self.origin.at(self.step + 1, dt)],
                vec![self.omega, w1],
            )?
        };
        let cfg = RunConfig {
            method: self.method,
            dt,
            n_steps: self.step + 1,
            seed: self.seed,
            record: None,
            stats: Some(Stats {
                start: 0,
                capacity: RING,
            }),
        };
        self.td.fill(f64::NAN);
        self.lo.fill(f64::NAN);
        let before = (self.carry.n_touchdown, self.carry.n_liftoff);
        let s = run_one(
            &params,
            &schedule,
            self.carry,
            self.id,
            &cfg,
            self.step,
            self.origin,
            held,
            self.simd,
            self.td.view_mut(),
            self.lo.view_mut(),
        );
        self.carry = s.carry;
        self.step += 1;
        self.omega = w1;
        let last = |ring: &Array3<f64>, i: usize, new: u64| {
            if new == 0 {
                f64::NAN
            } else {
                ring.slice(ndarray::s![0, i, ..])
                    .iter()
                    .copied()
                    .rfind(|v| !v.is_nan())
                    .unwrap_or(f64::NAN)
            }
        };
        let c = &self.carry;
        Ok(StepOut {
            t: self.time(),
            omega: w1,
            phase: std::array::from_fn(|i| c.y[i]),
            phase_unwrapped: std::array::from_fn(|i| c.y[i] + c.cycles[i] * TAU),
            stance: std::array::from_fn(|i| c.y[i] >= PI),
            touchdown: std::array::from_fn(|i| last(&self.td, i, c.n_touchdown[i] - before.0[i])),
            liftoff: std::array::from_fn(|i| last(&self.lo, i, c.n_liftoff[i] - before.1[i])),
            mu: std::array::from_fn(|x| c.y[LEGS + x]),
            dmu: std::array::from_fn(|x| c.y[LEGS + MODES + x]),
            failed: c.failed,
        })
    }
}

/// How leg phases become joint commands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointMode {
    /// Hip and knee angle targets straight from the phase.
    Position,
    /// A foot path from the phase, turned into hip and knee angles by
    /// two-link inverse kinematics.
    Foot,
    /// The foot path's angles held by a PD law: torques from measured
    /// joint angles and rates.
    Torque,
}

impl JointMode {
    /// Every mode with its name as users write it.
    pub const NAMES: [(JointMode, &'static str); 3] = [
        (JointMode::Position, "position"),
        (JointMode::Foot, "foot"),
        (JointMode::Torque, "torque"),
    ];

    /// The mode of a name.
    pub fn parse(name: &str) -> Result<Self, ModelError> {
        Self::NAMES
            .iter()
            .find(|(_, n)| *n == name)
            .map(|(m, _)| *m)
            .ok_or_else(|| ModelError::Param {
                name: format!("joint mode '{name}'"),
                value: f64::NAN,
                allowed: "position, foot or torque".into(),
            })
    }
}

/// The map from a leg's phase to its two joints (hip pitch, knee), the same
/// for every leg. Angles in radians, lengths in metres; the hip angle is
/// positive forward from the vertical, the knee's is its flexion (the shin
/// turned back from the thigh's line).
///
/// - position: `knee = knee_offset + lift` and
///   `hip = hip_offset − hip_amplitude·cos θ + lift/2` with
///   `lift = knee_lift·max(sin θ, 0)` (the hip follows half the knee's extra
///   flexion, so that the foot lifts instead of swinging back);
/// - foot: the foot at `x = −(step_length/2)·cos θ` (forward),
///   `z = −stance_height + clearance·max(sin θ, 0) + press·min(sin θ, 0)`
///   below the hip, then inverse kinematics of a thigh and a shin;
/// - torque: `τ = kp·(q* − q) − kd·q̇`, clipped to `±torque_limit`, on the
///   foot mode's angles.
///
/// In every mode a leg swings forward while `sin θ > 0` (from lift-off at
/// θ = 0 to touchdown at θ = π) and pushes back in stance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointMap {
    /// Which commands.
    pub mode: JointMode,
    /// Hip swing amplitude (rad), position mode.
    pub hip_amplitude: f64,
    /// Hip angle at mid-swing (rad), position mode.
    pub hip_offset: f64,
    /// Extra knee flexion at mid-swing (rad), position mode.
    pub knee_lift: f64,
    /// Knee flexion in stance (rad), position mode.
    pub knee_offset: f64,
    /// Foot travel from front to back (m), foot and torque modes.
    pub step_length: f64,
    /// Foot lift at mid-swing (m): one model unit of leg height.
    pub clearance: f64,
    /// The lift's shape: the foot rises as `max(sin θ, 0)^lift_power`
    /// (1: the model's leg height; below 1 the foot leaves the ground and
    /// comes down more sharply near lift-off and touchdown).
    pub lift_power: f64,
    /// Hip height above the foot at touchdown and lift-off (m).
    pub stance_height: f64,
    /// How far the foot presses below that at mid-stance (m), so that a
    /// stance leg keeps its load.
    pub press: f64,
    /// Thigh length (m).
    pub thigh: f64,
    /// Shin length (m).
    pub shin: f64,
    /// The fore knees' direction (+1: the shin folds back, the knee points
    /// forward; −1: the shin folds forward, the knee points back, as a
    /// mammal's elbow).
    pub fore_knee: f64,
    /// The hind knees' direction; the defaults (−1, +1) point both knees
    /// inward, so that the legs mirror about the trunk's middle.
    pub hind_knee: f64,
    /// Proportional gain (N·m/rad), torque mode.
    pub kp: f64,
    /// Derivative gain (N·m·s/rad), torque mode.
    pub kd: f64,
    /// Largest torque (N·m), torque mode.
    pub torque_limit: f64,
}

/// The joint map's numeric settings, named once: [`JointMap::SETTINGS`]
/// (in the docs' order), [`JointMap::setting_mut`] and [`JointMap::values`]
/// all come from this list.
macro_rules! joint_settings {
    ($($field:ident),* $(,)?) => {
        impl JointMap {
            /// The numeric settings by name, in the docs' order (`mode` is
            /// the one setting that is not a number).
            pub const SETTINGS: &'static [&'static str] = &[$(stringify!($field)),*];

            /// The setting called `name`, to change (None: not a setting).
            pub fn setting_mut(&mut self, name: &str) -> Option<&mut f64> {
                match name {
                    $(stringify!($field) => Some(&mut self.$field),)*
                    _ => None,
                }
            }

            /// Every numeric setting's value, in the order of [`JointMap::SETTINGS`].
            pub fn values(&self) -> Vec<f64> {
                vec![$(self.$field),*]
            }
        }
    };
}

joint_settings!(
    hip_amplitude,
    hip_offset,
    knee_lift,
    knee_offset,
    step_length,
    clearance,
    lift_power,
    stance_height,
    press,
    thigh,
    shin,
    fore_knee,
    hind_knee,
    kp,
    kd,
    torque_limit,
);

impl Default for JointMap {
    fn default() -> Self {
        Self {
            mode: JointMode::Foot,
            hip_amplitude: 0.3,
            hip_offset: 0.0,
            knee_lift: 0.6,
            knee_offset: 0.3,
            step_length: 0.04,
            clearance: 0.06,
            lift_power: 0.5,
            stance_height: 0.19,
            press: 0.005,
            thigh: 0.12,
            shin: 0.12,
            fore_knee: -1.0,
            hind_knee: 1.0,
            kp: 60.0,
            kd: 1.5,
            torque_limit: 30.0,
        }
    }
}

/// Joints per leg.
pub const JOINTS: usize = 2;

impl JointMap {
    /// Check ranges: lengths and gains positive and finite, the foot path
    /// within the leg's reach.
    pub fn validate(&self) -> Result<(), ModelError> {
        let check = |name: &str, v: f64, ok: bool, allowed: &str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(ModelError::Param {
                    name: name.into(),
                    value: v,
                    allowed: allowed.into(),
                })
            }
        };
        let pos = "a finite number > 0";
        check(
            "hip_amplitude",
            self.hip_amplitude,
            self.hip_amplitude.abs() <= PI,
            "|value| <= pi",
        )?;
        check(
            "hip_offset",
            self.hip_offset,
            self.hip_offset.abs() <= PI,
            "|value| <= pi",
        )?;
        check(
            "knee_lift",
            self.knee_lift,
            self.knee_lift.abs() <= PI,
            "|value| <= pi",
        )?;
        check(
            "knee_offset",
            self.knee_offset,
            self.knee_offset.abs() <= PI,
            "|value| <= pi",
        )?;
        check("thigh", self.thigh, self.thigh > 0.0, pos)?;
        check("shin", self.shin, self.shin > 0.0, pos)?;
        check(
            "fore_knee",
            self.fore_knee,
            self.fore_knee.abs() == 1.0,
            "+1 or -1",
        )?;
        check(
            "hind_knee",
            self.hind_knee,
            self.hind_knee.abs() == 1.0,
            "+1 or -1",
        )?;
        check(
            "step_length",
            self.step_length,
            self.step_length >= 0.0,
            "a finite number >= 0",
        )?;
        check("clearance", self.clearance, self.clearance > 0.0, pos)?;
        check("kp", self.kp, self.kp >= 0.0, "a finite number >= 0")?;
        check("kd", self.kd, self.kd >= 0.0, "a finite number >= 0")?;
        check(
            "torque_limit",
            self.torque_limit,
            self.torque_limit > 0.0,
            pos,
        )?;
        let reach = self.thigh + self.shin;
        check(
            "press",
            self.press,
            self.press >= 0.0,
            "a finite number >= 0",
        )?;
        check(
            "lift_power",
            self.lift_power,
            self.lift_power > 0.0 && self.lift_power <= 4.0,
            "a number in (0, 4]",
        )?;
        let lowest = self.stance_height + self.press;
        let highest = self.stance_height - self.clearance;
        let far = (0.5 * self.step_length).hypot(lowest);
        check(
            "stance_height",
            self.stance_height,
            highest > 0.05 * reach && far < reach && lowest > (self.thigh - self.shin).abs(),
            &format!(
                "within the leg's reach: clearance < stance_height and \
                 hypot(step_length/2, stance_height) < thigh + shin = {reach}"
            ),
        )?;
        Ok(())
    }

    /// The lift profile of `sin θ`: 0 in stance, 1 at mid-swing.
    pub fn lift(&self, sin: f64) -> f64 {
        if sin > 0.0 {
            sin.powf(self.lift_power)
        } else {
            0.0
        }
    }

    /// The foot's target below the hip: `(x forward, z up)`.
    pub fn foot(&self, phase: f64) -> (f64, f64) {
        let (s, c) = phase.sin_cos();
        (
            -0.5 * self.step_length * c,
            -self.stance_height + self.clearance * self.lift(s) + self.press * s.min(0.0),
        )
    }

    /// The direction leg `leg`'s knee bends: +1 folds the shin back (the
    /// knee points forward), −1 folds it forward.
    pub fn knee_sign(&self, leg: usize) -> f64 {
        if leg < 2 {
            self.fore_knee
        } else {
            self.hind_knee
        }
    }

    /// Hip and knee angles that put leg `leg`'s foot at `(x, z)` below its
    /// hip (clamped to the reach).
    pub fn inverse_kinematics(&self, leg: usize, x: f64, z: f64) -> [f64; JOINTS] {
        let (l1, l2) = (self.thigh, self.shin);
        let sign = self.knee_sign(leg);
        let r2 = x * x + z * z;
        let cos_knee = ((r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let knee = cos_knee.acos();
        let toward = x.atan2(-z);
        let turn = (l2 * knee.sin()).atan2(l1 + l2 * knee.cos());
        [toward + sign * turn, sign * knee]
    }

    /// Where hip and knee angles put a foot (forward kinematics).
    pub fn forward_kinematics(&self, q: [f64; JOINTS]) -> (f64, f64) {
        let (a, b) = (q[0], q[1]);
        (
            self.thigh * a.sin() + self.shin * (a - b).sin(),
            -self.thigh * a.cos() - self.shin * (a - b).cos(),
        )
    }

    /// The joint angle targets of leg `leg` at `phase`.
    pub fn targets(&self, leg: usize, phase: f64) -> [f64; JOINTS] {
        match self.mode {
            JointMode::Position => {
                let (s, c) = phase.sin_cos();
                let sign = self.knee_sign(leg);
                let lift = self.knee_lift * self.lift(s);
                // The hip turns with half the extra knee flexion, so that the
                // foot lifts rather than swings (exactly so for a thigh and a
                // shin of one length).
                [
                    self.hip_offset - self.hip_amplitude * c + 0.5 * sign * lift,
                    sign * (self.knee_offset + lift),
                ]
            }
            JointMode::Foot | JointMode::Torque => {
                let (x, z) = self.foot(phase);
                self.inverse_kinematics(leg, x, z)
            }
        }
    }

    /// The PD torques holding `target` from angles `q` and rates `qd`.
    pub fn torques(
        &self,
        target: [f64; JOINTS],
        q: [f64; JOINTS],
        qd: [f64; JOINTS],
    ) -> [f64; JOINTS] {
        std::array::from_fn(|j| {
            (self.kp * (target[j] - q[j]) - self.kd * qd[j])
                .clamp(-self.torque_limit, self.torque_limit)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_joint_setting_is_named_once_and_validated_on_its_own() {
        assert_eq!(JointMap::SETTINGS.len(), 16);
        for (k, name) in JointMap::SETTINGS.iter().enumerate() {
            // The setter reaches the field `values` reads at the same place.
            let mut m = JointMap::default();
            let x = 1000.0 + k as f64;
            *m.setting_mut(name).unwrap() = x;
            let v = m.values();
            assert_eq!(v[k], x, "{name}");
            let d = JointMap::default().values();
            assert!((0..v.len()).all(|j| j == k || v[j] == d[j]), "{name}");
            // A non-finite value of this setting alone is refused, by its name.
            let mut bad = JointMap::default();
            *bad.setting_mut(name).unwrap() = f64::NAN;
            match bad.validate() {
                Err(ModelError::Param { name: got, .. }) => assert_eq!(&got, name),
                other => panic!("{name} = NaN: {other:?}"),
            }
        }
        assert!(JointMap::default().setting_mut("mode").is_none());
        assert!(JointMap::default().validate().is_ok());
    }

    #[test]
    fn a_step_refuses_omega_and_bodies_that_simulate_refuses() {
        let y0 = [0.0, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let p = Params::default();
        assert!(Stepper::new(p, Method::Euler, 0, 0, &y0, -1.0).is_err());
        let mut s = Stepper::new(p, Method::Euler, 0, 0, &y0, 1.5).unwrap();
        let name = |r: Result<StepOut, ModelError>| match r {
            Err(ModelError::Param { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(s.step(0.01, Some(-1.0), None)), "omega");
        // ω·dt at most 0.5: 50 at dt = 0.01, not 51.
        assert_eq!(name(s.step(0.01, Some(51.0), None)), "omega");
        assert!(s.step(0.01, Some(50.0), None).is_ok());
        let mut s = Stepper::new(p, Method::Euler, 0, 0, &y0, 1.5).unwrap();
        let big = Some(Body::Modes([1e300, 0.0, 0.0]));
        assert_eq!(name(s.step(0.01, None, big)), "body mode 0");
        let nan = Some(Body::Heights([0.0, f64::NAN, 0.0, 0.0]));
        assert_eq!(name(s.step(0.01, None, nan)), "body height 1");
        assert!(s
            .step(0.01, None, Some(Body::Modes([MAX_BODY, 0.0, 0.0])))
            .is_ok());
        // Nothing refused moved the stepper.
        assert_eq!(s.steps(), 1);
    }

    #[test]
    fn inverse_kinematics_inverts_forward_kinematics() {
        let map = JointMap::default();
        for leg in 0..LEGS {
            for k in 0..64 {
                let phase = k as f64 * TAU / 64.0;
                let (x, z) = map.foot(phase);
                let q = map.inverse_kinematics(leg, x, z);
                let (fx, fz) = map.forward_kinematics(q);
                assert!((fx - x).abs() < 1e-12 && (fz - z).abs() < 1e-12, "{phase}");
                assert!(
                    q[1] * map.knee_sign(leg) > 0.0,
                    "the knee bends its way: {q:?}"
                );
            }
        }
    }

    #[test]
    fn swing_goes_forward_stance_goes_back() {
        for mode in [JointMode::Position, JointMode::Foot] {
            let map = JointMap {
                mode,
                ..JointMap::default()
            };
            // The foot's forward position, from the joint targets.
            for leg in 0..LEGS {
                let x = |p: f64| map.forward_kinematics(map.targets(leg, p)).0;
                let swing = [0.0, 0.25 * PI, 0.5 * PI, 0.75 * PI, PI];
                let stance = [PI, 1.25 * PI, 1.5 * PI, 1.75 * PI, TAU - 1e-9];
                assert!(swing.windows(2).all(|w| x(w[0]) < x(w[1])), "{mode:?}");
                assert!(stance.windows(2).all(|w| x(w[0]) > x(w[1])), "{mode:?}");
            }
        }
    }

    #[test]
    fn steps_give_the_bits_of_one_batch_run() {
        use crate::engine::{run_batch, Batch};
        let mut p = Params::horse();
        for method in Method::ALL {
            p.sigma = if method == Method::Rk4 { 0.0 } else { 0.05 };
            let y0 = [0.3, 2.0, 4.0, 5.5, 0.01, -0.02, 0.0, 0.0, 0.0, 0.0];
            let n = 3000;
            let cfg = RunConfig {
                method,
                dt: 0.01,
                n_steps: n,
                seed: 7,
                record: None,
                stats: Some(Stats {
                    start: 0,
                    capacity: 1000,
                }),
            };
            let init = ndarray::Array2::from_shape_vec((1, DIM), y0.to_vec()).unwrap();
            let batch = Batch {
                params: &[p],
                schedules: &[Schedule::constant(1.5)],
                init: init.view(),
                ids: &[3],
            };
            let out = run_batch(&batch, &cfg).unwrap();
            let mut s = Stepper::new(p, method, 7, 3, &y0, 1.5).unwrap();
            let mut td: Vec<Vec<f64>> = vec![vec![]; LEGS];
            for _ in 0..n {
                let o = s.step(0.01, None, None).unwrap();
                for i in 0..LEGS {
                    if !o.touchdown[i].is_nan() {
                        td[i].push(o.touchdown[i]);
                    }
                }
            }
            let end = s.state();
            for j in 0..DIM {
                assert_eq!(
                    end[j].to_bits(),
                    out.state[[0, j]].to_bits(),
                    "{method:?} {j}"
                );
            }
            for i in 0..LEGS {
                let want: Vec<u64> = out
                    .touchdown
                    .slice(ndarray::s![0, i, ..])
                    .iter()
                    .filter(|v| !v.is_nan())
                    .map(|v| v.to_bits())
                    .collect();
                let got: Vec<u64> = td[i].iter().map(|v| v.to_bits()).collect();
                assert!(!want.is_empty());
                assert_eq!(got, want, "{method:?} leg {i}");
            }
        }
    }

    #[test]
    fn heights_of_the_modes_give_the_modes() {
        let p = Params::horse();
        let mut s = Stepper::new(p, Method::Euler, 0, 0, &[1.0; DIM], 1.0).unwrap();
        let mu = [0.1, -0.2, 0.3];
        let h: [f64; LEGS] = std::array::from_fn(|i| (0..MODES).map(|x| p.n[i][x] * mu[x]).sum());
        let a = s.clone().step(0.01, None, Some(Body::Modes(mu))).unwrap();
        let b = s.step(0.01, None, Some(Body::Heights(h))).unwrap();
        for i in 0..LEGS {
            assert!((a.phase[i] - b.phase[i]).abs() < 1e-15);
        }
        for x in 0..MODES {
            assert!((b.mu[x] - mu[x]).abs() < 1e-15, "held: {:?}", b.mu);
        }
    }

    #[test]
    fn singular_couplings_refuse_heights() {
        let mut p = Params::horse();
        p.n = [[1.0, 0.0, 0.0]; LEGS];
        let mut s = Stepper::new(p, Method::Euler, 0, 0, &[1.0; DIM], 1.0).unwrap();
        assert!(!s.takes_heights());
        assert!(s
            .step(0.01, None, Some(Body::Heights([0.0; LEGS])))
            .is_err());
        assert!(s.step(0.01, None, Some(Body::Modes([0.0; MODES]))).is_ok());
    }
}
