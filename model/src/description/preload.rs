//! The geometric stiffness of the static preload (docs/model.md §3.1): the
//! part of the Hessian of the mount's exact potential energy at the static
//! equilibrium that the axial (elastic) stiffness leaves out.
//!
//! Coordinates `x = [u; θ; w]`: the source's translation u and small
//! rotation θ (rotation vector) at its centre of mass c, and the transverse
//! displacements w_i (+z) of the six bottom joints. Limb i runs from its
//! bottom joint A_i to its top joint B_j; `d_i = B_j(x) − A_i(x)`, with
//! `δd_i = δu − [r_i]× δθ − e_z δw_i` to first order (`r_i = B_j − c`) and
//! `½ (θ·r_i) θ − ½ |θ|² r_i` to second order in θ. Its potential
//! `½ k_i (|d_i| − ℓ_i)²` has the gradient `f_i S_i` in d (f_i the axial
//! force, tension positive) and the Hessian `k_i S_i S_iᵀ + (f_i/L_i)(I − S_i S_iᵀ)`.
//! The total Hessian of springs and gravity at the equilibrium is therefore
//!
//! `K = Σ_i T_iᵀ [k_i S_i S_iᵀ + (f_i/L_i)(I − S_i S_iᵀ)] T_i + blkdiag(0, K_θθ, 0)`,
//! `K_θθ = Σ_i f_i [½ (r_i S_iᵀ + S_i r_iᵀ) − (S_i·r_i) I]`,
//!
//! with `T_i = [I, −[r_i]×, −e_z e_iᵀ]`. The first term is the model's axial
//! stiffness (J_S, D of §3); the rest, linear in the preload f⁰ = G⁻¹ W_g
//! (Eq. 11), is the geometric stiffness returned here. Gravity, acting at c
//! about which θ is taken, adds nothing: its potential is linear in u.
//!
//! On a foundation whose joints move in x, y and z (a modal one) w becomes
//! the joints' displacements `u_A,i` (18), `δd_i = δu − [r_i]× δθ − δu_A,i`
//! and `T_i = [I, −[r_i]×, −I at joint i]`: the same sum over 24
//! coordinates ([`geometric_stiffness_xyz`]), whose joints' z rows and
//! columns are the transverse one's.

use crate::geometry::Geometry;
use nalgebra::{ComplexField, Matrix3, SMatrix, Vector3, Vector6};

/// The geometric stiffness over `x = [u; θ; w]` (12 × 12, symmetric): N/m,
/// N, N·m/rad in the blocks as the coordinates give.
pub type GeometricStiffness = SMatrix<f64, 12, 12>;

/// `[r]×`, the cross-product matrix: `[r]× v = r × v`.
pub(crate) fn cross_matrix(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// The geometric stiffness over `x = [u; θ; u_A]` with the bottom joints'
/// displacements in x, y and z (`u_A,i` at columns `6 + 3i …`, 24 × 24): a
/// foundation whose joints move in three directions (a modal one).
pub type GeometricStiffnessXyz = SMatrix<f64, 24, 24>;

/// `Σ_i T_iᵀ (f_i/L_i)(I − S_i S_iᵀ) T_i + blkdiag(0, K_θθ, 0)` over N
/// coordinates, `T_i = [I, −[r_i]×, joint i's columns]` with the joint's
/// columns written by `joint(i, T_i)` (the module's formula).
fn assembled<const N: usize>(
    geometry: &Geometry,
    centre: &Vector3<f64>,
    f: &Vector6<f64>,
    joint: impl Fn(usize, &mut SMatrix<f64, 3, N>),
) -> SMatrix<f64, N, N> {
    let mut k = SMatrix::<f64, N, N>::zeros();
    for i in 0..6 {
        let s = geometry.S[i];
        let r = geometry.top[geometry.top_joint[i]] - centre;
        let lateral = (Matrix3::identity() - s * s.transpose()) * (f[i] / geometry.length[i]);
        let mut t = SMatrix::<f64, 3, N>::zeros();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cross_matrix(&r)));
        joint(i, &mut t);
        k += t.transpose() * lateral * t;
    }
    let mut rot = k.fixed_view_mut::<3, 3>(3, 3);
    rot += rotation_stiffness(geometry, centre, f);
    k
}

/// The geometric stiffness of the axial forces `f` (tension positive) in
/// the limbs of `geometry`, with rotations taken about `centre`
/// (docs/model.md §3.1; the module's formula), the joints moving along z.
pub fn geometric_stiffness(geometry: &Geometry, centre: &Vector3<f64>, f: &Vector6<f64>) -> GeometricStiffness {
    let ez = Vector3::new(0.0, 0.0, 1.0);
    // T_i = [I, −[r]×, −e_z at column 6 + i]
    assembled::<12>(geometry, centre, f, |i, t| {
        t.fixed_view_mut::<3, 1>(0, 6 + i).copy_from(&(-ez));
    })
}

/// [`geometric_stiffness`] with the joints moving in x, y and z (a modal
/// foundation, docs/foundations.md): `T_i = [I, −[r]×, −I at columns
/// 6 + 3i …]`. Its rows and columns of the joints' z are
/// [`geometric_stiffness`]'s of w.
pub fn geometric_stiffness_xyz(geometry: &Geometry, centre: &Vector3<f64>, f: &Vector6<f64>) -> GeometricStiffnessXyz {
    assembled::<24>(geometry, centre, f, |i, t| {
        t.fixed_view_mut::<3, 3>(0, 6 + 3 * i)
            .copy_from(&(-Matrix3::identity()));
    })
}

/// `K_θθ = Σ_i f_i [½ (r_i S_iᵀ + S_i r_iᵀ) − (S_i·r_i) I]` (`r_i = B_j − c`):
/// the second-order rotation of the lever arms under the axial forces `f`,
/// the part of [`geometric_stiffness`] that acts on the source's rotation
/// alone (docs/model.md §3.1). Symmetric, N·m/rad.
pub fn rotation_stiffness(geometry: &Geometry, centre: &Vector3<f64>, f: &Vector6<f64>) -> Matrix3<f64> {
    let mut k = Matrix3::zeros();
    for i in 0..6 {
        let s = geometry.S[i];
        let r = geometry.top[geometry.top_joint[i]] - centre;
        k += ((r * s.transpose() + s * r.transpose()) * 0.5 - Matrix3::identity() * s.dot(&r)) * f[i];
    }
    k
}

/// The source's 6 × 6 block of [`geometric_stiffness`] (the mount on a
/// rigid base, `w = 0`), at c.
pub fn source_block(k: &GeometricStiffness) -> nalgebra::Matrix6<f64> {
    k.fixed_view::<6, 6>(0, 0).into_owned()
}

/// Limb i's static force `f⁰ S` turned by the displacement of its ends, at
/// `x = [u; θ; w]` (displacements or their complex amplitudes): with the
/// relative displacement `δd = δu + θ × r − e_z w` (`r = B_j − c`, `w` the
/// transverse displacement of A_i), the turned force on the foundation at
/// A_i `δF = (f⁰/L)(I − S Sᵀ) δd`, and the moment of the static force as
/// A_i moves, `e_z w × f⁰ S` (docs/model.md §3.1). Returns `(δF, that moment)`.
pub fn turned_force<T: ComplexField<RealField = f64> + Copy>(
    s: &Vector3<f64>,
    arm: &Vector3<f64>,
    f0: f64,
    length: f64,
    du: &Vector3<T>,
    dth: &Vector3<T>,
    w: T,
) -> (Vector3<T>, Vector3<T>) {
    turned_force_xyz(s, arm, f0, length, du, dth, &Vector3::new(T::zero(), T::zero(), w))
}

/// [`turned_force`] for a joint that moves by `δA` in x, y and z:
/// `δd = δu + θ × r − δA`, `δF = (f⁰/L)(I − S Sᵀ) δd`, and the moment
/// `δA × f⁰ S`.
pub fn turned_force_xyz<T: ComplexField<RealField = f64> + Copy>(
    s: &Vector3<f64>,
    arm: &Vector3<f64>,
    f0: f64,
    length: f64,
    du: &Vector3<T>,
    dth: &Vector3<T>,
    da: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>) {
    let real = |v: &Vector3<f64>| v.map(T::from_real);
    let sc = real(s);
    let dd = *du + dth.cross(&real(arm)) - da;
    let df = (dd - sc * sc.dot(&dd)) * T::from_real(f0 / length);
    (df, da.cross(&(sc * T::from_real(f0))))
}
