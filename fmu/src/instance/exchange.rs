//! Model exchange: time, continuous states, derivatives, nominals and
//! the exact directional derivatives (FMI 2.0 §3.2, FMI 3.0 §3.2).

use super::*;

impl Instance {
    /// The continuous states now.
    pub(super) fn state_vector(&mut self, function: &str) -> Result<Vec<f64>, FmiError> {
        self.vector(function, |d, u, x| d.states(u, x))
    }

    /// The state derivatives now.
    pub(super) fn derivative_vector(&mut self, function: &str) -> Result<Vec<f64>, FmiError> {
        self.vector(function, |d, u, dx| d.derivatives(u, dx))
    }

    /// fmi2GetDirectionalDerivative: `δ(unknowns) = J δ(knowns)` at the
    /// current point, exact. Knowns are inputs and continuous states;
    /// unknowns are outputs, state derivatives and states.
    pub fn directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        dv_known: &[f64],
    ) -> Result<Vec<f64>, FmiError> {
        let function = self.says(Call::GetDirectionalDerivative);
        let n = self.n_states;
        let mut dx = vec![0.0; n];
        let mut du = vec![0.0; self.inputs.len()];
        for (vr, d) in known.iter().zip(dv_known) {
            let v = self.var(function, *vr, Kind::Real)?;
            if !d.is_finite() {
                return Err(FmiError::error(format!(
                    "{function}: the seed of {} = {d}: must be finite",
                    v.name
                )));
            }
            match (v.slot, v.state) {
                (Slot::Input(k), _) => du[k] += d,
                (_, Some(k)) => dx[k] += d,
                _ => {
                    return Err(FmiError::error(format!(
                        "{function}: {} is not a known of this FMU (knowns are the inputs and the continuous states)",
                        v.name
                    )));
                }
            }
        }
        for vr in unknown {
            let v = self.var(function, *vr, Kind::Real)?;
            if !matches!(v.slot, Slot::Output(_) | Slot::Derivative(_) | Slot::State(_)) {
                return Err(FmiError::error(format!(
                    "{function}: {} is not an unknown of this FMU (unknowns are outputs, states and state derivatives)",
                    v.name
                )));
            }
        }
        let inputs = self.inputs.clone();
        let ny = self.kind.n_outputs();
        let e = self.current(function)?;
        if e.dynamics.n_states() != n {
            return Err(FmiError::error(format!(
                "{function}: the model has {} continuous states with these parameters, the model description {n}",
                e.dynamics.n_states()
            )));
        }
        let (mut d_rate, mut d_y) = (vec![0.0; n], vec![0.0; ny]);
        e.dynamics.directional(&inputs, &dx, &du, &mut d_rate, &mut d_y);
        Ok(unknown
            .iter()
            .map(|vr| match self.table[*vr as usize].slot {
                Slot::Output(k) => d_y[k],
                Slot::Derivative(k) => d_rate[k],
                Slot::State(k) => dx[k],
                _ => unreachable!("checked above"),
            })
            .collect())
    }

    /// fmi2SetTime (model exchange): the model has no time events, so any
    /// finite time is accepted (the importer may also step back, e.g. to
    /// retry an integration step).
    pub fn set_time(&mut self, t: f64) -> Result<(), FmiError> {
        if !t.is_finite() {
            return Err(FmiError::error(format!(
                "{}: time must be finite, got {t}",
                self.says(Call::SetTime)
            )));
        }
        self.running().set_time(t);
        self.cache = None;
        Ok(())
    }

    /// fmi2SetContinuousStates: all values checked before any is taken.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmiError> {
        let function = self.says(Call::SetContinuousStates);
        if x.len() != self.n_states {
            return Err(FmiError::error(format!(
                "{function}: nx = {} but this FMU has {} continuous states",
                x.len(),
                self.n_states
            )));
        }
        if let Some(k) = first_non_finite(x) {
            let name = self
                .table
                .iter()
                .find(|v| v.state == Some(k))
                .map(|v| v.name.clone())
                .unwrap_or_default();
            return Err(FmiError::error(format!(
                "{function}: {name} = {}: must be finite",
                x[k]
            )));
        }
        let e = self.stepper.as_mut().expect("continuous-time mode has a model");
        e.dynamics.set_states(&self.inputs, x);
        self.cache = None;
        Ok(())
    }

    /// fmi2GetContinuousStates.
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmiError> {
        let function = self.says(Call::GetContinuousStates);
        self.check_nx(function, x.len())?;
        x.copy_from_slice(&self.state_vector(function)?);
        Ok(())
    }

    /// fmi2GetDerivatives.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmiError> {
        let function = self.says(Call::GetDerivatives);
        self.check_nx(function, dx.len())?;
        let inputs = &self.inputs;
        match (&mut self.stepper, self.phase) {
            (Some(e), p) if p != Phase::Initialization && e.dynamics.n_states() == dx.len() => {
                e.dynamics.derivatives(inputs, dx);
            }
            _ => dx.copy_from_slice(&self.derivative_vector(function)?),
        }
        if let Some(k) = first_non_finite(dx) {
            // named by the state: its derivative may be an output (the
            // energies' derivatives are the powers), but the states are
            // what the importer set
            let x = self.state_vector(function)?;
            let state = |j: usize| {
                self.table
                    .iter()
                    .find(|v| v.state == Some(j))
                    .map_or_else(|| format!("state {j}"), |v| v.name.clone())
            };
            let largest = (0..x.len()).max_by(|&a, &b| x[a].abs().total_cmp(&x[b].abs()));
            let cause = match largest {
                Some(j) => format!("; the largest state is {} = {:e}", state(j), x[j]),
                None => String::new(),
            };
            return Err(FmiError::error(format!(
                "{function}: the derivative of the state {} is {}: it overflows double precision (states, \
                 inputs or parameters too large){cause}",
                state(k),
                dx[k]
            )));
        }
        Ok(())
    }

    /// fmi2GetNominalsOfContinuousStates: the scale of each state (the
    /// static response to a unit input, or the steady amplitude of the
    /// internal excitation, whichever is larger; docs/fmus.md §5).
    pub fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), FmiError> {
        let function = self.says(Call::GetNominalsOfContinuousStates);
        self.check_nx(function, x.len())?;
        if self.phase == Phase::Instantiated {
            let fresh = self.fresh_stepper(function)?;
            if fresh.dynamics.n_states() == x.len() {
                fresh.dynamics.nominals(x);
            } else {
                x.fill(1.0);
            }
            return Ok(());
        }
        let n = x.len();
        let e = self.current(function)?;
        if e.dynamics.n_states() != n {
            x.fill(1.0);
        } else {
            e.dynamics.nominals(x);
        }
        Ok(())
    }

    pub(super) fn check_nx(&self, function: &str, nx: usize) -> Result<(), FmiError> {
        if nx != self.n_states {
            return Err(FmiError::error(format!(
                "{function}: nx = {nx} but this FMU has {} continuous states",
                self.n_states
            )));
        }
        Ok(())
    }
}
