//! Assembly of the [`TimeDomainModel`]: the realisation brought to real
//! modal form, its output rows, the Lyapunov form of the energy into the
//! foundation, the preload's energy and the excitation's steady state.

#![allow(non_snake_case)]

use super::*;

impl TimeDomainModel {
    /// Builds the modal form of the model's realisation, the Lyapunov matrix
    /// and the steady state of `excitation`.
    pub fn new(model: &Model, excitation: Option<CosineExcitation>) -> Result<Self, Error> {
        let real = Realisation::new(model)?;
        let n = real.n_states();
        let (blocks, T, Tinv) = crate::structured::modal_form(&real.A, &real.oscillators, real.undamped())?;
        let B6 = real.B.columns(0, 6).into_owned();
        let Bz = &Tinv * &B6;
        // output rows in physical state coordinates
        let mut Rx = DMatrix::zeros(ROWS, n);
        let mut Rux = DMatrix::zeros(ROWS, 6);
        let Vu6 = real.Vu.columns(0, 6).into_owned();
        Rx.rows_mut(R_VS, 6).copy_from(&real.Vx.rows(0, 6));
        Rux.rows_mut(R_VS, 6).copy_from(&Vu6.rows(0, 6));
        Rx.rows_mut(R_VC, 6).copy_from(&(&real.Wq * &real.Vx));
        Rux.rows_mut(R_VC, 6).copy_from(&(&real.Wq * &Vu6));
        Rx.rows_mut(R_E, 6).copy_from(&(&real.L * &real.Pq));
        Rx.rows_mut(R_ED, 6).copy_from(&(&real.L * &real.Vx));
        Rux.rows_mut(R_ED, 6).copy_from(&(&real.L * &Vu6));
        Rx.rows_mut(R_QS, 6).copy_from(&real.Pq.rows(0, 6));
        Rx.rows_mut(R_QC, 6).copy_from(&(&real.Wq * &real.Pq));
        let R = &Rx * &T;
        let preload = Preload::of(model);
        let geo = |i: usize, M: &DMatrix<f64>, j: usize| -> f64 {
            preload.as_ref().map_or(0.0, |p| p.force(i, 0.0, |r| M[(r, j)]))
        };
        // A_z⁻¹ B_z blockwise
        let AinvB = block_solve(&blocks, &Bz)?;
        let RAB = &R * &AinvB - &Rux;
        let A2B = block_solve(&blocks, &AinvB)?;
        let RA2B = &R * &A2B;
        let c: [f64; 6] = real.c;
        // F_C = D (k e + c ė) over the modal state, and p_out = F_C·v_C
        let RF = DMatrix::from_fn(6, n, |i, j| {
            real.d[i] * (real.k[i] * R[(R_E + i, j)] + c[i] * R[(R_ED + i, j)]) + geo(i, &R, j)
        });
        let Rvc = R.rows(R_VC, 6).into_owned();
        let Qo = RF.transpose() * &Rvc;
        let P_out = lyapunov(&blocks, &((&Qo + Qo.transpose()) * 0.5));
        let P_out = PackedSym::new(P_out.as_slice(), n);
        let ms: [f64; 6] = std::array::from_fn(|k| model.source.M[(k, k)]);
        let excitation = match excitation {
            Some(e) if e.amplitude.iter().any(|&x| x != 0.0) => {
                let omega = Model::omega(e.frequency_hz)?;
                let ba = &Bz * DVector::from_row_slice(&e.amplitude);
                let mut Z = DVector::<C64>::zeros(n);
                for b in &blocks {
                    match *b {
                        Block::Real { offset, sigma } => {
                            Z[offset] = C64::new(ba[offset], 0.0) / C64::new(-sigma, omega);
                        }
                        Block::Pair {
                            offset,
                            sigma,
                            omega: w,
                        } => {
                            // (jΩ I − A_b) Z_b = b: [[jΩ−σ, −w], [w, jΩ−σ]]
                            let p = C64::new(-sigma, omega);
                            let det = p * p + w * w;
                            let (b1, b2) = (ba[offset], ba[offset + 1]);
                            Z[offset] = (p * b1 + w * b2) / det;
                            Z[offset + 1] = (p * b2 - w * b1) / det;
                        }
                    }
                }
                if Z.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
                    return Err(Error::field(
                        "excitation.frequency",
                        "the excitation frequency hits an undamped pole",
                    ));
                }
                let Rc = R.map(|x| C64::new(x, 0.0));
                let yz = &Rc * &Z;
                let au = DVector::from_row_slice(&e.amplitude);
                let yu = &Rux * &au;
                let Y: [C64; ROWS] = std::array::from_fn(|r| yz[r] + yu[r]);
                let g_in = R.rows(R_VS, 6).transpose() * &au;
                let fc: [C64; 6] = std::array::from_fn(|i| {
                    real.d[i] * (real.k[i] * Y[R_E + i] + c[i] * Y[R_ED + i])
                        + preload
                            .as_ref()
                            .map_or(C64::new(0.0, 0.0), |p| p.force(i, C64::new(0.0, 0.0), |r| Y[r]))
                });
                let vc = DVector::from_fn(6, |i, _| Y[R_VC + i]);
                let g_out = RF.map(|x| C64::new(x, 0.0)).transpose() * vc
                    + Rvc.map(|x| C64::new(x, 0.0)).transpose() * DVector::from_row_slice(&fc);
                let av = (0..6).map(|i| Y[R_VS + i] * e.amplitude[i]).sum();
                let fv_h = (0..6).map(|i| fc[i] * Y[R_VC + i].conj()).sum();
                let fv_s = (0..6).map(|i| fc[i] * Y[R_VC + i]).sum();
                Some(Steady {
                    omega,
                    hz: e.frequency_hz,
                    a: e.amplitude,
                    Y,
                    Z,
                    g_in: DVector::from_iterator(n, g_in.iter().copied()),
                    g_out,
                    fc,
                    av,
                    fv_h,
                    fv_s,
                })
            }
            Some(e) => {
                Model::omega(e.frequency_hz)?;
                None
            }
            None => None,
        };
        let nominal = modal_nominals(&AinvB, excitation.as_ref().map(|e| &e.Z));
        // v_S, v_C, F_C = d (k e + c ė) and two zero rows over z, row-major
        // (ė = J_S v_S − D v_C follows from the first twelve)
        let prow = |r: usize, j: usize, M: &DMatrix<f64>| -> f64 {
            match r {
                0..=5 => M[(R_VS + r, j)],
                6..=11 => M[(R_VC + r - 6, j)],
                12..=17 => {
                    let i = r - 12;
                    real.d[i] * (real.k[i] * M[(R_E + i, j)] + c[i] * M[(R_ED + i, j)]) + geo(i, M, j)
                }
                _ => 0.0,
            }
        };
        let power_rows: Vec<f64> = (0..n)
            .flat_map(|j| (0..POWER_ROWS).map(move |r| (r, j)))
            .map(|(r, j)| prow(r, j, &R))
            .collect();
        let power_feed: Vec<f64> = (0..6)
            .flat_map(|j| (0..POWER_ROWS).map(move |r| (r, j)))
            .map(|(r, j)| prow(r, j, &Rux))
            .collect();
        let vxb = &real.Vx * &B6;
        let wvxb = &real.Wq * &vxb;
        let acc_feed: [[f64; 12]; 6] =
            std::array::from_fn(|j| std::array::from_fn(|r| if r < 6 { vxb[(r, j)] } else { wvxb[(r - 6, j)] }));
        // R_v A_z, block by block: a real pole scales its column, a pair
        // [[σ, ω], [−ω, σ]] mixes its two
        let mut RvA = vec![0.0; 12 * n];
        let rv = |j: usize, i: usize| if i < 6 { R[(R_VS + i, j)] } else { R[(R_VC + i - 6, j)] };
        for b in &blocks {
            match *b {
                Block::Real { offset, sigma } => {
                    for i in 0..12 {
                        RvA[offset * 12 + i] = sigma * rv(offset, i);
                    }
                }
                Block::Pair { offset, sigma, omega } => {
                    for i in 0..12 {
                        let (c1, c2) = (rv(offset, i), rv(offset + 1, i));
                        RvA[offset * 12 + i] = sigma * c1 - omega * c2;
                        RvA[(offset + 1) * 12 + i] = omega * c1 + sigma * c2;
                    }
                }
            }
        }
        let rva = |r: usize, x: &dyn Fn(usize) -> C64| -> C64 { (0..n).map(|j| x(j) * RvA[j * 12 + r]).sum() };
        let rva_ab = std::array::from_fn(|r| std::array::from_fn(|k| rva(r, &|j| AinvB[(j, k)].into()).re));
        let rva_a2b = std::array::from_fn(|r| std::array::from_fn(|k| rva(r, &|j| A2B[(j, k)].into()).re));
        let rva_z = std::array::from_fn(|r| {
            excitation
                .as_ref()
                .map_or(C64::new(0.0, 0.0), |ex: &Steady| rva(r, &|j| ex.Z[j]))
        });
        let az_blocks: Vec<[f64; 4]> = blocks
            .iter()
            .map(|b| match *b {
                Block::Real { sigma, .. } => [sigma, 0.0, 0.0, 0.0],
                Block::Pair { sigma, omega, .. } => [sigma, omega, -omega, sigma],
            })
            .collect();
        let az_tridiagonal = tridiagonal_of(&blocks, n, &az_blocks);
        let base = |r: usize| BASE[r / 6] + r % 6;
        let base_rows: Vec<f64> = (0..n)
            .flat_map(|j| (0..24).map(move |r| (r, j)))
            .map(|(r, j)| R[(base(r), j)])
            .collect();
        let base_ab = std::array::from_fn(|j| std::array::from_fn(|r| RAB[(base(r), j)]));
        let base_a2b = std::array::from_fn(|j| std::array::from_fn(|r| RA2B[(base(r), j)]));
        let base_feed = std::array::from_fn(|j| std::array::from_fn(|r| Rux[(base(r), j)]));
        let y_of = |r: usize| excitation.as_ref().map_or(C64::new(0.0, 0.0), |ex| ex.Y[base(r)]);
        let base_y = [std::array::from_fn(|r| y_of(r).re), std::array::from_fn(|r| y_of(r).im)];
        let js_cols = std::array::from_fn(|k| std::array::from_fn(|i| model.J_S[(i, k)]));
        let ru_v =
            std::array::from_fn(|j| std::array::from_fn(|r| Rux[(if r < 6 { R_VS + r } else { R_VC + r - 6 }, j)]));
        let fu = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                real.d[i] * (real.k[i] * -RAB[(R_E + i, j)] + c[i] * -RAB[(R_ED + i, j)])
                    + preload.as_ref().map_or(0.0, |p| p.force(i, 0.0, |r| -RAB[(r, j)]))
            })
        });
        Ok(TimeDomainModel {
            az_tridiagonal,
            base_rows: Aligned::from_slice(&base_rows),
            base_ab,
            base_a2b,
            base_feed,
            base_y,
            js_cols,
            fu,
            ru_v,
            rva_ab,
            rva_a2b,
            rva_z,
            n,
            blocks,
            AinvB,
            R,
            RAB,
            A2B,
            RA2B,
            P_out,
            k: real.k,
            c,
            d: real.d,
            ms,
            preload,
            nominal,
            excitation,
            t_matrix: T,
            t_inverse: Tinv,
            Bz,
            power_rows: Aligned::from_slice(&power_rows),
            power_feed,
            acc_feed,
            kernels: Kernels::detect(),
        })
    }

    /// Number of first-order states.
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// The modal blocks.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// `T` of `x = T z` (physical first-order state from modal state).
    pub fn modal_basis(&self) -> &DMatrix<f64> {
        &self.t_matrix
    }

    pub(super) fn coefficients(&self, h: f64) -> Coefficients {
        let e = tridiagonal_of(&self.blocks, self.n, &block_exponentials(&self.blocks, h));
        let mut c_in = DVector::<C64>::zeros(self.n);
        let mut c_out = DVector::<C64>::zeros(self.n);
        let om = self.excitation.as_ref().map(|s| s.omega).unwrap_or(0.0);
        for b in &self.blocks {
            match *b {
                Block::Real { offset, sigma } => {
                    if let Some(s) = &self.excitation {
                        let k = phi1(C64::new(sigma, om), h);
                        c_in[offset] = k * s.g_in[offset];
                        c_out[offset] = k * s.g_out[offset];
                    }
                }
                Block::Pair { offset, sigma, omega } => {
                    if let Some(s) = &self.excitation {
                        // K = cI·I + cJ·J, J = [[0, 1], [−1, 0]]
                        let ip = phi1(C64::new(sigma, om + omega), h);
                        let im = phi1(C64::new(sigma, om - omega), h);
                        let ci = 0.5 * (ip + im);
                        let cj = (ip - im) / C64::new(0.0, 2.0);
                        // row vector g times K: [g1, g2] [[ci, cj], [−cj, ci]]
                        let (g1, g2) = (s.g_in[offset], s.g_in[offset + 1]);
                        c_in[offset] = g1 * ci - g2 * cj;
                        c_in[offset + 1] = g1 * cj + g2 * ci;
                        let (o1, o2) = (s.g_out[offset], s.g_out[offset + 1]);
                        c_out[offset] = o1 * ci - o2 * cj;
                        c_out[offset + 1] = o1 * cj + o2 * ci;
                    }
                }
            }
        }
        let i1 = self
            .blocks
            .iter()
            .map(|b| match *b {
                Block::Real { sigma, .. } => [phi1(C64::new(sigma, 0.0), h).re, 0.0, 0.0, 0.0],
                Block::Pair { sigma, omega, .. } => {
                    // e^{A_b τ} = e^{στ} [[cos ωτ, sin ωτ], [−sin ωτ, cos ωτ]]
                    let p = phi1(C64::new(sigma, omega), h);
                    [p.re, p.im, -p.im, p.re]
                }
            })
            .collect();
        let c_io: Vec<f64> = (0..self.n)
            .flat_map(|i| [c_in[i].re, c_in[i].im, c_out[i].re, c_out[i].im])
            .collect();
        Coefficients {
            h,
            e,
            c_io: Aligned::from_slice(&c_io),
            i1,
            used: 0,
        }
    }

    /// `wᵀ P_out w`, the Lyapunov form of the power into the foundation, in
    /// one pass over the upper triangle (allocation-free).
    pub(super) fn quad_out(&self, w: &[f64]) -> f64 {
        self.kernels.quad(&self.P_out, w)
    }

    /// Joint forces of the held input alone (the static load), `F_u`.
    pub(super) fn static_joint_force(&self, u: &[f64; 6]) -> [f64; 6] {
        if *u == [0.0; 6] {
            return [0.0; 6];
        }
        std::array::from_fn(|i| (0..6).map(|j| self.fu[i][j] * u[j]).sum())
    }

    /// `F_C,i = S_iz (k_i e_i + c_i ė_i)` (+ the preload's share) of rows
    /// read by `row`.
    pub(super) fn joint_force_of(&self, i: usize, row: impl Fn(usize) -> f64) -> f64 {
        self.d[i] * (self.k[i] * row(R_E + i) + self.c[i] * row(R_ED + i))
            + self.preload.as_ref().map_or(0.0, |p| p.force(i, 0.0, &row))
    }

    /// `F_C,i` at rows `y`.
    pub(crate) fn joint_force_at(&self, i: usize, y: &[f64]) -> f64 {
        self.joint_force_of(i, |r| y[r])
    }

    /// `½ xᵀ K_g x`, the preload stiffness's energy at rows `y` (0 without).
    pub(crate) fn preload_energy(&self, y: &[f64; ROWS]) -> f64 {
        self.preload.as_ref().map_or(0.0, |p| p.energy(y))
    }

    /// `xᵀ K_g dx`, the change of [`Self::preload_energy`] for a change `dy`
    /// of the rows at `y`.
    pub(crate) fn preload_energy_change(&self, y: &[f64; ROWS], dy: &[f64; ROWS]) -> f64 {
        self.preload.as_ref().map_or(0.0, |p| {
            let x = |v: &[f64; ROWS], j: usize| if j < 6 { v[R_QS + j] } else { v[R_QC + j - 6] };
            let mut e = 0.0;
            for a in 0..12 {
                for b in 0..12 {
                    e += x(y, a) * p.kg[a][b] * x(dy, b);
                }
            }
            e
        })
    }

    /// Whether the model has the preload stiffness.
    pub fn has_preload(&self) -> bool {
        self.preload.is_some()
    }

    /// All output rows at modal deviation `w`, held input `u` and steady
    /// phasor `rot = e^{jΩt}`.
    pub(super) fn rows(&self, w: &[f64], u: &[f64; 6], rate: &[f64; 6], rot: C64, out: &mut [f64; ROWS]) {
        let mut b = [0.0; 24];
        self.kernels.rows(self.base_rows.as_slice(), w, &mut b);
        self.held_parts(&mut b, u, rate, rot);
        self.derive_rows(&b, out);
    }

    /// The rows and the accelerations' modal part `R_v A_z z` at modal
    /// deviation `w` (as [`Self::rows`]), in one pass over the rows.
    pub(super) fn rows_and_rates(
        &self,
        w: &[f64],
        u: &[f64; 6],
        rate: &[f64; 6],
        rot: C64,
        out: &mut [f64; ROWS],
    ) -> [f64; 12] {
        let (mut b, mut a) = ([0.0; 24], [0.0; 12]);
        self.kernels
            .rows_and_rates(self.base_rows.as_slice(), &self.az_tridiagonal, w, &mut b, &mut a);
        self.held_parts(&mut b, u, rate, rot);
        self.derive_rows(&b, out);
        // z = w − A_z⁻¹B_z u − A_z⁻²B_z r + Re(Z e^{jΩt})
        if u.iter().chain(rate).any(|&x| x != 0.0) {
            for (i, ai) in a.iter_mut().enumerate() {
                for j in 0..6 {
                    *ai -= self.rva_ab[i][j] * u[j] + self.rva_a2b[i][j] * rate[j];
                }
            }
        }
        if self.excitation.is_some() {
            for (ai, x) in a.iter_mut().zip(&self.rva_z) {
                *ai += x.re * rot.re - x.im * rot.im;
            }
        }
        a
    }

    /// The base rows' parts of the held input `u`, its rate and the steady
    /// state (`− RAB u − RA2B r + Re(Y e^{jΩt})`) added to `b`.
    pub(super) fn held_parts(&self, b: &mut [f64; 24], u: &[f64; 6], rate: &[f64; 6], rot: C64) {
        for j in 0..6 {
            if u[j] != 0.0 {
                for r in 0..24 {
                    b[r] -= self.base_ab[j][r] * u[j];
                }
            }
            if rate[j] != 0.0 {
                for r in 0..24 {
                    b[r] -= self.base_a2b[j][r] * rate[j];
                }
            }
        }
        if self.excitation.is_some() {
            let [re, im] = &self.base_y;
            for r in 0..24 {
                b[r] += re[r] * rot.re - im[r] * rot.im;
            }
        }
    }

    /// All rows from the base rows `b` (v_S, v_C, q_S, q_C): the
    /// elongations `e = J_S q_S − D q_C` and their rates
    /// `ė = J_S v_S − D v_C` (docs/model.md §5; `J_S`, the limbs' lines about
    /// c, of Eq. 22).
    pub(super) fn derive_rows(&self, b: &[f64; 24], out: &mut [f64; ROWS]) {
        for (k, &r0) in BASE.iter().enumerate() {
            out[r0..r0 + 6].copy_from_slice(&b[6 * k..6 * k + 6]);
        }
        // each limb's sum over k in order, the limbs side by side
        let (mut e, mut ed) = ([0.0f64; 6], [0.0f64; 6]);
        for (k, col) in self.js_cols.iter().enumerate() {
            for i in 0..6 {
                e[i] += col[i] * b[12 + k];
                ed[i] += col[i] * b[k];
            }
        }
        for i in 0..6 {
            out[R_E + i] = e[i] - self.d[i] * b[18 + i];
            out[R_ED + i] = ed[i] - self.d[i] * b[6 + i];
        }
    }

    pub(super) fn stored_energy(&self, y: &[f64; ROWS]) -> f64 {
        (0..6)
            .map(|i| 0.5 * self.ms[i] * y[R_VS + i] * y[R_VS + i] + 0.5 * self.k[i] * y[R_E + i] * y[R_E + i])
            .sum::<f64>()
            + self.preload_energy(y)
    }
}

/// The scale of each modal coordinate: the largest of its static response
/// to a unit input and its steady amplitude under the internal excitation
/// (1 where both vanish), for an integrator's absolute tolerances.
fn modal_nominals(AinvB: &DMatrix<f64>, steady: Option<&DVector<C64>>) -> Vec<f64> {
    (0..AinvB.nrows())
        .map(|i| {
            let mut s = AinvB.row(i).iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if let Some(Z) = steady {
                s = s.max(portable::norm(Z[i]));
            }
            if s > 0.0 && s.is_finite() { s } else { 1.0 }
        })
        .collect()
}
