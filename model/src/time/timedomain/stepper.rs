//! The [`Stepper`]: exact steps under held and ramped inputs, the reads of
//! the outputs at an instant, and the exact energies.

#![allow(non_snake_case)]

use super::*;

impl Stepper {
    /// Starts at time `t0` with held input `u`: at rest at the unloaded
    /// equilibrium, or (`steady`) on the excitation's periodic steady state.
    ///
    /// The paper's 120 Hz case in the time domain, started on its steady
    /// state: the exact steps stay on the mobility model's amplitudes.
    ///
    /// ```
    /// use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
    /// use isolator_model::{IsolatorConfig, Model};
    /// use std::sync::Arc;
    ///
    /// let model = Model::new(&IsolatorConfig::paper())?;
    /// let a = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
    /// let exc = CosineExcitation { frequency_hz: 120.0, amplitude: a };
    /// let td = Arc::new(TimeDomainModel::new(&model, Some(exc))?);
    /// let mut s = Stepper::new(td, 0.0, [0.0; 6], true);
    /// for _ in 0..250 {
    ///     s.step(1.0 / (120.0 * 25.0)); // ten whole periods
    /// }
    /// // over whole periods the mean input power is the harmonic P_in (Eq. 38)
    /// let r = model.solve(120.0, &nalgebra::Vector6::from_fn(|k, _| isolator_model::C64::new(a[k], 0.0)))?;
    /// let t = s.time();
    /// assert!((s.outputs().energy_in / t - r.power_in).abs() < 1e-6 * r.power_in);
    /// # Ok::<(), isolator_model::Error>(())
    /// ```
    pub fn new(model: std::sync::Arc<TimeDomainModel>, t0: f64, u: [f64; 6], steady: bool) -> Self {
        let n = model.n;
        let mut w = DVector::<f64>::zeros(n);
        if let (Some(s), false) = (&model.excitation, steady) {
            let rot = portable::cis(s.phase(t0));
            for i in 0..n {
                w[i] = -(s.Z[i] * rot).re;
            }
        }
        let uv = DVector::from_row_slice(&u);
        w += &model.AinvB * &uv;
        let cache = (0..CACHE_SLOTS)
            .map(|_| Coefficients {
                h: f64::NAN,
                e: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
                c_io: Aligned::from_slice(&vec![0.0; 4 * n]),
                i1: vec![[0.0; 4]; model.blocks.len()],
                used: 0,
            })
            .collect();
        let mut s = Stepper {
            state: StepperState {
                t: t0,
                t0,
                w: w.as_slice().to_vec(),
                u,
                r: [0.0; 6],
                e_in: 0.0,
                diss_offset: 0.0,
                e_out: 0.0,
                vo_mark: 0.0,
                qc_mark: [0.0; 6],
                qs_mark: [0.0; 6],
                stored0: 0.0,
            },
            scratch: vec![0.0; model.n],
            mean: vec![0.0; model.n],
            model,
            cache,
            clock: 0,
            rot_memo: (f64::NAN, C64::new(1.0, 0.0)),
        };
        s.open_segment();
        s.state.stored0 = s.stored_energy();
        // E_diss = 0 at the start
        s.state.diss_offset = s.state.stored0;
        s
    }

    /// The model it steps.
    pub fn model(&self) -> &std::sync::Arc<TimeDomainModel> {
        &self.model
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.state.t
    }

    /// Sets the current time to `t` without changing the state (an
    /// importer's communication point; the excitation's phase is computed
    /// from the time, never accumulated).
    pub fn set_time(&mut self, t: f64) {
        self.state.t = t;
    }

    /// The external wrench now.
    pub fn input(&self) -> [f64; 6] {
        self.state.u
    }

    /// Its rate (first-order hold; 0 when held).
    pub fn rate(&self) -> [f64; 6] {
        self.state.r
    }

    /// A copy of the state (FMU get state).
    pub fn state(&self) -> &StepperState {
        &self.state
    }

    /// Restores a state taken from a stepper of the same model.
    pub fn set_state(&mut self, s: &StepperState) -> Result<(), Error> {
        if s.w.len() != self.model.n {
            return Err(Error::field(
                "state",
                format!("has {} modal states, this model {}", s.w.len(), self.model.n),
            ));
        }
        self.state.clone_from(s);
        Ok(())
    }

    pub(super) fn rot(&self) -> C64 {
        match &self.model.excitation {
            Some(_) if self.rot_memo.0 == self.state.t => self.rot_memo.1,
            Some(s) => portable::cis(s.phase(self.state.t)),
            None => C64::new(1.0, 0.0),
        }
    }

    /// The energies `[in, out, diss]` now, given the output rows now
    /// ([`Stepper::rows`]): what [`Stepper::outputs`] gives, without
    /// computing the rows twice.
    pub fn energies_at(&self, rows: &[f64; ROWS]) -> [f64; 3] {
        let (e_in, e_out) = self.open_segment_terms(rows);
        let (e_in, e_out) = (self.state.e_in + e_in, self.state.e_out + e_out);
        [e_in, e_out, self.dissipation(e_in, e_out, rows)]
    }

    /// `E_diss = E_in − E_out − S + K` ([`StepperState::diss_offset`]) for
    /// the energies in and out and the rows now.
    pub(super) fn dissipation(&self, e_in: f64, e_out: f64, rows: &[f64; ROWS]) -> f64 {
        e_in - e_out - self.model.stored_energy(rows) + self.state.diss_offset
    }

    /// The output rows now (v_S, v_C, e, ė, q_S, q_C; see
    /// [`ROW_OFFSETS`]) for the held input.
    pub fn rows(&self) -> [f64; ROWS] {
        self.current_rows()
    }

    /// [`Stepper::rows`] into `out`.
    pub fn rows_into(&self, out: &mut [f64; ROWS]) {
        self.model
            .rows(&self.state.w, &self.state.u, &self.state.r, self.rot(), out);
    }

    pub(super) fn current_rows(&self) -> [f64; ROWS] {
        let mut y = [0.0; ROWS];
        self.model
            .rows(&self.state.w, &self.state.u, &self.state.r, self.rot(), &mut y);
        y
    }

    pub(super) fn stored_energy(&self) -> f64 {
        self.model.stored_energy(&self.current_rows())
    }

    pub(super) fn open_segment(&mut self) {
        self.state.vo_mark = self.model.quad_out(&self.state.w);
        let y = self.current_rows();
        self.state.qs_mark = std::array::from_fn(|i| y[R_QS + i]);
        self.state.qc_mark = std::array::from_fn(|i| y[R_QC + i]);
    }

    pub(super) fn close_segment(&mut self) {
        let (e_in, e_out) = self.open_segment_terms(&self.current_rows());
        self.state.e_in += e_in;
        self.state.e_out += e_out;
    }

    /// The telescoping energy terms of the open segment (constant input):
    /// `u·Δq_S` into the source, `V_out(w_start) − V_out(w) + F_u·Δq_C`
    /// into the foundation.
    pub(super) fn open_segment_terms(&self, y: &[f64; ROWS]) -> (f64, f64) {
        let m = &self.model;
        let st = &self.state;
        let fu = m.static_joint_force(&st.u);
        let mut e_in = 0.0;
        let mut e_out = st.vo_mark - m.quad_out(&st.w);
        for i in 0..6 {
            e_in += st.u[i] * (y[R_QS + i] - st.qs_mark[i]);
            e_out += fu[i] * (y[R_QC + i] - st.qc_mark[i]);
        }
        (e_in, e_out)
    }

    /// Changes the held external wrench from now on (its rate to 0).
    pub fn set_input(&mut self, u: [f64; 6]) {
        self.set_input_rate(u, [0.0; 6]);
    }

    /// Changes the external wrench from now on to `u + r τ` (first-order
    /// hold: `r` stays until set again): the modal deviation shifts by
    /// `A_z⁻¹B_z Δu + A_z⁻²B_z Δr`, the particular solution of the ramp
    /// being `−A_z⁻¹B_z u(τ) − A_z⁻²B_z r`.
    pub fn set_input_rate(&mut self, u: [f64; 6], r: [f64; 6]) {
        if u == self.state.u && r == self.state.r {
            return;
        }
        self.close_segment();
        for i in 0..self.model.n {
            let mut s = 0.0;
            for j in 0..6 {
                s += self.model.AinvB[(i, j)] * (u[j] - self.state.u[j])
                    + self.model.A2B[(i, j)] * (r[j] - self.state.r[j]);
            }
            self.state.w[i] += s;
        }
        self.state.u = u;
        self.state.r = r;
        self.open_segment();
    }

    pub(super) fn slot(&mut self, h: f64) -> usize {
        self.clock += 1;
        if let Some(k) = self.cache.iter().position(|c| c.h == h) {
            self.cache[k].used = self.clock;
            return k;
        }
        let k = (0..CACHE_SLOTS).min_by_key(|&k| self.cache[k].used).expect("slots");
        let fresh = self.model.coefficients(h);
        let slot = &mut self.cache[k];
        slot.h = fresh.h;
        for (to, from) in slot.e.iter_mut().zip(&fresh.e) {
            to.copy_from_slice(from);
        }
        slot.c_io.as_mut_slice().copy_from_slice(fresh.c_io.as_slice());
        slot.i1.copy_from_slice(&fresh.i1);
        slot.used = self.clock;
        k
    }

    /// Advances by `h > 0` seconds under the held input, exactly.
    /// Allocation-free for a step size among the last four used.
    pub fn step(&mut self, h: f64) {
        debug_assert!(h > 0.0);
        let k = self.slot(h);
        let ramp = self.state.r != [0.0; 6];
        if ramp {
            // the step is a segment of its own: the telescoping terms hold
            // for a constant input, and the input changes over the step
            self.close_segment();
            self.open_segment();
            self.ramp_terms(k, h);
        }
        let memo = self.rot_memo;
        let c = &self.cache[k];
        let st = &mut self.state;
        if let Some(ex) = &self.model.excitation {
            // cross terms against the transient, with the phase of the step start
            let rot = if memo.0 == st.t {
                memo.1
            } else {
                portable::cis(ex.phase(st.t))
            };
            let [ci_re, ci_im, co_re, co_im] = self.model.kernels.dot4(c.c_io.as_slice(), &st.w);
            let (ci, co) = (C64::new(ci_re, ci_im), C64::new(co_re, co_im));
            st.e_in += (rot * ci).re;
            st.e_out += (rot * co).re;
            // steady × steady, analytic: ∫ Re(A e^{jΩt}) Re(B e^{jΩt}) dt
            let t1 = st.t + h;
            let two = 2.0 * ex.omega;
            // e^{2jΩt} at both ends as the squares of e^{jΩt}: one sine and
            // cosine fewer per step
            let rot1 = portable::cis(ex.phase(t1));
            self.rot_memo = (t1, rot1);
            let osc = (rot1 * rot1 - rot * rot) / C64::new(0.0, two);
            // a cos Ωt · Re(V e^{jΩt}) = ½Re(aV) + ½Re(aV e^{2jΩt})
            st.e_in += 0.5 * ex.av.re * h + 0.5 * (ex.av * osc).re;
            st.e_out += 0.5 * ex.fv_h.re * h + 0.5 * (ex.fv_s * osc).re;
        }
        // w ← e^{A_z h} w (a tridiagonal product into the spare vector, which
        // then becomes w); what has decayed below DECAYED becomes 0
        self.model.kernels.tridiagonal(&c.e, &st.w, &mut self.scratch);
        for x in self.scratch.iter_mut() {
            *x = if x.abs() < DECAYED { 0.0 } else { *x };
        }
        std::mem::swap(&mut st.w, &mut self.scratch);
        st.t += h;
        if ramp {
            for j in 0..6 {
                st.u[j] += st.r[j] * h;
            }
        }
    }

    /// The energy terms a ramping input adds over a step of `h` from now
    /// (the segment just opened): with `u(τ) = u + r τ` the state is
    /// `z = w − A⁻¹B u(τ) − A⁻²B r + Re(Z e^{jΩt})`, so every row gains the
    /// constant `−RA2B r` (a velocity, an elongation rate, a force offset:
    /// `v_r`, `ė_r`, `F_r`), and `∫ u(τ)·q̇_S = u(h)·Δq_S + h r·q_S(0) −
    /// r·∫q_S` (the same with the static joint force for `q_C`). What is
    /// not the held-input terms of [`Stepper::step`] is added here, exactly:
    /// terms linear in `w` through `∫₀ʰ e^{A_z τ} dτ`, the rest analytic.
    pub(super) fn ramp_terms(&mut self, k: usize, h: f64) {
        let m = self.model.clone();
        let c = &self.cache[k];
        let st = &mut self.state;
        let r = st.r;
        // pw = ∫₀ʰ w(τ) dτ = (∫ e^{A_z τ}) w(0), block by block
        for (b, i1) in m.blocks.iter().zip(&c.i1) {
            match *b {
                Block::Real { offset, .. } => self.scratch[offset] = i1[0] * st.w[offset],
                Block::Pair { offset, .. } => {
                    let (w1, w2) = (st.w[offset], st.w[offset + 1]);
                    self.scratch[offset] = i1[0] * w1 + i1[1] * w2;
                    self.scratch[offset + 1] = i1[2] * w1 + i1[3] * w2;
                }
            }
        }
        let pw = &self.scratch;
        let row = |r0: usize, i: usize| -> f64 {
            let rs = m.R.as_slice();
            (0..m.n).map(|j| rs[j * ROWS + r0 + i] * pw[j]).sum()
        };
        // the constant offsets of the ramp, −RA2B r
        let off = |r0: usize, i: usize| -> f64 { -(0..6).map(|j| m.RA2B[(r0 + i, j)] * r[j]).sum::<f64>() };
        let v_r: [f64; 6] = std::array::from_fn(|i| off(R_VS, i));
        let vc_r: [f64; 6] = std::array::from_fn(|i| off(R_VC, i));
        let f_r: [f64; 6] = std::array::from_fn(|i| m.joint_force_of(i, |r0| off(r0, 0)));
        let fu_rate = m.static_joint_force(&r);
        // ∫ of the steady phasors over the step: Re(X e^{jΩt} φ₁(jΩ, h))
        let steady = m
            .excitation
            .as_ref()
            .map(|ex| (ex, portable::cis(ex.phase(st.t)) * phi1(C64::new(0.0, ex.omega), h)));
        let int_steady = |x: C64| steady.map(|(_, p)| (x * p).re).unwrap_or(0.0);
        let mut e_in = 0.0;
        let mut e_out = 0.0;
        // ∫ u(τ) dτ over the step
        let iu: [f64; 6] = std::array::from_fn(|j| st.u[j] * h + 0.5 * r[j] * h * h);
        for i in 0..6 {
            // ∫ q_S and ∫ q_C over the step
            let mut int_qs = row(R_QS, i);
            let mut int_qc = row(R_QC, i);
            for j in 0..6 {
                int_qs -= m.RAB[(R_QS + i, j)] * iu[j] + m.RA2B[(R_QS + i, j)] * r[j] * h;
                int_qc -= m.RAB[(R_QC + i, j)] * iu[j] + m.RA2B[(R_QC + i, j)] * r[j] * h;
            }
            if let Some((ex, _)) = steady {
                int_qs += int_steady(ex.Y[R_QS + i]);
                int_qc += int_steady(ex.Y[R_QC + i]);
            }
            e_in += h * r[i] * st.qs_mark[i] - r[i] * int_qs;
            e_out += h * fu_rate[i] * st.qc_mark[i] - fu_rate[i] * int_qc;
            // F_r·v_w + F_w·v_r + F_r·v_r
            let fw: f64 = {
                let rf = |j: usize| m.joint_force_of(i, |r0| m.R[(r0, j)]);
                (0..m.n).map(|j| rf(j) * pw[j]).sum()
            };
            e_out += f_r[i] * row(R_VC, i) + vc_r[i] * fw + f_r[i] * vc_r[i] * h;
            if let Some((ex, _)) = steady {
                e_in += ex.a[i] * v_r[i] * int_steady(C64::new(1.0, 0.0));
                e_out += f_r[i] * int_steady(ex.Y[R_VC + i]) + vc_r[i] * int_steady(ex.fc[i]);
            }
        }
        st.e_in += e_in;
        st.e_out += e_out;
    }

    /// Energy stored in the source and the limbs since the start,
    /// `Δ(½ v_Sᵀ M_S v_S + ½ Σ k_i e_i²)` (`+ ½ xᵀ K_g x` with the preload
    /// stiffness): by the power balance of source and
    /// limbs it equals energy.in − energy.out − energy.diss.
    pub fn stored_energy_gain(&self) -> f64 {
        self.stored_energy() - self.state.stored0
    }

    /// Sensor values at the current time (allocation-free): the
    /// accelerations of [`Stepper::accelerations_now`] under the held input
    /// and the internal excitation.
    pub fn sample(&self) -> Sample {
        let m = &self.model;
        let (f, rate) = self.excitation_now(&self.state.u);
        let mut y = [0.0; ROWS];
        let mut s = Sample::default();
        (s.source_acceleration, s.joint_acceleration) = self.rows_and_accelerations(&f, &rate, &mut y);
        for i in 0..6 {
            s.source_velocity[i] = y[R_VS + i];
            s.joint_velocity[i] = y[R_VC + i];
            s.joint_force[i] = m.joint_force_at(i, &y);
        }
        s
    }

    /// Advances by `h > 0` seconds as [`Stepper::step`] and returns what
    /// sensors that average over the step see (allocation-free for a step
    /// size among the last four used): the mean velocities and forces over
    /// it and the mean accelerations, `Δv / h` — all exact, however fast
    /// the model's poles (no quadrature). The modal deviation obeys
    /// `ẇ = A_z w` under held and ramped inputs alike, so its mean is
    /// `(∫₀ʰ e^{A_z τ} dτ) w₀ / h`, and the rows, linear in `w`, the input
    /// and the steady phasor, take the means of all three.
    pub fn step_mean(&mut self, h: f64) -> Sample {
        debug_assert!(h > 0.0);
        let k = self.slot(h);
        let m = self.model.clone();
        let c = &self.cache[k];
        let w = &self.state.w;
        for (b, i1) in m.blocks.iter().zip(&c.i1) {
            match *b {
                Block::Real { offset, .. } => self.mean[offset] = i1[0] * w[offset] / h,
                Block::Pair { offset, .. } => {
                    let (w1, w2) = (w[offset], w[offset + 1]);
                    self.mean[offset] = (i1[0] * w1 + i1[1] * w2) / h;
                    self.mean[offset + 1] = (i1[2] * w1 + i1[3] * w2) / h;
                }
            }
        }
        let rot = match &m.excitation {
            Some(ex) => self.rot() * phi1(C64::new(0.0, ex.omega), h) / h,
            None => C64::new(1.0, 0.0),
        };
        let r = self.state.r;
        let u: [f64; 6] = std::array::from_fn(|j| self.state.u[j] + 0.5 * r[j] * h);
        let before = self.sample();
        let mut y = [0.0; ROWS];
        m.rows(&self.mean, &u, &r, rot, &mut y);
        self.step(h);
        let after = self.sample();
        let mut s = Sample::default();
        for i in 0..6 {
            s.source_velocity[i] = y[R_VS + i];
            s.joint_velocity[i] = y[R_VC + i];
            s.joint_force[i] = m.joint_force_at(i, &y);
            s.source_acceleration[i] = (after.source_velocity[i] - before.source_velocity[i]) / h;
            s.joint_acceleration[i] = (after.joint_velocity[i] - before.joint_velocity[i]) / h;
        }
        s
    }

    /// [`TimeDomainModel::accelerations`] of the total state now, for the
    /// total wrench `f` acting now and its rate `fd`, from the modal
    /// deviation directly: `R_v A_z z = R_v A_z w − R_v A_z (A_z⁻¹B_z u +
    /// A_z⁻²B_z r) + Re(R_v A_z Z e^{jΩt})` (allocation-free; no z formed).
    pub fn accelerations_now(&self, f: &[f64; 6], fd: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        self.rows_and_accelerations(f, fd, &mut [0.0; ROWS])
    }

    /// The total wrench `u + a cos Ωt` for the held input `u` and the
    /// excitation's rate `−a Ω sin Ωt`, now: [`TimeDomainModel::total_wrench`]
    /// and [`TimeDomainModel::excitation_rate`] at the stepper's time, from
    /// the `e^{jΩt}` the last step ended on (one sine and cosine fewer).
    pub fn excitation_now(&self, u: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        match &self.model.excitation {
            Some(ex) => {
                let rot = self.rot();
                (
                    std::array::from_fn(|i| u[i] + ex.a[i] * rot.re),
                    std::array::from_fn(|i| -ex.a[i] * ex.omega * rot.im),
                )
            }
            None => (*u, [0.0; 6]),
        }
    }

    /// The output rows now into `rows` ([`Stepper::rows`]) and the
    /// accelerations ([`Stepper::accelerations_now`]), in one pass over the
    /// rows.
    pub fn rows_and_accelerations(&self, f: &[f64; 6], fd: &[f64; 6], rows: &mut [f64; ROWS]) -> ([f64; 6], [f64; 6]) {
        let m = &self.model;
        let a = m.rows_and_rates(&self.state.w, &self.state.u, &self.state.r, self.rot(), rows);
        m.with_feedthrough(a, f, fd)
    }

    /// The outputs at the current time (computed on demand, allocation-free).
    pub fn outputs(&self) -> Outputs {
        self.outputs_with(true)
    }

    /// The outputs, with the energies only if `energies` (they are most of
    /// the cost: a quadratic form of the modal state); without, the
    /// energy fields are NaN.
    pub fn outputs_with(&self, energies: bool) -> Outputs {
        let rot = self.rot();
        let m = &self.model;
        let y = self.current_rows();
        let mut o = Outputs::default();
        for i in 0..6 {
            o.source_velocity[i] = y[R_VS + i];
            o.joint_velocity[i] = y[R_VC + i];
            o.axial_force[i] = m.k[i] * y[R_E + i] + m.c[i] * y[R_ED + i];
            o.joint_force[i] = m.joint_force_at(i, &y);
        }
        let fs: [f64; 6] = match &m.excitation {
            Some(ex) => std::array::from_fn(|i| self.state.u[i] + ex.a[i] * rot.re),
            None => self.state.u,
        };
        o.power_in = (0..6).map(|i| fs[i] * o.source_velocity[i]).sum();
        o.power_out = (0..6).map(|i| o.joint_force[i] * o.joint_velocity[i]).sum();
        o.power_dissipated = (0..6).map(|i| m.c[i] * y[R_ED + i] * y[R_ED + i]).sum();
        if !energies {
            o.energy_in = f64::NAN;
            o.energy_dissipated = f64::NAN;
            o.energy_out = f64::NAN;
            return o;
        }
        // the open segment's telescoping terms, closed virtually
        let (e_in, e_out) = self.open_segment_terms(&y);
        o.energy_in = self.state.e_in + e_in;
        o.energy_out = self.state.e_out + e_out;
        o.energy_dissipated = self.dissipation(o.energy_in, o.energy_out, &y);
        o
    }
}
