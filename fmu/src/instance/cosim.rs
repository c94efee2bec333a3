//! Co-simulation: the exact communication step and the input and output
//! derivatives (FMI 2.0 §4.2.1, FMI 3.0 §4.2).

use super::*;

impl Instance {
    /// fmi2DoStep. Returns fmi2Discard when the step would pass the stop
    /// time: the instance then stops exactly there.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<fmi2Status, FmiError> {
        let function = self.says(Call::DoStep);
        if !(h.is_finite() && h > 0.0) {
            return Err(FmiError::error(format!(
                "{function}: communicationStepSize must be finite and > 0, got {h}"
            )));
        }
        let stepper = self.stepper.as_mut().expect("StepComplete has a stepper");
        let own = stepper.time();
        // The master's communication point is the time: the FMU's own (the
        // last point plus the last step) may differ from it only by the
        // master's rounding, a tolerance that does not grow with h.
        let tol = 1e-9 * own.abs().max(t.abs()) + 1e-12;
        if !t.is_finite() || (t - own).abs() > tol {
            return Err(FmiError::error(format!(
                "{function}: currentCommunicationPoint {t} is not the FMU's time {own}"
            )));
        }
        if !(t + h).is_finite() {
            return Err(FmiError::error(format!(
                "{function}: currentCommunicationPoint + communicationStepSize = {t} + {h} overflows"
            )));
        }
        stepper.set_time(t);
        let now = t;
        self.cache = None;
        if let Some(stop) = self.stop {
            let ttol = (1e-9 * stop.abs()).max(1e-6 * h);
            if now + h > stop + ttol {
                let rest = stop - now;
                if rest > 0.0 {
                    stepper.dynamics.step(rest, &self.inputs, &self.rates);
                }
                self.terminated = true;
                self.phase = Phase::StepFailed;
                let msg = format!("{function}: step from {now} by {h} passes the stop time {stop}; stopped there");
                self.logger.log(fmi2Status::Discard, "logStatusDiscard", &msg);
                return Ok(fmi2Status::Discard);
            }
        }
        stepper.dynamics.step(h, &self.inputs, &self.rates);
        Ok(fmi2Status::OK)
    }

    /// fmi2GetRealOutputDerivatives: first time derivatives of outputs at
    /// the current time, for the inputs and input derivatives set now
    /// (exact: `ẏ = C ẋ + D u̇` and the product rule for the powers).
    pub fn get_output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Result<(), FmiError> {
        let function = self.says(Call::GetRealOutputDerivatives);
        let max = self.kind.max_output_derivative_order() as i32;
        for (vr, order) in vrs.iter().zip(orders) {
            let v = self.var(function, *vr, Kind::Real)?;
            if v.causality != Causality::Output {
                return Err(FmiError::error(format!("{function}: {} is not an output", v.name)));
            }
            if !(1..=max).contains(order) {
                return Err(FmiError::error(format!(
                    "{function}: derivative of order {order} of {}: this FMU gives orders 1 to {max}",
                    v.name
                )));
            }
        }
        let (inputs, rates) = (self.inputs.clone(), self.rates.clone());
        let n = self.kind.n_outputs();
        let e = self.current(function)?;
        let mut dy = vec![0.0; n];
        e.dynamics.output_rates(&inputs, &rates, &mut dy);
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            if let Slot::Output(k) = self.table[*vr as usize].slot {
                *out = dy[k];
            }
        }
        Ok(())
    }

    /// fmi2SetRealInputDerivatives: first derivatives of Real inputs, used
    /// over the following steps (first-order hold) until set again. Higher
    /// orders are refused: the components interpolate linearly.
    pub fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Result<(), FmiError> {
        let function = self.says(Call::SetRealInputDerivatives);
        if !self.kind.can_interpolate_inputs() {
            return Err(FmiError::error(format!(
                "{function}: inputs are held constant over a step (canInterpolateInputs=\"false\")"
            )));
        }
        for ((vr, order), x) in vrs.iter().zip(orders).zip(values) {
            let v = self.var(function, *vr, Kind::Real)?;
            if v.causality != Causality::Input {
                return Err(FmiError::error(format!("{function}: {} is not an input", v.name)));
            }
            if *order != 1 {
                return Err(FmiError::error(format!(
                    "{function}: derivative of order {order} of {}: this FMU interpolates its inputs linearly and takes \
                     first derivatives only",
                    v.name
                )));
            }
            if !x.is_finite() {
                return Err(FmiError::error(format!(
                    "{function}: derivative of {} = {x}: must be finite",
                    v.name
                )));
            }
        }
        for (vr, x) in vrs.iter().zip(values) {
            if let Slot::Input(k) = self.table[*vr as usize].slot {
                self.rates[k] = *x;
            }
        }
        self.cache = None;
        Ok(())
    }
}
