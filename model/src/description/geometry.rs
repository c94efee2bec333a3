//! Geometry and the axial force solution by screw theory (paper §1.2,
//! Eq. 1–11).

#![allow(non_snake_case)]

use crate::error::Error;
use nalgebra::{Matrix6, Vector3, Vector6};

/// G's condition number (2-norm) above which the mount is rejected as
/// (near-)singular: the axial forces would not be determined by the wrench.
pub const MAX_CONDITION_NUMBER: f64 = 1e8;

/// The limbs' lines: unit vectors, line moments and the influence matrix G.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Top joints B1–B3, m.
    pub top: [Vector3<f64>; 3],
    /// Bottom joints A1–A6, m.
    pub bottom: [Vector3<f64>; 6],
    /// Top joint (0-based) of each limb (Eq. 9).
    pub top_joint: [usize; 6],
    /// Unit line vectors `S_i = (B_j − A_i)/|B_j − A_i|` (Eq. 9), pointing up.
    pub S: [Vector3<f64>; 6],
    /// Line moments about o, `S0_i = A_i × S_i` (Eq. 10).
    pub S0: [Vector3<f64>; 6],
    /// Limb lengths `|B_j − A_i|`, m.
    pub length: [f64; 6],
    /// `G = [S_1 … S_6; S0_1 … S0_6]` (Eq. 7), the first-order static
    /// influence matrix of the axial forces on the wrench about o.
    pub G: Matrix6<f64>,
    /// 2-norm condition number of G.
    pub condition_number: f64,
    G_lu: nalgebra::LU<f64, nalgebra::U6, nalgebra::U6>,
}

impl Geometry {
    /// Builds the lines of Eq. 9–10 and G of Eq. 7; rejects a singular or
    /// badly conditioned G (condition number > [`MAX_CONDITION_NUMBER`]).
    pub fn new(top: [Vector3<f64>; 3], bottom: [Vector3<f64>; 6], top_joint: [usize; 6]) -> Result<Self, Error> {
        let mut S = [Vector3::zeros(); 6];
        let mut S0 = [Vector3::zeros(); 6];
        let mut length = [0.0; 6];
        let mut G = Matrix6::zeros();
        for i in 0..6 {
            let d = top[top_joint[i]] - bottom[i];
            length[i] = d.norm();
            S[i] = d / length[i];
            S0[i] = bottom[i].cross(&S[i]);
            for r in 0..3 {
                G[(r, i)] = S[i][r];
                G[(r + 3, i)] = S0[i][r];
            }
        }
        let sv = G.singular_values();
        let smax = sv.max();
        let smin = sv.min();
        let condition_number = if smin > 0.0 { smax / smin } else { f64::INFINITY };
        if condition_number.is_nan() || condition_number > MAX_CONDITION_NUMBER {
            return Err(Error::field(
                "joints",
                format!(
                    "the limbs' lines do not determine the axial forces: G (Eq. 7) is {} \
                     (condition number {condition_number:.3e} > {MAX_CONDITION_NUMBER:.0e}); \
                     move the joints so that no limb line is a combination of the others",
                    if condition_number.is_finite() {
                        "badly conditioned"
                    } else {
                        "singular"
                    }
                ),
            ));
        }
        let G_lu = G.lu();
        Ok(Geometry {
            top,
            bottom,
            top_joint,
            S,
            S0,
            length,
            G,
            condition_number,
            G_lu,
        })
    }

    /// Axial forces (tension positive) balancing a wrench `W = [F; M about o]`
    /// applied to the source: `f = G⁻¹ W` (Eq. 11).
    pub fn axial_forces(&self, wrench_about_o: &Vector6<f64>) -> Vector6<f64> {
        self.G_lu
            .solve(wrench_about_o)
            .expect("G was checked to be well conditioned")
    }

    /// `J_S[i] = [S_iᵀ, ((B_j − c) × S_i)ᵀ]`: axial velocity at the top of
    /// limb i per twist of the source at `c` (docs/model.md §3, Eq. 22); it is Gᵀ
    /// with the moments taken about c.
    pub fn plucker_about(&self, c: &Vector3<f64>) -> Matrix6<f64> {
        let mut J = Matrix6::zeros();
        for i in 0..6 {
            let r = self.top[self.top_joint[i]] - c;
            let m = r.cross(&self.S[i]);
            for k in 0..3 {
                J[(i, k)] = self.S[i][k];
                J[(i, k + 3)] = m[k];
            }
        }
        J
    }

    /// `D = diag(S_iz)`: axial force/velocity at the bottom of limb i per
    /// transverse (z) component at joint i (docs/model.md §3).
    pub fn d_vector(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.S[i].z)
    }
}

/// Moves a wrench `[F; M]` given at point `c` to the origin: `[F; M + c × F]`.
pub fn wrench_about_origin(c: &Vector3<f64>, w: &Vector6<f64>) -> Vector6<f64> {
    let f = Vector3::new(w[0], w[1], w[2]);
    let m = Vector3::new(w[3], w[4], w[5]) + c.cross(&f);
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}
