//! The resource location as importers on this platform hand it over: the
//! spellings of `file:` URIs they use (drive letters on Windows), folders
//! with spaces and non-ASCII names, a config with Windows line endings, a
//! config another program holds open, and a resources folder that the
//! importer may delete while the instance lives (the FMU keeps no file
//! open). Runs on Linux and, cross-compiled, on Windows (under Wine).

use fmi_harness::*;
use std::path::Path;

/// Copies the unpacked FMU's resources into `dest/resources`, with the
/// config's line endings turned into CR LF.
fn copy_resources_crlf(fmu: &Fmu, dest: &Path) {
    let res = dest.join("resources");
    std::fs::create_dir_all(&res).unwrap();
    let text = std::fs::read_to_string(fmu.dir.join("resources/config.toml")).unwrap();
    assert!(!text.contains('\r'));
    std::fs::write(res.join("config.toml"), text.replace('\n', "\r\n")).unwrap();
}

fn instantiates(fmu: &Fmu, uri: &str) -> Result<(), Vec<LogMessage>> {
    let i = fmu.instantiate_with("res", &fmu.md.guid.clone(), 1, Some(uri))?;
    i.initialize(0.0);
    assert_eq!(i.do_step(0.0, 1e-3), OK);
    Ok(())
}

#[test]
fn every_spelling_of_the_resource_uri_an_importer_uses() {
    let fmu = load_default("uri");
    let dir = fmu.dir.join("resources");
    let canonical = file_uri(&dir);
    let mut spellings = vec![canonical.clone(), format!("{canonical}/")];
    let text = dir.to_string_lossy().into_owned();
    if cfg!(windows) {
        // C:\…\resources → C:/…/resources
        let fwd = text.replace('\\', "/");
        spellings.extend([
            format!("file:/{fwd}"),
            format!("file://localhost/{fwd}/"),
            format!("file:///{}|{}", &fwd[..1], &fwd[2..]),
            format!("file:///{}", text),
            text.clone(),
        ]);
    } else {
        spellings.extend([
            format!("file:{text}/"),
            format!("file://localhost{text}/"),
            text.clone(),
        ]);
    }
    for uri in &spellings {
        instantiates(&fmu, uri).unwrap_or_else(|log| panic!("{uri}: {log:?}"));
    }
}

#[test]
fn a_folder_with_spaces_and_non_ascii_names_and_crlf_config() {
    let fmu = load_default("names");
    let scratch = Scratch::new("names");
    let dest = scratch.path().join("My Sims ü 振动 #1");
    copy_resources_crlf(&fmu, &dest);
    let uri = file_uri(&dest.join("resources"));
    assert!(
        uri.contains("%20") && uri.contains("%C3%BC") && uri.contains("%23"),
        "{uri}"
    );
    // the GUID is derived from the defaults the config gives: instantiating
    // proves the CR LF config was read to the same values
    instantiates(&fmu, &uri).unwrap_or_else(|log| panic!("{uri}: {log:?}"));
}

#[test]
fn the_fmu_holds_no_file_open_and_reads_a_config_others_hold_open() {
    let fmu = load_default("locks");
    let scratch = Scratch::new("locks");
    let dest = scratch.path().to_path_buf();
    copy_resources_crlf(&fmu, &dest);
    let config = dest.join("resources/config.toml");
    // another program reads the config at the same time (on Windows: a
    // handle that shares reading only, as editors and scanners open files)
    #[cfg(windows)]
    let held = {
        use std::os::windows::fs::OpenOptionsExt;
        std::fs::OpenOptions::new()
            .read(true)
            .share_mode(1)
            .open(&config)
            .unwrap()
    };
    #[cfg(not(windows))]
    let held = std::fs::File::open(&config).unwrap();
    let uri = file_uri(&dest.join("resources"));
    let i = fmu
        .instantiate_with("locks", &fmu.md.guid.clone(), 1, Some(&uri))
        .unwrap();
    drop(held);
    // the importer may clean up the unpacked resources while the instance
    // lives: the FMU keeps no handle (Windows refuses to delete open files)
    std::fs::remove_dir_all(dest.join("resources")).expect("the FMU holds a file of resources/ open");
    i.initialize(0.0);
    assert_eq!(i.do_step(0.0, 1e-3), OK);
    drop(i);
}

#[test]
fn a_location_that_cannot_be_opened_is_refused_with_the_reason() {
    let fmu = load_default("refused");
    let guid = fmu.md.guid.clone();
    let missing = if cfg!(windows) {
        "file:///C:/no/such/folder/anywhere"
    } else {
        "file:///no/such/folder/anywhere"
    };
    for (uri, why) in [
        ("http://no.such.example/resources", "scheme"),
        ("no_such_folder", "not a URI"),
        (missing, "config.toml"),
    ] {
        let Err(log) = fmu.instantiate_with("x", &guid, 1, Some(uri)) else {
            panic!("{uri} was accepted")
        };
        assert!(
            log.iter().any(|m| m.status == ERROR
                && m.message.contains(why)
                && m.message.contains("no")
                && m.message.contains("such")),
            "{uri}: {log:?}"
        );
    }
}

/// `resources/defaults.toml` in the excited SSP's source FMU: its own
/// defaults carry the config's excitation (a GUID of its own); a file that
/// says anything else is refused at instantiation, naming the file, the
/// line and the one setting there is.
#[test]
fn the_excited_sources_defaults_and_a_bad_defaults_file() {
    let ssp = fmi_harness::cosim::Ssp::load_scratch(
        &built("IsolatorSystemExcited.ssp"),
        fmi_harness::Scratch::new("excited"),
    )
    .unwrap();
    let k = ssp.components.iter().position(|c| c.name == "source").unwrap();
    let fmus = ssp.load_fmus().unwrap();
    let source = &fmus[k];
    let plain = load_built("RigidSource", "plain");
    assert_ne!(source.md.guid, plain.md.guid);
    let cfg = isolator_model::IsolatorConfig::paper();
    for (w, a) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
        .iter()
        .zip(cfg.excitation.amplitude)
    {
        let start = |f: &Fmu| -> f64 {
            let v = f.md.variable(&format!("excitation.{w}")).unwrap();
            v.real.as_ref().unwrap().start.as_deref().unwrap().parse().unwrap()
        };
        assert_eq!(start(source), a, "excitation.{w}");
        assert_eq!(start(&plain), 0.0, "excitation.{w} of the plain FMU");
    }
    let i = source.instantiate("excited").unwrap();
    i.initialize(0.0);
    assert_eq!(i.get_real(&["excitation.Fz"])[0], cfg.excitation.amplitude[2]);
    drop(i);
    std::fs::write(
        source.dir.join("resources/defaults.toml"),
        "# ok\nexcitation = \"zero\"\n",
    )
    .unwrap();
    let Err(log) = source.instantiate("bad") else {
        panic!("a defaults.toml with an unknown setting must give NULL")
    };
    assert!(
        log.iter()
            .any(|m| m.message.contains("defaults.toml line 2") && m.message.contains("excitation = \"config\"")),
        "{log:?}"
    );
}
