//! The leg frequency ω(t) as data: piecewise-linear knots.
//!
//! A constant is one knot, a ramp two; before the first knot ω holds the first
//! value and after the last knot the last value. Nothing is ever evaluated as
//! an expression.

use crate::model::ModelError;

/// Piecewise-linear ω(t) through knots `(t_j, ω_j)` with strictly increasing `t_j`.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    t: Vec<f64>,
    w: Vec<f64>,
}

impl Schedule {
    /// A constant frequency.
    pub fn constant(omega: f64) -> Self {
        Self {
            t: vec![0.0],
            w: vec![omega],
        }
    }

    /// Knots `(t_j, ω_j)`; `t_j` must be finite and strictly increasing, `ω_j` finite.
    ///
    /// ```
    /// use gaitmodes_core::schedule::Schedule;
    /// let s = Schedule::new(vec![0.0, 10.0], vec![1.0, 2.0]).unwrap();
    /// assert_eq!(s.at(5.0), 1.5);
    /// assert_eq!(s.at(20.0), 2.0);
    /// ```
    pub fn new(t: Vec<f64>, w: Vec<f64>) -> Result<Self, ModelError> {
        if t.is_empty() || t.len() != w.len() {
            return Err(ModelError::Shape(format!(
                "omega schedule: need at least one knot and as many times as values (got {} times, {} values)",
                t.len(),
                w.len()
            )));
        }
        for (j, (&tj, &wj)) in t.iter().zip(&w).enumerate() {
            if !tj.is_finite() {
                return Err(ModelError::Param {
                    name: format!("omega knot {j} time"),
                    value: tj,
                    allowed: "a finite number".into(),
                });
            }
            if !wj.is_finite() {
                return Err(ModelError::Param {
                    name: format!("omega knot {j} value"),
                    value: wj,
                    allowed: "a finite number".into(),
                });
            }
            if j > 0 && tj <= t[j - 1] {
                return Err(ModelError::Param {
                    name: format!("omega knot {j} time"),
                    value: tj,
                    allowed: format!("> {} (knot times strictly increasing)", t[j - 1]),
                });
            }
        }
        Ok(Self { t, w })
    }

    /// Knot times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// Knot values.
    pub fn values(&self) -> &[f64] {
        &self.w
    }

    /// ω at time `t` (binary search; use [`Cursor`] inside a time loop).
    pub fn at(&self, t: f64) -> f64 {
        let j = self.t.partition_point(|&tj| tj <= t);
        self.eval_segment(j.saturating_sub(1), t)
    }

    #[inline(always)]
    fn eval_segment(&self, j: usize, t: f64) -> f64 {
        if t <= self.t[0] {
            return self.w[0];
        }
        let last = self.t.len() - 1;
        if j >= last {
            return self.w[last];
        }
        let (t0, t1) = (self.t[j], self.t[j + 1]);
        let (w0, w1) = (self.w[j], self.w[j + 1]);
        w0 + (w1 - w0) * ((t - t0) / (t1 - t0))
    }

    /// The largest |ω| over the schedule.
    pub fn max_abs(&self) -> f64 {
        self.w.iter().fold(0.0f64, |a, &b| a.max(b.abs()))
    }
}

/// Evaluates a [`Schedule`] at non-decreasing times in amortised O(1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Cursor {
    j: usize,
}

impl Cursor {
    /// ω at `t`; `t` must not decrease between calls on one cursor.
    #[inline(always)]
    pub fn at(&mut self, s: &Schedule, t: f64) -> f64 {
        while self.j + 1 < s.t.len() && s.t[self.j + 1] <= t {
            self.j += 1;
        }
        s.eval_segment(self.j, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_up_down_sweep() {
        let s = Schedule::new(vec![0.0, 26500.0, 53000.0], vec![0.35, 3.0, 0.35]).unwrap();
        assert!((s.at(10000.0) - (0.35 + 0.0001 * 10000.0)).abs() < 1e-12);
        assert!((s.at(40000.0) - (5.65 - 0.0001 * 40000.0)).abs() < 1e-12);
        let mut c = Cursor::default();
        for n in 0..5300 {
            let t = n as f64 * 10.0;
            assert_eq!(c.at(&s, t), s.at(t));
        }
    }

    #[test]
    fn knots_and_largest_magnitude() {
        let s = Schedule::new(vec![0.0, 1.0, 3.0], vec![0.5, -2.5, 1.0]).unwrap();
        assert_eq!(s.times(), &[0.0, 1.0, 3.0]);
        assert_eq!(s.values(), &[0.5, -2.5, 1.0]);
        assert_eq!(s.max_abs(), 2.5);
        assert_eq!(Schedule::constant(-0.0).max_abs(), 0.0);
        assert_eq!(Schedule::constant(1.5).times(), &[0.0]);
        // Before the first knot ω is the first value, after the last the last.
        assert_eq!(
            (s.at(-1.0), s.at(0.5), s.at(2.0), s.at(9.0)),
            (0.5, -1.0, -0.75, 1.0)
        );
    }

    #[test]
    fn rejects_bad_knots() {
        assert!(Schedule::new(vec![], vec![]).is_err());
        assert!(Schedule::new(vec![0.0, 0.0], vec![1.0, 2.0]).is_err());
        assert!(Schedule::new(vec![0.0], vec![f64::NAN]).is_err());
    }
}
