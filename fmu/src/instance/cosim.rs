//! Co-simulation: the exact communication step and the input and output
//! derivatives (FMI 2.0 §4.2.1, FMI 3.0 §4.2).

use super::*;

/// Steps longer than this (s, about 30 years) are taken from a saved state.
const RISKY_STEP: f64 = 1e9;

/// Inputs (N, N·m, m/s) larger than this are taken from a saved state.
const RISKY_INPUT: f64 = 1e100;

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
        if t + h <= t {
            // refused, the instance where it was (Discard keeps it usable)
            return Err(FmiError {
                status: fmi2Status::Discard,
                message: format!(
                    "{function}: communicationStepSize {h:e} does not advance the time {t} (t + h rounds to t); \
                     the step is refused"
                ),
            });
        }
        stepper.set_time(t);
        let now = t;
        self.cache = None;
        // the step taken: to the stop time when the step passes it
        let stop_at = self
            .stop
            .filter(|&stop| now + h > stop + (1e-9 * stop.abs()).max(1e-6 * h));
        let len = stop_at.map_or(h, |stop| stop - now);
        if len > 0.0 {
            self.checked_step(function, now, len)?;
        }
        if let Some(stop) = stop_at {
            self.terminated = true;
            self.phase = Phase::StepFailed;
            let msg = format!("{function}: step from {now} by {h} passes the stop time {stop}; stopped there");
            self.logger.log(fmi2Status::Discard, "logStatusDiscard", &msg);
            return Ok(fmi2Status::Discard);
        }
        Ok(fmi2Status::OK)
    }

    /// One step of `h` from `now`. A step far beyond any physical one, or
    /// inputs near the largest double, can overflow the model's arithmetic:
    /// such a step is taken from a saved state and undone if it left a
    /// number of the state that is not finite, refused with Discard naming
    /// the cause (the ordinary step saves nothing).
    fn checked_step(&mut self, function: &str, now: f64, h: f64) -> Result<(), FmiError> {
        let stepper = self.stepper.as_mut().expect("StepComplete has a stepper");
        let size = |u: &f64, r: &f64| u.abs().max((r * h).abs());
        let largest = (0..self.inputs.len())
            .max_by(|&a, &b| size(&self.inputs[a], &self.rates[a]).total_cmp(&size(&self.inputs[b], &self.rates[b])));
        let big_input = largest.filter(|&k| size(&self.inputs[k], &self.rates[k]) > RISKY_INPUT);
        let saved = (h > RISKY_STEP || big_input.is_some()).then(|| stepper.dynamics.save());
        stepper.dynamics.step(h, &self.inputs, &self.rates);
        let Some(before) = saved else { return Ok(()) };
        let Some((what, x)) = super::states::not_finite(&stepper.dynamics.save()) else {
            return Ok(());
        };
        stepper
            .dynamics
            .restore(&before)
            .map_err(|e| FmiError::error(format!("{function}: {e}")))?;
        let cause = match big_input {
            Some(k) => {
                let name = self
                    .table
                    .iter()
                    .find(|v| matches!(v.slot, Slot::Input(j) if j == k))
                    .map_or_else(|| format!("input {k}"), |v| v.name.clone());
                format!(
                    "the input {name} = {:e} (or its ramp over the step) is too large",
                    self.inputs[k]
                )
            }
            None => format!(
                "a step of {h:e} s (communicationStepSize, or to the stop time) is too large for the model's arithmetic"
            ),
        };
        Err(FmiError {
            status: fmi2Status::Discard,
            message: format!(
                "{function}: the step from {now} would make the {what} {x}: {cause}; the step is refused and \
                 the FMU stays at {now}"
            ),
        })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::test_instance;
    use crate::variables::ModelKind;
    use isolator_model::IsolatorConfig;

    /// A step that would overflow the model's arithmetic (1e308 s, or an
    /// input of 1e308) or that does not advance the time is refused with
    /// Discard naming its cause, and the instance steps on from where it
    /// was, in every FMU, also for the step that ends at the stop time; a
    /// long but sound step is taken (1e6 s, and 1e10 s through the saved
    /// state).
    #[test]
    fn steps_that_would_overflow_are_refused_and_the_instance_goes_on() {
        let cfg = IsolatorConfig::paper();
        let mut refused = 0;
        for kind in ModelKind::set(false) {
            let (mut i, table, _) = test_instance(kind, &cfg);
            i.setup_experiment(0.0, None).unwrap();
            i.enter_initialization();
            i.exit_initialization().unwrap();
            let outputs: Vec<u32> = table
                .iter()
                .filter(|v| v.causality == Causality::Output)
                .map(|v| v.vr)
                .collect();
            let input = table
                .iter()
                .find(|v| v.causality == Causality::Input)
                .expect("an input");
            let finite = |i: &mut Instance| {
                let mut y = vec![0.0; outputs.len()];
                i.get_real(&outputs, &mut y).unwrap();
                y.iter().all(|x| x.is_finite())
            };
            let e = i.do_step(0.0, 1e308).unwrap_err();
            assert_eq!(e.status, fmi2Status::Discard, "{kind:?}: {}", e.message);
            assert!(e.message.contains("communicationStepSize"), "{kind:?}: {}", e.message);
            assert_eq!(i.do_step(0.0, 1e-3).unwrap(), fmi2Status::OK, "{kind:?}");
            assert!(finite(&mut i), "{kind:?}");
            let e = i.do_step(1e-3, 1e-30).unwrap_err();
            assert!(
                e.status == fmi2Status::Discard && e.message.contains("does not advance"),
                "{}",
                e.message
            );
            i.set_real(&[input.vr], &[1e308]).unwrap();
            let mut t = 1e-3;
            match i.do_step(t, 1e-3) {
                Err(e) => {
                    assert_eq!(e.status, fmi2Status::Discard, "{kind:?}: {}", e.message);
                    assert!(e.message.contains(&input.name), "{kind:?}: {}", e.message);
                    refused += 1;
                }
                Ok(_) => {
                    // the state stayed finite: what overflows is an output,
                    // named with the input when it is read
                    t += 1e-3;
                    let mut y = vec![0.0; outputs.len()];
                    if let Err(e) = i.get_real(&outputs, &mut y) {
                        assert!(e.message.contains(&input.name), "{kind:?}: {}", e.message);
                    }
                }
            }
            i.set_real(&[input.vr], &[1.0]).unwrap();
            assert_eq!(i.do_step(t, 1e-3).unwrap(), fmi2Status::OK, "{kind:?}");
            assert_eq!(i.do_step(t + 1e-3, 1e6).unwrap(), fmi2Status::OK, "{kind:?}");
            // longer than the saved-state threshold and sound: taken
            assert_eq!(i.do_step(t + 1e-3 + 1e6, 1e10).unwrap(), fmi2Status::OK, "{kind:?}");
            assert!(finite(&mut i), "{kind:?}");
            // the last step, cut at the stop time, is checked the same way
            let mut j = test_instance(kind, &cfg).0;
            j.setup_experiment(0.0, Some(0.01)).unwrap();
            j.enter_initialization();
            j.exit_initialization().unwrap();
            j.set_real(&[input.vr], &[1e308]).unwrap();
            match j.do_step(0.0, 1.0) {
                Err(e) => {
                    assert!(
                        e.status == fmi2Status::Discard && e.message.contains(&input.name),
                        "{}",
                        e.message
                    );
                    assert!(!j.terminated, "{kind:?}: a refused step does not stop the instance");
                    j.set_real(&[input.vr], &[1.0]).unwrap();
                    assert_eq!(j.do_step(0.0, 1.0).unwrap(), fmi2Status::Discard, "{kind:?}");
                }
                Ok(s) => assert_eq!(s, fmi2Status::Discard, "{kind:?}"),
            }
            assert!(
                j.terminated && (j.time() - 0.01).abs() < 1e-15,
                "{kind:?}: stopped at the stop time"
            );
            // (an accepted input of 1e308 overflows only outputs, named when read)
            let mut y = vec![0.0; outputs.len()];
            if let Err(e) = j.get_real(&outputs, &mut y) {
                assert!(e.message.contains(&input.name), "{kind:?}: {}", e.message);
            }
        }
        assert!(refused > 0, "no FMU refused an input of 1e308 at the step");
    }
}
