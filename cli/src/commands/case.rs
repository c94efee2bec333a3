//! `isolator case`: one harmonic case.

use super::*;

#[derive(Args)]
pub(crate) struct CaseArgs {
    /// Excitation frequency, Hz (default: the config's).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub(crate) freq: Option<f64>,
    /// Excitation amplitude Fx,Fy,Fz,Mx,My,Mz at the centre of mass, N and N·m.
    #[arg(long, value_name = "Fx,Fy,Fz,Mx,My,Mz", allow_negative_numbers = true)]
    pub(crate) force: Option<String>,
    /// Print exactly one JSON object (complex numbers as [re, im]).
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn case(model: &Model, a: &CaseArgs) -> Result<(), Error> {
    let f = check_freq("--freq", a.freq.unwrap_or(model.config.excitation.frequency))?;
    let force = force_of(model, &a.force)?;
    let r = model.solve(f, &force)?;
    let all = r
        .force
        .iter()
        .chain(&r.source_velocity)
        .chain(&r.axial_force)
        .chain(&r.joint_velocity)
        .chain(&r.joint_force);
    let scalars = [r.power_in, r.power_out, r.power_dissipated, r.transmissibility];
    if all.flat_map(|z| [z.re, z.im]).chain(scalars).any(|x| !x.is_finite()) {
        return Err(overflow(a.force.is_some()));
    }
    if a.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&isolator_model::documents::case(model, &r)).expect("JSON of numbers")
        );
        return Ok(());
    }
    outln!("isolator \"{}\" at {} Hz", model.config.name, r.frequency_hz);
    outln!("(amplitude ∠ phase of e^{{jωt}}; SI units; z down; axial force + in tension)\n");
    outln!("source at its centre of mass");
    for k in 0..6 {
        outln!(
            "  {:<2} = {:>10}   {:<2} = {}  {}",
            WRENCH[k],
            format!("{}", r.force[k].re),
            TWIST[k],
            polar(&r.source_velocity[k]),
            TWIST_UNIT[k]
        );
    }
    if model.joint_dofs() == 18 {
        outln!(
            "\nlimb  top  axial force f [N]        joint  velocity z v_A,z [m/s]  force z on it F_A,z [N]\n\
             (a modal foundation: the joints move in x, y and z too; case --json gives all three)"
        );
    } else {
        outln!("\nlimb  top  axial force f [N]        joint  velocity v_C [m/s]     force on plate F_C [N]");
    }
    for i in 0..6 {
        outln!(
            "  {}   B{}  {}   A{}   {}   {}",
            i + 1,
            model.geometry.top_joint[i] + 1,
            polar(&r.axial_force[i]),
            i + 1,
            polar(&r.joint_velocity[i]),
            polar(&r.joint_force[i])
        );
    }
    outln!("\npower into the source      P_in   = {:.6e} W", r.power_in);
    outln!("power into the foundation  P_out  = {:.6e} W", r.power_out);
    outln!("power dissipated in limbs  P_diss = {:.6e} W", r.power_dissipated);
    // below 1e-15 (−150 dB) T_P is rounding of a foundation that takes no
    // power, whatever its sign
    if r.transmissibility > 1e-15 {
        outln!(
            "power transmissibility     T_P    = {:.6e} ({:.2} dB)",
            r.transmissibility,
            r.transmissibility_db()
        );
    } else {
        outln!(
            "power transmissibility     T_P    = {:.6e} (no dB: the foundation takes no power — lossless, to \
             rounding)",
            r.transmissibility
        );
    }
    Ok(())
}
