//! Random FMI 2.0 call sequences against a state-machine oracle: every
//! FMU, a seeded generator of lifecycle calls, steps (right and wrong
//! communication points, past the stop time, of 1e308 s and of the largest
//! double, and steps too small to advance the time after them), Get/Set,
//! FMU states (also forged: content changed, checksum made to match) and
//! resets; after each call the status must be what the standard's state
//! table says for the oracle's state, and the FMU's time what the oracle
//! expects. `ISOLATOR_SEQUENCES` sets the number of sequences per FMU
//! (default 150; more to fuzz harder).

use fmi_harness::*;
use test_support::Lcg;

use Phase::*;

/// What the oracle knows of a stored FMU state.
#[derive(Debug, Clone, Copy)]
struct Stored {
    state: FmuState,
    phase: Phase,
    time: f64,
    stepping: bool,
    stop: bool,
}

const STOP: f64 = 0.05;

fn run_sequence(fmu: &Fmu, seed: u64, calls: usize) -> usize {
    let mut rng = Lcg::new(seed);
    let i = fmu.instantiate("seq").unwrap();
    let input = fmu.md.names_with("input")[0].clone();
    let output = fmu.md.names_with("output")[0].clone();
    let (vin, vout) = (fmu.vr(&input), fmu.vr(&output));
    let mut phase = Instantiated;
    let mut time = 0.0f64;
    // whether the instance has a model to evaluate (after initialization)
    let mut stepping = false;
    // whether a stop time was set (fmi2SetupExperiment since the last reset)
    let mut stop = false;
    let mut stored: Vec<Stored> = Vec::new();
    let mut made = 0;
    let fail = |phase: &mut Phase| *phase = Error;
    for n in 0..calls {
        let op = rng.below(12);
        let context = format!("seed {seed}, call {n}, op {op}, phase {phase:?}, t {time}");
        let (status, expected) = match op {
            0 => {
                let s = i.setup(0.0, Some(STOP));
                let ok = phase == Instantiated;
                if ok {
                    stop = true;
                } else {
                    fail(&mut phase);
                }
                (s, if ok { OK } else { ERROR })
            }
            1 => {
                let s = i.enter_init();
                let ok = phase == Instantiated;
                phase = if ok { Initialization } else { Error };
                (s, if ok { OK } else { ERROR })
            }
            2 => {
                let s = i.exit_init();
                let ok = phase == Initialization;
                if ok {
                    phase = StepComplete;
                    stepping = true;
                    time = 0.0;
                } else {
                    phase = Error;
                }
                (s, if ok { OK } else { ERROR })
            }
            3..=5 => {
                // a step: usually from the right point, sometimes not, and
                // rarely one of 1e308 s or of the largest double
                let huge = op == 4 && rng.below(8) == 0;
                let h = if huge {
                    [1e308, f64::MAX][rng.below(2) as usize]
                } else {
                    [0.004, 0.01, 0.017][rng.below(3) as usize]
                };
                let t = if op == 5 && rng.below(2) == 0 {
                    time + 1e-3
                } else {
                    time
                };
                // (after a huge step, time + 1e-3 is the time itself)
                let wrong = t != time;
                let s = i.do_step(t, h);
                let expected = if phase != StepComplete || wrong {
                    phase = Error;
                    ERROR
                } else if stop && time + h > STOP * (1.0 + 1e-9) {
                    phase = StepFailed;
                    time = STOP;
                    DISCARD
                } else if !(t + h).is_finite() {
                    phase = Error;
                    ERROR
                } else if t + h <= t {
                    // refused: the time would not advance; nothing changes
                    DISCARD
                } else if huge {
                    // exact for a component whose state settles, refused
                    // (nothing changes) where a number would overflow
                    if s == OK {
                        time = t + h;
                    }
                    if s == OK { OK } else { DISCARD }
                } else {
                    time = t + h;
                    OK
                };
                (s, expected)
            }
            6 => {
                let s = i.terminate();
                let ok = matches!(phase, StepComplete | StepFailed);
                phase = if ok { Terminated } else { Error };
                (s, if ok { OK } else { ERROR })
            }
            7 => {
                if rng.below(3) != 0 {
                    continue; // resets are rarer than the rest
                }
                let s = i.reset();
                phase = Instantiated;
                stepping = false;
                stop = false;
                time = 0.0;
                (s, OK)
            }
            8 => {
                let legal = matches!(phase, Initialization | StepComplete | StepFailed | Terminated)
                    || (phase == Error && stepping);
                if phase == Error && !stepping {
                    continue; // nothing defined to read
                }
                let mut y = [f64::NAN];
                let s = i.get_real_vr(&[vout], &mut y);
                if legal && s == OK {
                    assert!(y[0].is_finite(), "{context}: {output} = {}", y[0]);
                }
                if !legal {
                    phase = Error;
                }
                (s, if legal { OK } else { ERROR })
            }
            9 => {
                let x = (rng.below(200) as f64 - 100.0) * 0.01;
                let s = i.set_real_vr(&[vin], &[x]);
                let legal = matches!(phase, Instantiated | Initialization | StepComplete);
                if !legal {
                    phase = Error;
                }
                (s, if legal { OK } else { ERROR })
            }
            10 => {
                let st = i.get_state();
                made += 1;
                stored.push(Stored {
                    state: st,
                    phase,
                    time,
                    stepping,
                    stop,
                });
                (OK, OK)
            }
            _ => {
                if stored.is_empty() {
                    continue;
                }
                let k = rng.below(stored.len() as u32) as usize;
                let st = stored[k];
                if rng.below(4) == 0 {
                    // through bytes, as a master that writes states to disk
                    let bytes = i.serialize(st.state);
                    if rng.below(3) == 0 {
                        // first a forgery of them: one byte changed and the
                        // checksum made to match; refused, or restored (and
                        // then replaced by the genuine state below)
                        let room = forgeable(&bytes);
                        let at = room.start + rng.below(room.len() as u32) as usize;
                        let forged = forged_state(&bytes, at, bytes[at] ^ (1 + rng.below(255) as u8));
                        if let Ok(f) = i.deserialize(&forged) {
                            let s = i.set_state(f);
                            assert!(s == OK || s == ERROR, "{context}: a forged state (byte {at}): {s}");
                            assert_eq!(i.free_state(f), OK, "{context}");
                        }
                        i.take_log();
                    }
                    let back = i
                        .deserialize(&bytes)
                        .unwrap_or_else(|e| panic!("{context}: deserialize {e}"));
                    let s = i.set_state(back);
                    assert_eq!(i.free_state(back), OK, "{context}");
                    phase = st.phase;
                    time = st.time;
                    stepping = st.stepping;
                    stop = st.stop;
                    (s, OK)
                } else {
                    let s = i.set_state(st.state);
                    phase = st.phase;
                    time = st.time;
                    stepping = st.stepping;
                    stop = st.stop;
                    (s, OK)
                }
            }
        };
        assert_eq!(status, expected, "{context}: {:?}", i.take_log());
        i.take_log();
        if phase == StepComplete {
            let mut t = f64::NAN;
            unsafe {
                assert_eq!((fmu.fns.fmi2GetRealStatus)(i.c, 2, &mut t), OK, "{context}");
            }
            assert!(
                (t - time).abs() <= 1e-12,
                "{context}: the FMU is at {t}, the oracle at {time}"
            );
        }
    }
    // some states are freed, the rest go with the instance
    for s in stored.iter().step_by(2) {
        assert_eq!(i.free_state(s.state), OK);
    }
    made
}

#[test]
fn random_call_sequences_follow_the_standards_state_table() {
    let per_fmu: u64 = std::env::var("ISOLATOR_SEQUENCES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(150);
    let mut calls = 0;
    let mut states = 0;
    for (f, id) in ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"]
        .into_iter()
        .enumerate()
    {
        let fmu = load_built(id, "sequences");
        for s in 0..per_fmu {
            let seed = 1000 * f as u64 + s;
            let n = 40 + (s as usize % 5) * 20;
            states += run_sequence(&fmu, seed, n);
            calls += n;
        }
    }
    println!("{} sequences, {calls} calls, {states} FMU states", 4 * per_fmu);
}
