//! `Isolator.sweep`'s arrays, written in place: each frequency's response
//! goes straight into its row of every output array (no vector of
//! responses in between), the frequencies in chunks on the pool's threads.
//! Every point is the model's own solve (`Model::solve_each`), so the numbers do not depend on
//! the number of threads.

use isolator_model::documents::sweep_row;
use isolator_model::sweep::{SweepPoint, modulus};
use isolator_model::system::force_transmissibility;
use isolator_model::{C64, Error, Model, Response};
use nalgebra::Vector6;
use rayon::prelude::*;

/// Frequencies per task: large enough that a task's overhead is noise,
/// small enough that both cores get work on a short sweep.
const CHUNK: usize = 128;

/// The arrays of a sweep of `n` frequencies, row-major: `(n, 6)` for the
/// complex amplitudes and the force transmissibility — `(n, 6, 3)` for the
/// joints' velocities and forces on a modal foundation, whose joints move
/// in three directions — `(n, width)` for the table of `isolator sweep`'s
/// columns.
pub(crate) struct Arrays {
    /// 3 where the joints move in three directions, else 1.
    pub per_joint: usize,
    pub frequency: Vec<f64>,
    pub power_in: Vec<f64>,
    pub power_out: Vec<f64>,
    pub power_dissipated: Vec<f64>,
    pub transmissibility: Vec<f64>,
    pub axial_force: Vec<C64>,
    pub source_velocity: Vec<C64>,
    pub joint_velocity: Vec<C64>,
    pub joint_force: Vec<C64>,
    pub transmitted: Vec<C64>,
    pub force_transmissibility: Vec<f64>,
    pub table: Vec<f64>,
}

/// One chunk's rows of every array.
struct Rows<'a> {
    first: usize,
    per_joint: usize,
    frequency: &'a mut [f64],
    power_in: &'a mut [f64],
    power_out: &'a mut [f64],
    power_dissipated: &'a mut [f64],
    transmissibility: &'a mut [f64],
    axial_force: &'a mut [C64],
    source_velocity: &'a mut [C64],
    joint_velocity: &'a mut [C64],
    joint_force: &'a mut [C64],
    transmitted: &'a mut [C64],
    force_transmissibility: &'a mut [f64],
    table: &'a mut [f64],
}

/// Splits the first `k` rows off `rows` (`width` values per table row).
fn split(rows: Rows<'_>, k: usize, width: usize) -> (Rows<'_>, Rows<'_>) {
    let (f, f2) = rows.frequency.split_at_mut(k);
    let (pi, pi2) = rows.power_in.split_at_mut(k);
    let (po, po2) = rows.power_out.split_at_mut(k);
    let (pd, pd2) = rows.power_dissipated.split_at_mut(k);
    let (tp, tp2) = rows.transmissibility.split_at_mut(k);
    let (af, af2) = rows.axial_force.split_at_mut(6 * k);
    let (sv, sv2) = rows.source_velocity.split_at_mut(6 * k);
    let (jv, jv2) = rows.joint_velocity.split_at_mut(6 * rows.per_joint * k);
    let (jf, jf2) = rows.joint_force.split_at_mut(6 * rows.per_joint * k);
    let (tw, tw2) = rows.transmitted.split_at_mut(6 * k);
    let (tf, tf2) = rows.force_transmissibility.split_at_mut(6 * k);
    let (t, t2) = rows.table.split_at_mut(width * k);
    (
        Rows {
            first: rows.first,
            per_joint: rows.per_joint,
            frequency: f,
            power_in: pi,
            power_out: po,
            power_dissipated: pd,
            transmissibility: tp,
            axial_force: af,
            source_velocity: sv,
            joint_velocity: jv,
            joint_force: jf,
            transmitted: tw,
            force_transmissibility: tf,
            table: t,
        },
        Rows {
            first: rows.first + k,
            per_joint: rows.per_joint,
            frequency: f2,
            power_in: pi2,
            power_out: po2,
            power_dissipated: pd2,
            transmissibility: tp2,
            axial_force: af2,
            source_velocity: sv2,
            joint_velocity: jv2,
            joint_force: jf2,
            transmitted: tw2,
            force_transmissibility: tf2,
            table: t2,
        },
    )
}

impl Rows<'_> {
    /// Writes the response `r` into row `i` of the chunk; `row` is scratch.
    fn write(&mut self, i: usize, r: &Response, force: &Vector6<C64>, width: usize, row: &mut Vec<f64>) {
        self.frequency[i] = r.frequency_hz;
        self.power_in[i] = r.power_in;
        self.power_out[i] = r.power_out;
        self.power_dissipated[i] = r.power_dissipated;
        self.transmissibility[i] = r.transmissibility;
        let six = 6 * i..6 * i + 6;
        self.axial_force[six.clone()].copy_from_slice(r.axial_force.as_slice());
        self.source_velocity[six.clone()].copy_from_slice(r.source_velocity.as_slice());
        if self.per_joint == 3 {
            for j in 0..6 {
                let at = 18 * i + 3 * j..18 * i + 3 * j + 3;
                self.joint_velocity[at.clone()].copy_from_slice(r.joint_velocity_xyz[j].as_slice());
                self.joint_force[at].copy_from_slice(r.joint_force_xyz[j].as_slice());
            }
        } else {
            self.joint_velocity[six.clone()].copy_from_slice(r.joint_velocity.as_slice());
            self.joint_force[six.clone()].copy_from_slice(r.joint_force.as_slice());
        }
        self.transmitted[six.clone()].copy_from_slice(r.transmitted_wrench.as_slice());
        // |W_C,k| as the command's table takes it (sqrt of the norm's square)
        let w = r.transmitted_wrench.map(|z| modulus(&z));
        for (slot, t) in self.force_transmissibility[six]
            .iter_mut()
            .zip(force_transmissibility(force, &w))
        {
            *slot = t.unwrap_or(f64::NAN);
        }
        sweep_row(&SweepPoint::from(r), force, row);
        self.table[width * i..width * (i + 1)].copy_from_slice(row);
    }
}

/// How many directions a joint's velocity and force have in the arrays: 3
/// on a modal foundation, 1 (z) on the others.
pub(crate) fn per_joint(model: &Model) -> usize {
    model.joint_dofs() / 6
}

/// Whether every number of `r` is finite.
pub(crate) fn finite(r: &Response) -> bool {
    let c = |z: &C64| z.re.is_finite() && z.im.is_finite();
    r.source_velocity.iter().all(c)
        && r.axial_force.iter().all(c)
        && r.joint_velocity_xyz.iter().all(|v| v.iter().all(c))
        && r.joint_force_xyz.iter().all(|v| v.iter().all(c))
        && r.transmitted_wrench.iter().all(c)
        && [r.power_in, r.power_out, r.power_dissipated, r.transmissibility]
            .iter()
            .all(|x| x.is_finite())
}

/// What stops a sweep at a frequency: the model's error there, or a
/// response that left double precision.
pub(crate) enum Stop {
    Failed(Error),
    Overflow(f64),
}

/// Solves `model` at every frequency of `freqs` on the current pool's
/// threads, the table `width` columns wide (`sweep_columns(force)`); the
/// first frequency (in the order given) that fails stops it.
pub(crate) fn sweep(model: &Model, freqs: &[f64], force: &Vector6<C64>, width: usize) -> Result<Arrays, Stop> {
    let n = freqs.len();
    let zero = C64::new(0.0, 0.0);
    let per_joint = per_joint(model);
    let mut a = Arrays {
        per_joint,
        frequency: vec![0.0; n],
        power_in: vec![0.0; n],
        power_out: vec![0.0; n],
        power_dissipated: vec![0.0; n],
        transmissibility: vec![0.0; n],
        axial_force: vec![zero; 6 * n],
        source_velocity: vec![zero; 6 * n],
        joint_velocity: vec![zero; 6 * per_joint * n],
        joint_force: vec![zero; 6 * per_joint * n],
        transmitted: vec![zero; 6 * n],
        force_transmissibility: vec![0.0; 6 * n],
        table: vec![0.0; width * n],
    };
    let mut chunks = Vec::with_capacity(n.div_ceil(CHUNK));
    let mut rest = Rows {
        first: 0,
        per_joint,
        frequency: &mut a.frequency,
        power_in: &mut a.power_in,
        power_out: &mut a.power_out,
        power_dissipated: &mut a.power_dissipated,
        transmissibility: &mut a.transmissibility,
        axial_force: &mut a.axial_force,
        source_velocity: &mut a.source_velocity,
        joint_velocity: &mut a.joint_velocity,
        joint_force: &mut a.joint_force,
        transmitted: &mut a.transmitted,
        force_transmissibility: &mut a.force_transmissibility,
        table: &mut a.table,
    };
    while rest.frequency.len() > CHUNK {
        let (head, tail) = split(rest, CHUNK, width);
        chunks.push(head);
        rest = tail;
    }
    chunks.push(rest);
    // each chunk stops at its first failure; the earliest one is reported
    let failure = chunks
        .into_par_iter()
        .filter_map(|mut rows| {
            let mut row = Vec::with_capacity(width);
            let first = rows.first;
            // four frequencies per pass over a modal foundation's modes
            model
                .solve_each(&freqs[first..first + rows.frequency.len()], force, |i, r| {
                    let k = first + i;
                    match r {
                        Ok(r) if finite(&r) => {
                            rows.write(i, &r, force, width, &mut row);
                            Ok(())
                        }
                        Ok(_) => Err((k, Stop::Overflow(freqs[k]))),
                        Err(e) => Err((k, Stop::Failed(e))),
                    }
                })
                .err()
        })
        .min_by_key(|(k, _)| *k);
    match failure {
        Some((_, stop)) => Err(stop),
        None => Ok(a),
    }
}
