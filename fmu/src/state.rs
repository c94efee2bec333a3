//! Serialized FMU states: a versioned little-endian byte layout with a
//! magic, the GUID it belongs to, every field of the snapshot, so a
//! restored state continues bit-identically, and a 64-bit FNV-1a checksum
//! of all of it at the end, so that a damaged state is refused rather than
//! restored (every restored value is then also checked as if the importer
//! had set it, in `Instance::restore`).

use crate::engine::EngineState;
use crate::instance::{Phase, Snapshot};
use crate::variables::Params;
use isolator_model::timedomain::StepperState;

const MAGIC: &[u8; 8] = b"MDIFMU\x00\x08";

/// FNV-1a, 64 bits: every single-bit change of the input changes it.
fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

struct W(Vec<u8>);

impl W {
    fn f(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn fs(&mut self, x: &[f64]) {
        for v in x {
            self.f(*v);
        }
    }
    fn u(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn b(&mut self, x: bool) {
        self.0.push(x as u8);
    }
    fn i(&mut self, x: i32) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
}

struct R<'a>(&'a [u8]);

impl R<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        if self.0.len() < n {
            return Err("the serialized state is truncated".into());
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }
    fn f(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    fn fs<const N: usize>(&mut self) -> Result<[f64; N], String> {
        let mut a = [0.0; N];
        for v in a.iter_mut() {
            *v = self.f()?;
        }
        Ok(a)
    }
    fn vec(&mut self, n: usize) -> Result<Vec<f64>, String> {
        (0..n).map(|_| self.f()).collect()
    }
    fn u(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    fn b(&mut self) -> Result<bool, String> {
        Ok(self.take(1)?[0] != 0)
    }
    fn i(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes")))
    }
}

fn phase_code(p: Phase) -> u64 {
    p as u64
}

fn phase_of(c: u64) -> Result<Phase, String> {
    Ok(match c {
        0 => Phase::Instantiated,
        1 => Phase::Initialization,
        2 => Phase::StepComplete,
        3 => Phase::StepFailed,
        4 => Phase::Terminated,
        5 => Phase::Error,
        6 => Phase::Fatal,
        7 => Phase::EventMode,
        8 => Phase::ContinuousTime,
        _ => return Err(format!("unknown state-machine phase {c}")),
    })
}

/// Bytes of a snapshot of the FMU with `guid`.
pub fn serialize(guid: &str, s: &Snapshot) -> Vec<u8> {
    let mut w = W(Vec::with_capacity(4096));
    w.0.extend_from_slice(MAGIC);
    w.u(0); // the length of what follows, filled in at the end
    w.u(guid.len() as u64);
    w.0.extend_from_slice(guid.as_bytes());
    w.u(phase_code(s.phase));
    write_params(&mut w, &s.params);
    w.u(s.inputs.len() as u64);
    w.fs(&s.inputs);
    w.fs(&s.rates);
    w.f(s.start);
    w.b(s.stop.is_some());
    w.f(s.stop.unwrap_or(0.0));
    w.b(s.terminated);
    match &s.stepper {
        None => w.0.push(0),
        Some(EngineState::Component { t, x }) => {
            w.0.push(2);
            w.f(*t);
            w.u(x.len() as u64);
            w.fs(x);
        }
        Some(EngineState::Isolator(st)) => {
            w.0.push(1);
            w.f(st.t);
            w.f(st.t0);
            w.u(st.w.len() as u64);
            w.fs(&st.w);
            w.fs(&st.u);
            w.fs(&st.r);
            w.f(st.e_in);
            w.f(st.diss_offset);
            w.f(st.e_out);
            w.f(st.vo_mark);
            w.fs(&st.qc_mark);
            w.fs(&st.qs_mark);
            w.f(st.stored0);
        }
    }
    let n = w.0.len() as u64;
    w.0[8..16].copy_from_slice(&n.to_le_bytes());
    let sum = checksum(&w.0);
    w.u(sum);
    w.0
}

/// The bytes of `p` as a serialized state holds them: equal bytes are the
/// same values, bit for bit (NaN included).
pub(crate) fn params_bytes(p: &Params) -> Vec<u8> {
    let mut w = W(Vec::with_capacity(512));
    write_params(&mut w, p);
    w.0
}

fn write_params(w: &mut W, p: &Params) {
    w.fs(&p.k);
    w.fs(&p.c);
    for t in p.top_joint {
        w.i(t);
    }
    for t in &p.top {
        w.fs(t);
    }
    for b in &p.bottom {
        w.fs(b);
    }
    w.fs(&p.source);
    w.fs(&p.centre);
    w.b(p.centre_given);
    w.b(p.rigid);
    w.fs(&p.plate);
    w.i(p.n_modes);
    w.b(p.residual);
    w.b(p.static_joint_masses);
    w.fs(&p.joint_mass);
    w.f(p.exc_frequency);
    w.fs(&p.exc_amplitude);
    w.b(p.start_steady);
    w.b(p.preload_stiffness);
}

/// A snapshot from bytes made by [`serialize`] for the FMU with `guid`.
pub fn deserialize(guid: &str, bytes: &[u8]) -> Result<Snapshot, String> {
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err("not a serialized state of this FMU (bad magic or version)".into());
    }
    // the state's own length (the buffer may be longer, zero-padded)
    let body_len = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
    let body_len = usize::try_from(body_len).unwrap_or(usize::MAX);
    if body_len < 24 || body_len.checked_add(8).is_none_or(|end| end > bytes.len()) {
        return Err("the serialized state is truncated or its length is corrupt".into());
    }
    let (body, rest) = bytes.split_at(body_len);
    let sum = u64::from_le_bytes(rest[..8].try_into().expect("8 bytes"));
    if checksum(body) != sum {
        return Err("the serialized state is corrupt (checksum mismatch)".into());
    }
    if rest[8..].iter().any(|b| *b != 0) {
        return Err(format!(
            "the serialized state has {} unexpected trailing bytes",
            rest.len() - 8
        ));
    }
    let mut r = R(&body[16..]);
    let n = r.u()? as usize;
    if n > 256 {
        return Err("not a serialized state of this FMU (bad GUID length)".into());
    }
    let g = r.take(n)?;
    if g != guid.as_bytes() {
        return Err(format!(
            "the state belongs to the FMU with GUID {}, this one is {guid}",
            String::from_utf8_lossy(g)
        ));
    }
    let phase = phase_of(r.u()?)?;
    let k = r.fs::<6>()?;
    let c = r.fs::<6>()?;
    let mut top_joint = [0; 6];
    for t in top_joint.iter_mut() {
        *t = r.i()?;
    }
    let mut top = [[0.0; 3]; 3];
    for t in top.iter_mut() {
        *t = r.fs::<3>()?;
    }
    let mut bottom = [[0.0; 3]; 6];
    for b in bottom.iter_mut() {
        *b = r.fs::<3>()?;
    }
    let params = Params {
        k,
        c,
        top_joint,
        top,
        bottom,
        source: r.fs::<3>()?,
        centre: r.fs::<3>()?,
        centre_given: r.b()?,
        rigid: r.b()?,
        plate: r.fs::<6>()?,
        n_modes: r.i()?,
        residual: r.b()?,
        static_joint_masses: r.b()?,
        joint_mass: r.fs::<6>()?,
        exc_frequency: r.f()?,
        exc_amplitude: r.fs::<6>()?,
        start_steady: r.b()?,
        preload_stiffness: r.b()?,
        // a modal foundation's data is the FMU's own, fixed: the instance
        // restoring the state keeps its own (Instance::restore)
        modal: None,
    };
    let n_inputs = r.u()? as usize;
    if n_inputs > 64 {
        return Err("the serialized state is corrupt (number of inputs)".into());
    }
    let inputs = r.vec(n_inputs)?;
    let rates = r.vec(n_inputs)?;
    let start = r.f()?;
    let has_stop = r.b()?;
    let stop_value = r.f()?;
    let terminated = r.b()?;
    let tag = r.take(1)?[0];
    let stepper = if tag == 2 {
        let t = r.f()?;
        let n = r.u()? as usize;
        if n > 100_000 {
            return Err("the serialized state is corrupt (state size)".into());
        }
        Some(EngineState::Component { t, x: r.vec(n)? })
    } else if tag == 1 {
        let t = r.f()?;
        let t0 = r.f()?;
        let n = r.u()? as usize;
        if n > 100_000 {
            return Err("the serialized state is corrupt (state size)".into());
        }
        let mut w = vec![0.0; n];
        for v in w.iter_mut() {
            *v = r.f()?;
        }
        Some(EngineState::Isolator(Box::new(StepperState {
            t,
            t0,
            w,
            u: r.fs::<6>()?,
            r: r.fs::<6>()?,
            e_in: r.f()?,
            diss_offset: r.f()?,
            e_out: r.f()?,
            vo_mark: r.f()?,
            qc_mark: r.fs::<6>()?,
            qs_mark: r.fs::<6>()?,
            stored0: r.f()?,
        })))
    } else if tag == 0 {
        None
    } else {
        return Err(format!("the serialized state is corrupt (engine tag {tag})"));
    };
    if !r.0.is_empty() {
        return Err(format!(
            "the serialized state has {} unexpected trailing bytes",
            r.0.len()
        ));
    }
    Ok(Snapshot {
        phase,
        params,
        inputs,
        rates,
        start,
        stop: has_stop.then_some(stop_value),
        terminated,
        stepper,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::{Instance, test_instance};
    use crate::variables::{Causality, Kind, ModelKind};
    use isolator_model::IsolatorConfig;

    fn instance() -> (Instance, String) {
        let (i, _, guid) = test_instance(ModelKind::MultiDimIsolator, &IsolatorConfig::paper());
        (i, guid)
    }

    #[test]
    fn every_bit_flip_and_truncation_is_refused() {
        let (mut i, guid) = instance();
        let bytes = serialize(&guid, &i.snapshot());
        assert!(deserialize(&guid, &bytes).is_ok());
        for bit in 0..bytes.len() * 8 {
            let mut b = bytes.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            assert!(deserialize(&guid, &b).is_err(), "bit {bit} flipped was accepted");
        }
        for n in 0..bytes.len() {
            assert!(deserialize(&guid, &bytes[..n]).is_err(), "truncated to {n}");
        }
        // zero padding is fine, anything else after the state is not
        let mut padded = bytes.clone();
        padded.extend_from_slice(&[0; 64]);
        assert!(deserialize(&guid, &padded).is_ok());
        padded.push(1);
        assert!(deserialize(&guid, &padded).unwrap_err().contains("trailing"));
        // a state of another FMU
        assert!(deserialize("{other}", &bytes).unwrap_err().contains("GUID"));
    }

    #[test]
    fn a_well_formed_state_with_values_out_of_range_is_refused_promptly() {
        let (mut i, guid) = instance();
        let mut snap = i.snapshot();
        // what a flipped bit in plate.nModes would ask for: thousands of modes
        snap.params.n_modes = 1 << 20;
        let bytes = serialize(&guid, &snap);
        let back = deserialize(&guid, &bytes).unwrap();
        let e = i.restore(&back).unwrap_err();
        assert!(
            e.message.contains("plate.nModes") && e.message.contains("between"),
            "{}",
            e.message
        );
        let mut snap = i.snapshot();
        snap.params.k[2] = -1.0;
        let e = i.restore(&snap).unwrap_err();
        assert!(e.message.contains("limb[3].k"), "{}", e.message);
        let mut snap = i.snapshot();
        snap.inputs[0] = f64::NAN;
        let e = i.restore(&snap).unwrap_err();
        assert!(
            e.message.contains("source.Fx") && e.message.contains("finite"),
            "{}",
            e.message
        );
    }

    /// A state with a valid checksum but forged content is refused before
    /// any work, in every FMU: a value none of its parameters sets (the
    /// plate's mode count in the components without a plate parameter, a
    /// limb's stiffness in the plate), and a non-finite number in the
    /// model's state; a genuine state with other parameter values (and its
    /// derived centre of mass) restores into a fresh instance.
    #[test]
    fn forged_states_are_refused_in_every_fmu() {
        let cfg = IsolatorConfig::paper();
        for kind in ModelKind::set(false) {
            let (_, table, guid) = test_instance(kind, &cfg);
            let fresh = || test_instance(kind, &cfg).0;
            // a genuine state of other parameter values (every non-zero real
            // parameter changed by 0.1 %, the centre of mass derived again)
            // restores into a fresh instance of the defaults
            let mut other = fresh();
            for v in table.iter().filter(|v| v.causality == Causality::Parameter) {
                if let (Kind::Real, crate::variables::Start::Real(x)) = (v.kind, v.start)
                    && x != 0.0
                {
                    other
                        .set_real(&[v.vr], &[x * 1.001])
                        .unwrap_or_else(|e| panic!("{kind:?}: {}", e.message));
                }
            }
            if let Some(v) = table.iter().find(|v| v.name == "source.centreGiven") {
                other.set_boolean(&[v.vr], &[false]).unwrap();
            }
            other.setup_experiment(0.0, None).unwrap();
            other.enter_initialization();
            other
                .exit_initialization()
                .unwrap_or_else(|e| panic!("{kind:?}: {}", e.message));
            let changed = deserialize(&guid, &serialize(&guid, &other.snapshot())).unwrap();
            fresh()
                .restore(&changed)
                .unwrap_or_else(|e| panic!("{kind:?}: a genuine state refused: {}", e.message));
            let mut i = fresh();
            i.setup_experiment(0.0, None).unwrap();
            i.enter_initialization();
            i.exit_initialization().unwrap();
            let genuine = deserialize(&guid, &serialize(&guid, &i.snapshot())).unwrap();
            assert!(fresh().restore(&genuine).is_ok(), "{kind:?}");
            let exposed = |name: &str| table.iter().any(|v| v.name == name);
            let mut forged = genuine.clone();
            if !exposed("plate.nModes") {
                forged.params.n_modes = 20_000;
            } else if !exposed("limb[1].k") {
                forged.params.k[0] *= 2.0;
            }
            if forged.params != genuine.params {
                let started = std::time::Instant::now();
                let e = fresh()
                    .restore(&deserialize(&guid, &serialize(&guid, &forged)).unwrap())
                    .unwrap_err();
                assert!(
                    started.elapsed().as_secs_f64() < 1.0,
                    "{kind:?}: refused only after the work"
                );
                assert!(e.message.contains("not a state of this FMU"), "{kind:?}: {}", e.message);
            } else {
                assert_eq!(
                    kind,
                    ModelKind::MultiDimIsolator,
                    "every parameter a parameter only of the system"
                );
            }
            let mut nan = genuine.clone();
            match nan.stepper.as_mut().expect("initialised") {
                EngineState::Component { x, .. } => x[0] = f64::NAN,
                EngineState::Isolator(st) => st.w[3] = f64::INFINITY,
            }
            let e = fresh().restore(&nan).unwrap_err();
            assert!(e.message.contains("must be finite"), "{kind:?}: {}", e.message);
        }
    }
}
