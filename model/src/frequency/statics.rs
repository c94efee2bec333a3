//! The static state under the source's weight on a rigid base (paper
//! Eq. 11 and Hooke's law per limb): what the linear model is linearised
//! about, and whether that is a small-strain state.

use crate::system::Model;
use nalgebra::{Matrix6, Vector6};

/// The static state of [`static_state`].
#[derive(Debug, Clone)]
pub struct StaticState {
    /// The weight as a wrench at the centre of mass, `[0, 0, m g, 0, 0, 0]`.
    pub weight: Vector6<f64>,
    /// Axial forces `f = G⁻¹ W` (Eq. 11), tension positive, N.
    pub axial: Vector6<f64>,
    /// Static strains `f_i / (k_i L_i)`, negative in compression.
    pub strain: [f64; 6],
    /// The mount's stiffness at the centre of mass, `K = J_Sᵀ diag(k) J_S`.
    pub stiffness: Matrix6<f64>,
    /// The source's linear deflection under its weight, `K⁻¹ W` (twist order
    /// at c), if K is regular.
    pub deflection: Option<Vector6<f64>>,
    /// The geometric stiffness of the preload at c on a rigid base, the
    /// source block of [`crate::preload::geometric_stiffness`]
    /// (docs/model.md §3.1), whether or not the model uses it.
    pub preload_stiffness: Matrix6<f64>,
    /// Eigenvalues of the symmetric `K + K_g`, ascending (N/m, N·m/rad
    /// mixed): the mount's stiffness at the equilibrium with its preload.
    pub preload_eigenvalues: [f64; 6],
    /// Whether `K + K_g` is positive definite: the source on its limbs is a
    /// stable equilibrium (on a rigid base) once the preload's geometric
    /// stiffness is counted.
    pub stable: bool,
}

/// The static state of `model` under the source's weight on a rigid base.
///
/// ```
/// use isolator_model::{statics::static_state, IsolatorConfig, Model};
///
/// let st = static_state(&Model::new(&IsolatorConfig::paper())?);
/// // the axial forces carry the weight: G f = W (Eq. 11)
/// assert!(st.axial.iter().all(|&f| f < 0.0), "all limbs in compression");
/// // the paper's soft limbs: strained by a third, unstable with the preload
/// assert!(st.strain.iter().any(|e| e.abs() > 0.3) && !st.stable);
/// # Ok::<(), isolator_model::Error>(())
/// ```
pub fn static_state(model: &Model) -> StaticState {
    let (g, s) = (&model.geometry, &model.source);
    let weight = Vector6::new(0.0, 0.0, s.mass * crate::config::STANDARD_GRAVITY, 0.0, 0.0, 0.0);
    let axial = g.axial_forces(&crate::geometry::wrench_about_origin(&s.centre, &weight));
    let k: [f64; 6] = std::array::from_fn(|i| model.config.limbs[i].stiffness);
    let strain = std::array::from_fn(|i| axial[i] / (k[i] * g.length[i]));
    let stiffness = model.J_S.transpose() * Matrix6::from_diagonal(&Vector6::from_row_slice(&k)) * model.J_S;
    let deflection = stiffness.try_inverse().map(|kinv| kinv * weight);
    let kg = crate::preload::geometric_stiffness(g, &s.centre, &axial);
    let preload_stiffness = crate::preload::source_block(&kg);
    let total = stiffness + preload_stiffness;
    let mut ev: Vec<f64> = ((total + total.transpose()) * 0.5)
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .collect();
    ev.sort_by(f64::total_cmp);
    let preload_eigenvalues: [f64; 6] = std::array::from_fn(|i| ev[i]);
    // positive definite, with a margin for the rounding of K + K_g
    let scale = ev.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let stable = preload_eigenvalues[0] > 1e-12 * scale;
    StaticState {
        weight,
        axial,
        strain,
        stiffness,
        deflection,
        preload_stiffness,
        preload_eigenvalues,
        stable,
    }
}

/// The warning when the mount is unstable once the preload's geometric
/// stiffness is counted (`K + K_g` not positive definite): the source would
/// tip or buckle sideways under its own weight, and a linear model about
/// that state (the paper's, which leaves K_g out) describes no real motion.
pub fn stability_warning(model: &Model, st: &StaticState) -> Option<String> {
    (!st.stable).then(|| {
        let n = st.preload_eigenvalues.iter().filter(|&&x| x <= 0.0).count();
        format!(
            "warning: with the geometric stiffness of its static preload the mount is unstable: {n} of the six \
             eigenvalues of its stiffness at the source's centre of mass on a rigid base (K + K_g) are negative \
             (the source would tip or buckle sideways under its weight){}; see isolator static and [limbs] \
             preload_stiffness",
            if model.preload.is_some() {
                "; the model includes it, so its free response grows"
            } else {
                ", which the paper's model leaves out"
            }
        )
    })
}

/// The static warnings of `model` ([`strain_warning`], then
/// [`stability_warning`]), one per line; `None` when there is none.
pub fn static_warnings(model: &Model) -> Option<String> {
    let st = static_state(model);
    let w: Vec<String> = [strain_warning(model, &st), stability_warning(model, &st)]
        .into_iter()
        .flatten()
        .collect();
    (!w.is_empty()).then(|| w.join("\n"))
}

/// The warning when the source's weight strains a limb by more than five
/// percent: the model is linear about the static equilibrium and assumes
/// small motions about it, which such a preload is not.
pub fn strain_warning(model: &Model, st: &StaticState) -> Option<String> {
    let (i, e) = st
        .strain
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    (e.abs() > 0.05).then(|| {
        format!(
            "warning: under the source's weight limb {} is {} by {:.0} % of its length ({:.1} mm): the model is \
             linear about the static equilibrium and assumes small strains; check the stiffness (N/m) and the \
             geometry (isolator static)",
            i + 1,
            if *e < 0.0 { "shortened" } else { "stretched" },
            100.0 * e.abs(),
            1e3 * (e * model.geometry.length[i]).abs()
        )
    })
}
