//! `isolator static`: the axial force solution under the source's weight.

use super::*;

#[derive(Args)]
pub(crate) struct StaticArgs {
    /// A wrench Fx,Fy,Fz,Mx,My,Mz applied to the source at its centre of
    /// mass (N, N·m), solved in addition to the weight.
    #[arg(long, value_name = "Fx,Fy,Fz,Mx,My,Mz", allow_negative_numbers = true)]
    pub(crate) wrench: Option<String>,
    /// One JSON object (SI units; twists vx, vy, vz, ωx, ωy, ωz at the centre
    /// of mass): `mass`, `centre`, `condition_number`, `axial_force`,
    /// `limb_length`, `limb_strain`, `source_deflection`, `stiffness`; with
    /// `--wrench`, also `wrench` and `axial_force_under_wrench` (N, the
    /// wrench's alone, as the table's column).
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn statics(model: &Model, a: &StaticArgs) -> Result<(), Error> {
    let g = &model.geometry;
    let s = &model.source;
    // read first: refused in either mode
    let extra = match &a.wrench {
        Some(w) => Some(parse_six("--wrench", w)?),
        None => None,
    };
    let fw = extra.map(|w| {
        let w = Vector6::from_row_slice(&w);
        g.axial_forces(&isolator_model::geometry::wrench_about_origin(&s.centre, &w))
    });
    if a.json {
        let mut doc = isolator_model::documents::statics(model);
        if let (Some(w), Some(f), Some(obj)) = (extra, fw, doc.as_object_mut()) {
            obj.insert("wrench".into(), serde_json::json!(w));
            obj.insert("axial_force_under_wrench".into(), serde_json::json!(f.as_slice()));
        }
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| Error::field("static", e.to_string()))?
        );
        return Ok(());
    }
    outln!(
        "isolator \"{}\": static axial force solution (Eq. 11, f = G⁻¹ W)\n",
        model.config.name
    );
    outln!(
        "source: m = {:.6} kg, Ixx = Iyy = {:.6} kg·m², Izz = {:.6} kg·m², c = ({}, {}, {}) m",
        s.mass,
        s.inertia[0],
        s.inertia[2],
        short(s.centre.x),
        short(s.centre.y),
        short(s.centre.z)
    );
    outln!("G condition number (2-norm): {:.4}\n", g.condition_number);
    let weight = Vector6::new(
        0.0,
        0.0,
        s.mass * isolator_model::config::STANDARD_GRAVITY,
        0.0,
        0.0,
        0.0,
    );
    let f0 = g.axial_forces(&isolator_model::geometry::wrench_about_origin(&s.centre, &weight));
    out!("limb  top  length [m]  S_i (unit line vector, up)      f under weight [N]  joint mass [kg]");
    if fw.is_some() {
        out!("  f under wrench [N]");
    }
    outln!();
    for i in 0..6 {
        let si = g.S[i];
        out!(
            "  {}   B{}  {:.6}   ({:>9.6}, {:>9.6}, {:>9.6})   {:>14.6}      {:>10.6}",
            i + 1,
            g.top_joint[i] + 1,
            g.length[i],
            si.x,
            si.y,
            si.z,
            f0[i],
            model.joint_mass[i]
        );
        if let Some(fw) = &fw {
            out!("  {:>14.6}", fw[i]);
        }
        outln!();
    }
    outln!(
        "\nsum of joint masses {:.6} kg (source mass {:.6} kg); negative f is compression",
        model.joint_mass.iter().sum::<f64>(),
        s.mass
    );
    let st = static_state(model);
    outln!(
        "limb strain under the weight (elongation / length): {}",
        st.strain
            .iter()
            .map(|e| format!("{:+.1} %", 100.0 * e))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(d) = st.deflection {
        outln!(
            "source deflection under the weight on a rigid base: ({}) mm, ({}) mrad",
            (0..3)
                .map(|i| format!("{:.3}", 1e3 * d[i]))
                .collect::<Vec<_>>()
                .join(", "),
            (3..6)
                .map(|i| format!("{:.3}", 1e3 * d[i]))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    outln!(
        "eigenvalues of K + K_g (the mount's stiffness at c on a rigid base with the preload's geometric \
         stiffness): {}; {}",
        st.preload_eigenvalues
            .iter()
            .map(|x| format!("{x:.4e}"))
            .collect::<Vec<_>>()
            .join(", "),
        if st.stable {
            "stable"
        } else {
            "UNSTABLE (negative ones: the source would tip or buckle)"
        }
    );
    if let Some(w) = static_warnings(model) {
        outln!("\n{w}");
    }
    Ok(())
}
