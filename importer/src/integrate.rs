//! The harness's own model-exchange integrator: the two-stage Gauss–Legendre
//! method (implicit, A-stable, order 4, exact for polynomials of degree 3
//! in time), its stage equations solved by simplified Newton iterations
//! with the Jacobian `∂ẋ/∂x` the FMU gives through
//! fmi2GetDirectionalDerivative. For the linear part of these models one
//! iteration is exact; the quadratic energies converge in a few.
//!
//! It drives an instance exactly as an importer does: fmi2SetTime,
//! fmi2SetContinuousStates, fmi2GetDerivatives, fmi2CompletedIntegratorStep.

use crate::{Instance, OK};

/// Integrates an instance in continuous-time mode with a fixed step `h`.
pub struct Gauss2<'i, 'f> {
    inst: &'i Instance<'f>,
    n: usize,
    h: f64,
    /// LU factors of `I − h (A ⊗ J)` (2n × 2n, row-major) and pivots.
    lu: Vec<f64>,
    piv: Vec<usize>,
    /// Current time and state.
    pub t: f64,
    /// The state.
    pub x: Vec<f64>,
}

const S3: f64 = 0.288_675_134_594_812_9; // √3 / 6
const C: [f64; 2] = [0.5 - S3, 0.5 + S3];
const A: [[f64; 2]; 2] = [[0.25, 0.25 - S3], [0.25 + S3, 0.25]];

/// `∂ẋ/∂x` of the instance at its current point (row-major n × n), one
/// fmi2GetDirectionalDerivative per state.
pub fn jacobian(inst: &Instance) -> Vec<f64> {
    let states: Vec<u32> = inst.fmu.md.states().iter().map(|v| v.vr).collect();
    let ders = derivative_vrs(inst);
    let n = states.len();
    let mut j = vec![0.0; n * n];
    let mut col = vec![0.0; n];
    for k in 0..n {
        let s = inst.directional_vr(&ders, &[states[k]], &[1.0], &mut col);
        assert_eq!(s, OK, "fmi2GetDirectionalDerivative: {:?}", inst.take_log());
        for i in 0..n {
            j[i * n + k] = col[i];
        }
    }
    j
}

/// Value references of the state derivatives, in state order.
pub fn derivative_vrs(inst: &Instance) -> Vec<u32> {
    let md = &inst.fmu.md;
    md.model_structure
        .derivatives
        .as_ref()
        .map(|d| {
            d.unknowns
                .iter()
                .map(|u| md.model_variables.variables[u.index - 1].vr)
                .collect()
        })
        .unwrap_or_default()
}

fn lu_factor(a: &mut [f64], m: usize) -> Vec<usize> {
    let mut piv: Vec<usize> = (0..m).collect();
    for k in 0..m {
        let p = (k..m)
            .max_by(|&i, &j| a[i * m + k].abs().total_cmp(&a[j * m + k].abs()))
            .expect("rows");
        if p != k {
            for c in 0..m {
                a.swap(k * m + c, p * m + c);
            }
            piv.swap(k, p);
        }
        let d = a[k * m + k];
        assert!(d != 0.0, "singular stage matrix");
        for i in k + 1..m {
            let l = a[i * m + k] / d;
            a[i * m + k] = l;
            if l != 0.0 {
                for c in k + 1..m {
                    a[i * m + c] -= l * a[k * m + c];
                }
            }
        }
    }
    piv
}

fn lu_solve(a: &[f64], piv: &[usize], b: &[f64]) -> Vec<f64> {
    let m = piv.len();
    let mut x: Vec<f64> = piv.iter().map(|&p| b[p]).collect();
    for i in 0..m {
        for c in 0..i {
            x[i] -= a[i * m + c] * x[c];
        }
    }
    for i in (0..m).rev() {
        for c in i + 1..m {
            x[i] -= a[i * m + c] * x[c];
        }
        x[i] /= a[i * m + i];
    }
    x
}

impl<'i, 'f> Gauss2<'i, 'f> {
    /// Starts from the instance's current time `t` and states (it must be
    /// in continuous-time mode), with step `h`.
    pub fn new(inst: &'i Instance<'f>, t: f64, h: f64) -> Self {
        let n = inst.fmu.n_states();
        let mut x = vec![0.0; n];
        assert_eq!(inst.get_states(&mut x), OK, "{:?}", inst.take_log());
        let j = jacobian(inst);
        let m = 2 * n;
        let mut lu = vec![0.0; m * m];
        for a in 0..2 {
            for b in 0..2 {
                for r in 0..n {
                    for c in 0..n {
                        let v = -h * A[a][b] * j[r * n + c];
                        lu[(a * n + r) * m + b * n + c] = v + if a == b && r == c { 1.0 } else { 0.0 };
                    }
                }
            }
        }
        let piv = lu_factor(&mut lu, m);
        Gauss2 {
            inst,
            n,
            h,
            lu,
            piv,
            t,
            x,
        }
    }

    fn f(&self, t: f64, x: &[f64]) -> Vec<f64> {
        assert_eq!(self.inst.set_time(t), OK, "{:?}", self.inst.take_log());
        assert_eq!(self.inst.set_states(x), OK, "{:?}", self.inst.take_log());
        let mut dx = vec![0.0; self.n];
        assert_eq!(self.inst.get_derivatives(&mut dx), OK, "{:?}", self.inst.take_log());
        dx
    }

    /// One step; leaves the instance at the new time and state, with
    /// fmi2CompletedIntegratorStep called.
    pub fn step(&mut self) {
        let (n, h) = (self.n, self.h);
        let mut k = vec![0.0; 2 * n];
        for _ in 0..20 {
            let mut r = vec![0.0; 2 * n];
            for s in 0..2 {
                let xs: Vec<f64> = (0..n)
                    .map(|i| self.x[i] + h * (A[s][0] * k[i] + A[s][1] * k[n + i]))
                    .collect();
                let fs = self.f(self.t + C[s] * h, &xs);
                for i in 0..n {
                    r[s * n + i] = fs[i] - k[s * n + i];
                }
            }
            let dk = lu_solve(&self.lu, &self.piv, &r);
            let mut size = 0.0f64;
            let mut scale = 0.0f64;
            for i in 0..2 * n {
                k[i] += dk[i];
                size = size.max(dk[i].abs());
                scale = scale.max(k[i].abs());
            }
            if size <= 1e-15 * scale {
                break;
            }
        }
        for i in 0..n {
            self.x[i] += h * 0.5 * (k[i] + k[n + i]);
        }
        self.t += h;
        assert_eq!(self.inst.set_time(self.t), OK);
        assert_eq!(self.inst.set_states(&self.x), OK);
        let (s, event, terminate) = self.inst.completed_integrator_step();
        assert_eq!(s, OK, "{:?}", self.inst.take_log());
        assert!(!event && !terminate, "this model has no events");
    }
}
