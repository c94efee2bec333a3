//! The realisation in total modal coordinates for model exchange and
//! Jacobians: `ż = A_z z + B_z F_S(t)`, `y = R z + Ru F_S(t)`.

#![allow(non_snake_case)]

use super::*;

/// The realisation in total modal coordinates `z` (`x = T z`), for Model
/// Exchange and Jacobians: `ż = A_z z + B_z F_S(t)`, output rows
/// `y = R z + Ru F_S(t)`, `F_S(t) = u + a cos Ωt` (docs/model.md §5).
impl TimeDomainModel {
    /// The total source wrench `u + a cos Ωt` at time `t`.
    pub fn total_wrench(&self, u: &[f64; 6], t: f64) -> [f64; 6] {
        match &self.excitation {
            Some(ex) => {
                let c = portable::cos(ex.phase(t));
                std::array::from_fn(|i| u[i] + ex.a[i] * c)
            }
            None => *u,
        }
    }

    /// `d/dt` of the internal excitation at `t`, `−a Ω sin Ωt`.
    pub fn excitation_rate(&self, t: f64) -> [f64; 6] {
        match &self.excitation {
            Some(ex) => {
                let s = portable::sin(ex.phase(t));
                std::array::from_fn(|i| -ex.a[i] * ex.omega * s)
            }
            None => [0.0; 6],
        }
    }

    /// `ż = A_z z + B_z f` for the total wrench `f`.
    pub fn modal_rate(&self, z: &[f64], f: &[f64; 6], out: &mut [f64]) {
        self.kernels
            .modal_rate(&self.az_tridiagonal, self.Bz.as_slice(), &z[..self.n], f, out);
    }

    /// The output rows `R z + Ru f` for the total wrench `f`, in the
    /// order v_S, v_C, e, ė, q_S, q_C (6 each).
    pub fn total_rows(&self, z: &[f64], f: &[f64; 6], out: &mut [f64; ROWS]) {
        let mut b = [0.0; 24];
        self.kernels.rows(self.base_rows.as_slice(), &z[..self.n], &mut b);
        self.add_feedthrough(&mut b, f);
        self.derive_rows(&b, out);
    }

    pub(super) fn add_feedthrough(&self, b: &mut [f64; 24], f: &[f64; 6]) {
        for j in 0..6 {
            if f[j] != 0.0 {
                for r in 0..24 {
                    b[r] += self.base_feed[j][r] * f[j];
                }
            }
        }
    }

    /// The three powers `[p_in, p_out, p_diss]` at total modal state `z`
    /// under the total wrench `f` (docs/model.md §5): `F_S·v_S`, `F_C·v_C`,
    /// `Σ c_i ė_i²`. Allocation-free; one 20-row matrix-vector product (ė from
    /// the velocity rows, `J_S v_S − D v_C`).
    pub fn powers(&self, z: &[f64], f: &[f64; 6]) -> [f64; 3] {
        let mut r = [0.0f64; POWER_ROWS];
        self.kernels.gemv_add(self.power_rows.as_slice(), &z[..self.n], &mut r);
        self.kernels.gemv_add(&self.power_feed, f, &mut r);
        let mut ed: [f64; 6] = std::array::from_fn(|i| -self.d[i] * r[6 + i]);
        for (k, col) in self.js_cols.iter().enumerate() {
            for i in 0..6 {
                ed[i] += col[i] * r[k];
            }
        }
        let mut p = [0.0; 3];
        for i in 0..6 {
            let ed = ed[i];
            p[0] += f[i] * r[i];
            p[1] += r[12 + i] * r[6 + i];
            p[2] += self.c[i] * ed * ed;
        }
        p
    }

    /// The accelerations of the source at c and of the joints
    /// (transverse), `R_v ż + Ru_v ḟ` with `ż = A_z z + B_z f`, the
    /// direct part `R_v B_z f` taken from the physical realisation
    /// (`V_x B f`, docs/model.md §5). For the rates of the accelerations pass
    /// `(ż, ḟ, f̈)` for `(z, f, ḟ)`.
    pub fn accelerations(&self, z: &[f64], f: &[f64; 6], fd: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        // R_v A_z z on the twelve velocity rows (allocation-free; the 24
        // rows the same pass gives are not needed here)
        let (mut b, mut a) = ([0.0f64; 24], [0.0f64; 12]);
        self.kernels.rows_and_rates(
            self.base_rows.as_slice(),
            &self.az_tridiagonal,
            &z[..self.n],
            &mut b,
            &mut a,
        );
        self.with_feedthrough(a, f, fd)
    }

    /// The accelerations of `R_v A_z z` (12 rows): with the wrench's and
    /// its rate's feedthrough, split into source and joints.
    pub(super) fn with_feedthrough(&self, mut a: [f64; 12], f: &[f64; 6], fd: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        for j in 0..6 {
            if f[j] != 0.0 {
                for r in 0..12 {
                    a[r] += self.acc_feed[j][r] * f[j];
                }
            }
            if fd[j] != 0.0 {
                for r in 0..12 {
                    a[r] += self.ru_v[j][r] * fd[j];
                }
            }
        }
        (std::array::from_fn(|i| a[i]), std::array::from_fn(|i| a[6 + i]))
    }

    /// The physical first-order state `x = T z` (docs/model.md §5:
    /// `[q_a; v_a; q_b]`) of the total modal state `z`.
    pub fn to_physical(&self, z: &[f64]) -> Vec<f64> {
        (&self.t_matrix * DVector::from_column_slice(z)).as_slice().to_vec()
    }

    /// The total modal state `z = T⁻¹ x` of the physical state `x`.
    pub fn from_physical(&self, x: &[f64]) -> Vec<f64> {
        (&self.t_inverse * DVector::from_column_slice(x)).as_slice().to_vec()
    }

    /// Scales of the modal coordinates (see `modal_nominals`).
    pub fn nominals(&self) -> &[f64] {
        &self.nominal
    }

    /// The diagonal of the source's mass matrix `[m, m, m, Jx, Jy, Jz]`.
    pub fn source_mass(&self) -> [f64; 6] {
        self.ms
    }

    /// `d²/dt²` of the internal excitation at `t`, `−a Ω² cos Ωt`.
    pub fn excitation_acceleration(&self, t: f64) -> [f64; 6] {
        match &self.excitation {
            Some(ex) => {
                let c = portable::cos(ex.phase(t));
                std::array::from_fn(|i| -ex.a[i] * ex.omega * ex.omega * c)
            }
            None => [0.0; 6],
        }
    }

    /// Limb stiffnesses, dampings and `S_iz` the rows combine with.
    pub fn limb_constants(&self) -> ([f64; 6], [f64; 6], [f64; 6]) {
        (self.k, self.c, self.d)
    }

    /// The mean power of the internal excitation's steady state, W (0
    /// without excitation).
    pub fn steady_power(&self) -> f64 {
        match &self.excitation {
            Some(ex) => 0.5 * (0..6).map(|i| (ex.Y[R_VS + i] * ex.a[i]).re).sum::<f64>(),
            None => 0.0,
        }
    }
}

impl Stepper {
    /// The total modal state `z = w − A_z⁻¹B_z u + Re(Z e^{jΩt})` now.
    pub fn total_state(&self, z: &mut [f64]) {
        let m = &self.model;
        let n = m.n;
        z[..n].copy_from_slice(&self.state.w);
        // column by column, skipping the inputs that are zero
        let (a, a2) = (m.AinvB.as_slice(), m.A2B.as_slice());
        for j in 0..6 {
            let (u, r) = (self.state.u[j], self.state.r[j]);
            if u != 0.0 || r != 0.0 {
                for ((zi, a), a2) in z[..n]
                    .iter_mut()
                    .zip(&a[j * n..(j + 1) * n])
                    .zip(&a2[j * n..(j + 1) * n])
                {
                    *zi -= a * u + a2 * r;
                }
            }
        }
        if let Some(ex) = &m.excitation {
            let rot = self.rot();
            for (zi, x) in z[..n].iter_mut().zip(ex.Z.iter()) {
                *zi += x.re * rot.re - x.im * rot.im;
            }
        }
    }

    /// Takes the total modal state `z`, held wrench `u` and the energies
    /// `[in, out, diss]` accumulated so far (the inverse of
    /// [`Stepper::total_state`] and [`Stepper::outputs`]'s energies).
    pub fn load_total_state(&mut self, z: &[f64], u: [f64; 6], energies: [f64; 3]) -> Result<(), Error> {
        let m = self.model.clone();
        if z.len() != m.n {
            return Err(Error::field(
                "state",
                format!("has {} modal states, this model {}", z.len(), m.n),
            ));
        }
        let rot = self.rot();
        for i in 0..m.n {
            let mut s = z[i];
            for j in 0..6 {
                s += m.AinvB[(i, j)] * u[j];
            }
            if let Some(ex) = &m.excitation {
                s -= (ex.Z[i] * rot).re;
            }
            self.state.w[i] = s;
        }
        self.state.u = u;
        self.state.r = [0.0; 6];
        self.open_segment();
        // right after a segment opens its telescoping terms vanish
        self.state.e_in = energies[0];
        self.state.e_out = energies[1];
        // E_diss carried over: the balance's constant for this model now
        self.state.diss_offset = energies[2] - energies[0] + energies[1] + self.stored_energy();
        Ok(())
    }
}
