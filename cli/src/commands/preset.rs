//! `isolator preset`: a shipped preset's TOML.

use super::*;

#[derive(Args)]
pub(crate) struct PresetArgs {
    /// Which preset.
    #[arg(default_value = "paper")]
    pub(crate) name: String,
}

/// Prints the preset `a.name`; refuses a `--config`, which it would not read.
pub(crate) fn preset(config: Option<&Path>, a: &PresetArgs) -> Result<(), Error> {
    if let Some(p) = config {
        return Err(Error::field(
            "--config",
            format!(
                "`isolator preset` prints the built-in paper preset and reads no config ({} was given)",
                p.display()
            ),
        ));
    }
    let presets = isolator_model::config::PRESETS;
    let Some((_, text)) = presets.iter().find(|(n, _)| *n == a.name) else {
        return Err(Error::field(
            "preset",
            format!(
                "no preset named \"{}\"; the presets are {}",
                a.name,
                presets.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
            ),
        ));
    };
    out!("{text}");
    Ok(())
}
