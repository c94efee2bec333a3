//! A fixed-step co-simulation master, as a system simulator has one: reads
//! an SSP (System Structure and Parameterization 1.0) file, loads its
//! component FMUs through the harness, applies the system's parameter set
//! and couples the components through the SSD's named connections.
//!
//! * Coupling: Jacobi (every component steps on the others' outputs at t)
//!   or Gauss–Seidel (in the SSD's element order, each component sees the
//!   outputs already advanced to t + h).
//! * Hold: zero-order (inputs constant over the step) or, for components
//!   with `canInterpolateInputs`, first-order: the master hands over first
//!   derivatives with `fmi2SetRealInputDerivatives` — extrapolated from the
//!   last two communication points for values not yet advanced, the exact
//!   slope of the step for values already advanced (Gauss–Seidel) — or, with
//!   [`Hold::OutputDerivatives`], the giving component's own output
//!   derivatives at t (`fmi2GetRealOutputDerivatives`) for values not yet
//!   advanced.
//! * At each communication point the master makes the outputs consistent:
//!   components with direct feedthrough (from their ModelStructure) get the
//!   current inputs again and are read after the others.

use crate::ssp::{ParamValue, Ssp};
use crate::{Fmu, Instance, OK};

/// How the components exchange values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coupling {
    /// All components step from the values at t.
    Jacobi,
    /// Components step in order, each on the latest values.
    GaussSeidel,
}

/// How inputs behave over a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// Held constant.
    Zero,
    /// Linear, with derivatives given to components that interpolate.
    FirstOrder,
    /// Linear, the derivatives being the giving components' output
    /// derivatives (where they provide them; else as [`Hold::FirstOrder`]).
    OutputDerivatives,
}

#[derive(Debug, Clone, Copy)]
enum Source {
    Output(usize, usize),
    System(usize),
}

/// A system input: a function of time.
pub type Signal = Box<dyn Fn(f64) -> f64>;

/// A running co-simulation.
pub struct Master<'a> {
    names: Vec<String>,
    inst: Vec<Instance<'a>>,
    out_names: Vec<Vec<String>>,
    out_vrs: Vec<Vec<u32>>,
    outs: Vec<Vec<f64>>,
    at_t: Vec<Vec<f64>>,
    prev: Vec<Vec<f64>>,
    prev_h: f64,
    in_vrs: Vec<Vec<u32>>,
    in_src: Vec<Vec<Source>>,
    ins: Vec<Vec<f64>>,
    rates: Vec<Vec<f64>>,
    orders: Vec<Vec<i32>>,
    feedthrough: Vec<bool>,
    interpolates: Vec<bool>,
    derivatives: Vec<bool>,
    advanced: Vec<bool>,
    douts: Vec<Vec<f64>>,
    out_orders: Vec<Vec<i32>>,
    signals: Vec<Signal>,
    t: f64,
    /// The coupling.
    pub coupling: Coupling,
    /// The hold.
    pub hold: Hold,
}

/// `Ok` for fmi2OK, else the error naming `what` with the instance's log.
pub fn check(status: i32, what: &str, i: &Instance) -> Result<(), String> {
    check_with(status, || what.to_string(), i)
}

/// [`check`] with the message made only on failure (the master's step
/// loop: formatting it every call cost more than the FMUs' own work).
fn check_with(status: i32, what: impl FnOnce() -> String, i: &Instance) -> Result<(), String> {
    if status == OK {
        Ok(())
    } else {
        Err(format!("{} returned {status}: {:?}", what(), i.take_log()))
    }
}

impl<'a> Master<'a> {
    /// Instantiates the components of `ssp` (`fmus` from [`Ssp::load_fmus`]),
    /// applies its parameter set and then `overrides` (`element.variable`),
    /// initializes at `start` and makes the outputs consistent. System inputs
    /// not in `signals` are 0.
    pub fn new(
        ssp: &Ssp,
        fmus: &'a [Fmu],
        coupling: Coupling,
        hold: Hold,
        start: f64,
        overrides: &[(&str, ParamValue)],
        mut signals: Vec<(String, Signal)>,
    ) -> Result<Master<'a>, String> {
        let n = ssp.components.len();
        let mut inst = Vec::with_capacity(n);
        for (c, fmu) in ssp.components.iter().zip(fmus) {
            let i = fmu
                .instantiate(&c.name)
                .map_err(|log| format!("{}: fmi2Instantiate failed: {log:?}", c.name))?;
            check(i.setup(start, None), &format!("{}: fmi2SetupExperiment", c.name), &i)?;
            check(i.enter_init(), &format!("{}: fmi2EnterInitializationMode", c.name), &i)?;
            let params = ssp
                .parameters
                .iter()
                .map(|(k, v)| (k.as_str(), *v))
                .chain(overrides.iter().copied());
            for (full, value) in params {
                let Some(var) = full.strip_prefix(&format!("{}.", c.name)) else {
                    continue;
                };
                let vr = fmu
                    .md
                    .variable(var)
                    .ok_or_else(|| format!("parameter {full}: {} has no variable {var}", c.name))?
                    .vr;
                let s = match value {
                    ParamValue::Real(x) => i.set_real_vr(&[vr], &[x]),
                    ParamValue::Integer(x) => i.set_integer_vr(&[vr], &[x]),
                    ParamValue::Boolean(x) => i.set_boolean_vr(&[vr], &[x]),
                };
                check(s, &format!("setting {full}"), &i)?;
            }
            inst.push(i);
        }
        let index = |name: &str| ssp.components.iter().position(|c| c.name == name);
        let out_names: Vec<Vec<String>> = fmus.iter().map(|f| f.md.names_with("output")).collect();
        let out_vrs: Vec<Vec<u32>> = fmus
            .iter()
            .zip(&out_names)
            .map(|(f, names)| names.iter().map(|name| f.vr(name)).collect())
            .collect();
        let mut in_vrs = vec![Vec::new(); n];
        let mut in_src = vec![Vec::new(); n];
        let mut sys_names: Vec<String> = Vec::new();
        for c in &ssp.connections {
            let to = index(&c.to).ok_or_else(|| format!("connection to unknown element {}", c.to))?;
            let var = fmus[to]
                .md
                .variable(&c.to_connector)
                .ok_or_else(|| format!("{} has no variable {}", c.to, c.to_connector))?;
            if var.causality.as_deref() != Some("input") {
                return Err(format!("{}.{} is not an input", c.to, c.to_connector));
            }
            let src = match &c.from {
                Some(f) => {
                    let from = index(f).ok_or_else(|| format!("connection from unknown element {f}"))?;
                    let k = out_names[from]
                        .iter()
                        .position(|x| *x == c.from_connector)
                        .ok_or_else(|| format!("{f}.{} is not an output", c.from_connector))?;
                    Source::Output(from, k)
                }
                None => {
                    let k = match sys_names.iter().position(|x| *x == c.from_connector) {
                        Some(k) => k,
                        None => {
                            sys_names.push(c.from_connector.clone());
                            sys_names.len() - 1
                        }
                    };
                    Source::System(k)
                }
            };
            in_vrs[to].push(var.vr);
            in_src[to].push(src);
        }
        let mut sigs: Vec<Signal> = Vec::new();
        for name in &sys_names {
            match signals.iter().position(|(n, _)| n == name) {
                Some(k) => sigs.push(signals.remove(k).1),
                None => sigs.push(Box::new(|_| 0.0)),
            }
        }
        if let Some((n, _)) = signals.first() {
            return Err(format!("no system input {n} is connected"));
        }
        let outs: Vec<Vec<f64>> = out_vrs.iter().map(|v| vec![0.0; v.len()]).collect();
        let ins: Vec<Vec<f64>> = in_vrs.iter().map(|v| vec![0.0; v.len()]).collect();
        let mut m = Master {
            names: ssp.components.iter().map(|c| c.name.clone()).collect(),
            feedthrough: fmus.iter().map(|f| f.md.has_feedthrough()).collect(),
            interpolates: fmus
                .iter()
                .map(|f| f.md.co_simulation.interpolate_inputs == Some(true))
                .collect(),
            derivatives: fmus
                .iter()
                .map(|f| f.md.co_simulation.max_output_derivative_order.unwrap_or(0) >= 1)
                .collect(),
            advanced: vec![false; n],
            douts: outs.clone(),
            out_orders: out_vrs.iter().map(|v| vec![1; v.len()]).collect(),
            inst,
            out_names,
            out_vrs,
            at_t: outs.clone(),
            prev: outs.clone(),
            outs,
            prev_h: 0.0,
            rates: ins.clone(),
            orders: in_vrs.iter().map(|v| vec![1; v.len()]).collect(),
            ins,
            in_vrs,
            in_src,
            signals: sigs,
            t: start,
            coupling,
            hold,
        };
        for (k, i) in m.inst.iter().enumerate() {
            check(i.exit_init(), &format!("{}: fmi2ExitInitializationMode", m.names[k]), i)?;
        }
        m.exchange()?;
        Ok(m)
    }

    fn value(&self, s: Source, t: f64, outs: &[Vec<f64>]) -> f64 {
        match s {
            Source::Output(c, k) => outs[c][k],
            Source::System(k) => (self.signals[k])(t),
        }
    }

    /// Sets component `c`'s inputs from the current outputs at time `t`.
    fn set_inputs_from(&mut self, c: usize, t: f64) -> Result<(), String> {
        for k in 0..self.in_src[c].len() {
            let s = self.in_src[c][k];
            self.ins[c][k] = self.value(s, t, &self.outs);
        }
        check_with(
            self.inst[c].set_real_vr(&self.in_vrs[c], &self.ins[c]),
            || format!("{}: fmi2SetReal", self.names[c]),
            &self.inst[c],
        )
    }

    fn read(&mut self, c: usize) -> Result<(), String> {
        let s = self.inst[c].get_real_vr(&self.out_vrs[c], &mut self.outs[c]);
        check_with(s, || format!("{}: fmi2GetReal", self.names[c]), &self.inst[c])
    }

    /// Consistent outputs at the current time: components without
    /// feedthrough first, then the others on current inputs.
    fn exchange(&mut self) -> Result<(), String> {
        for c in 0..self.inst.len() {
            if !self.feedthrough[c] {
                self.read(c)?;
            }
        }
        for c in 0..self.inst.len() {
            if self.feedthrough[c] {
                self.set_inputs_from(c, self.t)?;
                self.read(c)?;
            }
        }
        if self.hold == Hold::OutputDerivatives {
            self.exchange_derivatives()?;
        }
        Ok(())
    }

    /// Output derivatives at the current time: components without
    /// feedthrough first; components with feedthrough after their input
    /// derivatives are set from those.
    fn exchange_derivatives(&mut self) -> Result<(), String> {
        for pass in [false, true] {
            for c in 0..self.inst.len() {
                if self.feedthrough[c] != pass || !self.derivatives[c] {
                    continue;
                }
                if pass && self.interpolates[c] {
                    for k in 0..self.in_src[c].len() {
                        self.rates[c][k] = match self.in_src[c][k] {
                            Source::Output(src, j) if self.derivatives[src] => self.douts[src][j],
                            _ => 0.0,
                        };
                    }
                    let i = &self.inst[c];
                    check_with(
                        i.set_input_derivatives_vr(&self.in_vrs[c], &self.orders[c], &self.rates[c]),
                        || format!("{}: fmi2SetRealInputDerivatives", self.names[c]),
                        i,
                    )?;
                }
                let i = &self.inst[c];
                let s = i.get_output_derivatives_vr(&self.out_vrs[c], &self.out_orders[c], &mut self.douts[c]);
                check_with(s, || format!("{}: fmi2GetRealOutputDerivatives", self.names[c]), i)?;
            }
        }
        Ok(())
    }

    /// One communication step of size `h`.
    pub fn step(&mut self, h: f64) -> Result<(), String> {
        let t = self.t;
        for c in 0..self.outs.len() {
            self.at_t[c].copy_from_slice(&self.outs[c]);
        }
        self.advanced.fill(false);
        for c in 0..self.inst.len() {
            // values at t (Jacobi, or not yet advanced), or at t + h
            for k in 0..self.in_src[c].len() {
                let s = self.in_src[c][k];
                let (value, rate) = match (s, self.coupling, self.hold) {
                    (Source::Output(src, j), Coupling::GaussSeidel, hold) if self.advanced[src] => {
                        let (a, b) = (self.at_t[src][j], self.outs[src][j]);
                        match hold {
                            Hold::Zero => (b, 0.0),
                            _ => (a, (b - a) / h),
                        }
                    }
                    (Source::Output(src, j), _, Hold::OutputDerivatives) if self.derivatives[src] => {
                        (self.at_t[src][j], self.douts[src][j])
                    }
                    (Source::Output(src, j), _, Hold::FirstOrder | Hold::OutputDerivatives) if self.prev_h > 0.0 => {
                        let a = self.at_t[src][j];
                        (a, (a - self.prev[src][j]) / self.prev_h)
                    }
                    (Source::System(j), _, Hold::FirstOrder | Hold::OutputDerivatives) => {
                        let f = &self.signals[j];
                        (f(t), (f(t + h) - f(t)) / h)
                    }
                    (s, _, _) => (self.value(s, t, &self.at_t), 0.0),
                };
                self.ins[c][k] = value;
                self.rates[c][k] = rate;
            }
            let i = &self.inst[c];
            check_with(
                i.set_real_vr(&self.in_vrs[c], &self.ins[c]),
                || format!("{}: fmi2SetReal", self.names[c]),
                i,
            )?;
            if self.hold != Hold::Zero && self.interpolates[c] {
                check_with(
                    i.set_input_derivatives_vr(&self.in_vrs[c], &self.orders[c], &self.rates[c]),
                    || format!("{}: fmi2SetRealInputDerivatives", self.names[c]),
                    i,
                )?;
            }
            check_with(
                i.do_step(t, h),
                || format!("{}: fmi2DoStep at t = {t}", self.names[c]),
                i,
            )?;
            if self.coupling == Coupling::GaussSeidel {
                if self.feedthrough[c] {
                    // its outputs at t + h need its inputs at t + h: the
                    // end of the hold it just stepped with
                    for k in 0..self.ins[c].len() {
                        self.ins[c][k] += h * self.rates[c][k];
                    }
                    let i = &self.inst[c];
                    check_with(
                        i.set_real_vr(&self.in_vrs[c], &self.ins[c]),
                        || format!("{}: fmi2SetReal", self.names[c]),
                        i,
                    )?;
                }
                self.read(c)?;
                self.advanced[c] = true;
            }
        }
        for c in 0..self.outs.len() {
            self.prev[c].copy_from_slice(&self.at_t[c]);
        }
        self.prev_h = h;
        self.t = t + h;
        self.exchange()
    }

    /// Current time.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Where output `variable` of `element` sits, for [`Master::output`].
    pub fn locate(&self, element: &str, variable: &str) -> Result<(usize, usize), String> {
        let c = self
            .names
            .iter()
            .position(|n| n == element)
            .ok_or_else(|| format!("no element {element}"))?;
        let k = self.out_names[c]
            .iter()
            .position(|n| n == variable)
            .ok_or_else(|| format!("{element} has no output {variable}"))?;
        Ok((c, k))
    }

    /// The value of an output located by [`Master::locate`], at the current time.
    pub fn output(&self, at: (usize, usize)) -> f64 {
        self.outs[at.0][at.1]
    }

    /// The instance of `element`.
    pub fn instance(&self, element: &str) -> Option<&Instance<'a>> {
        self.names.iter().position(|n| n == element).map(|c| &self.inst[c])
    }
}
