//! `fmuResourceLocation` → the folder to read `config.toml` from.
//!
//! FMI 2.0 §2.1.5 passes the resources folder as a URI (RFC 3986, `file`
//! scheme, RFC 8089). Importers spell it in many ways, and on Windows the
//! URI names a drive or a network share, not a POSIX path:
//!
//! | importer gives | POSIX folder | Windows folder |
//! |---|---|---|
//! | `file:///opt/x/resources` | `/opt/x/resources` | — |
//! | `file:/opt/x/resources`, `file://localhost/opt/x` | `/opt/x…` | — |
//! | `file:///C:/Sim/My%20FMU/resources/` | — | `C:\Sim\My FMU\resources\` |
//! | `file:/C:/…`, `file://localhost/C:/…`, `file:///C|/…` | — | `C:\…` |
//! | `file:////tmp/x/resources` (an empty host, the path `//tmp/x/…`) | `/tmp/x/resources` | `\\tmp\x\resources` |
//! | `file://server/share/x`, `file:////server/share/x` | — | `\\server\share\x` |
//!
//! Percent-escapes are decoded as UTF-8 bytes (`%C3%BC` is `ü`); a bare
//! absolute path (no scheme, as a few older importers pass) is taken as it
//! is. Anything else is refused with the reason, never guessed at.

/// The rules of one operating system's paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathStyle {
    /// Linux and macOS: `/`-rooted paths; a URI host other than `localhost`
    /// cannot be opened.
    Posix,
    /// Windows: drive letters and UNC shares, `\` separators.
    Windows,
}

impl PathStyle {
    /// The style of the platform this binary runs on.
    pub const NATIVE: PathStyle = if cfg!(windows) {
        PathStyle::Windows
    } else {
        PathStyle::Posix
    };
}

fn percent_decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| {
                    format!(
                        "\"{}\" is not a percent-escape (%XX, two hex digits)",
                        &s[i..s.len().min(i + 3)]
                    )
                })?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "its percent-escapes do not decode to UTF-8".to_string())
}

/// `C:` or `C|` at the start of `p` (the drive letter of a Windows path).
fn drive(p: &str) -> Option<char> {
    let mut c = p.chars();
    match (c.next(), c.next()) {
        (Some(l), Some(':' | '|')) if l.is_ascii_alphabetic() => Some(l),
        _ => None,
    }
}

/// The native folder named by resource location `uri` under `style`.
pub fn resource_folder_in(uri: &str, style: PathStyle) -> Result<String, String> {
    let bare_absolute = match style {
        PathStyle::Posix => uri.starts_with('/'),
        PathStyle::Windows => drive(uri).is_some() && uri[2..].starts_with(['/', '\\']) || uri.starts_with("\\\\"),
    };
    if bare_absolute {
        return Ok(uri.to_string());
    }
    let scheme_end = uri
        .find(':')
        .filter(|&i| i > 0)
        .ok_or("it is not a URI (no scheme such as file:)")?;
    if !uri[..scheme_end].eq_ignore_ascii_case("file") {
        return Err(format!(
            "its scheme is \"{}\"; only file: URIs name a folder",
            &uri[..scheme_end]
        ));
    }
    let rest = &uri[scheme_end + 1..];
    if rest.contains(['?', '#']) {
        return Err("a file: URI with a query or fragment is not a folder".into());
    }
    // split the authority (host) from the path
    let (host, path) = if let (PathStyle::Windows, Some(r)) = (style, rest.strip_prefix("////")) {
        // file:////server/share: a UNC path written into the path part (a
        // Windows convention; on POSIX a path that begins with // is local)
        let (h, p) = r.split_once('/').unwrap_or((r, ""));
        (h.to_string(), format!("/{p}"))
    } else if let Some(r) = rest.strip_prefix("//") {
        match r.find('/') {
            Some(k) => (r[..k].to_string(), r[k..].to_string()),
            None => (r.to_string(), "/".to_string()),
        }
    } else {
        (String::new(), rest.to_string())
    };
    let host = if host.eq_ignore_ascii_case("localhost") {
        String::new()
    } else {
        host
    };
    let path = percent_decode(&path)?;
    let host = percent_decode(&host)?;
    if !path.starts_with('/') {
        return Err("its path is not absolute".into());
    }
    if path.contains('\0') || host.contains('\0') {
        return Err("it contains a NUL character".into());
    }
    match style {
        PathStyle::Posix => {
            if !host.is_empty() {
                return Err(format!(
                    "it names the host \"{host}\"; only local folders can be opened"
                ));
            }
            // file:////tmp/x (an empty authority and the path //tmp/x, as
            // containers write it): the local /tmp/x
            Ok(format!("/{}", path.trim_start_matches('/')))
        }
        PathStyle::Windows => {
            let p = path.replace('/', "\\");
            if !host.is_empty() {
                return Ok(format!("\\\\{host}{p}"));
            }
            let tail = &path[1..];
            match drive(tail) {
                Some(l) => Ok(format!("{l}:{}", &p[3..])),
                None => Err("it names no drive (file:///C:/…) and no server (file://server/share/…)".into()),
            }
        }
    }
}

/// The folder named by `uri` on this platform.
pub fn resource_folder(uri: &str) -> Result<std::path::PathBuf, String> {
    resource_folder_in(uri, PathStyle::NATIVE).map(std::path::PathBuf::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn posix(u: &str) -> Result<String, String> {
        resource_folder_in(u, PathStyle::Posix)
    }
    fn win(u: &str) -> Result<String, String> {
        resource_folder_in(u, PathStyle::Windows)
    }

    #[test]
    fn posix_spellings() {
        for u in [
            "file:///opt/fmu/resources",
            "file:/opt/fmu/resources",
            "file://localhost/opt/fmu/resources",
            "FILE:///opt/fmu/resources",
            "/opt/fmu/resources",
            // as fmu-manipulation-toolbox's container passes it
            "file:////opt/fmu/resources",
            "file://///opt/fmu/resources",
        ] {
            assert_eq!(posix(u).as_deref(), Ok("/opt/fmu/resources"), "{u}");
        }
        assert_eq!(
            posix("file:///tmp/My%20FMU/r%C3%A9sum%C3%A9/").as_deref(),
            Ok("/tmp/My FMU/résumé/")
        );
        assert!(posix("file://server/share/x").unwrap_err().contains("server"));
    }

    #[test]
    fn windows_spellings() {
        for u in [
            "file:///C:/Sim/My%20FMU/resources/",
            "file:/C:/Sim/My%20FMU/resources/",
            "file://localhost/C:/Sim/My%20FMU/resources/",
            "file:///C|/Sim/My%20FMU/resources/",
            "file:///C:\\Sim\\My%20FMU\\resources\\",
            "C:\\Sim\\My FMU\\resources\\",
            "C:/Sim/My FMU/resources/",
        ] {
            let got = win(u).unwrap_or_else(|e| panic!("{u}: {e}"));
            assert_eq!(got.replace('/', "\\"), "C:\\Sim\\My FMU\\resources\\", "{u}");
        }
        assert_eq!(
            win("file:///d:/%E6%8C%AF%E5%8A%A8/%C3%BC").as_deref(),
            Ok("d:\\振动\\ü")
        );
        for u in [
            "file://fileserver/sims/iso/resources",
            "file:////fileserver/sims/iso/resources",
            "\\\\fileserver\\sims\\iso\\resources",
        ] {
            assert_eq!(win(u).as_deref(), Ok("\\\\fileserver\\sims\\iso\\resources"), "{u}");
        }
    }

    #[test]
    fn refusals_say_why() {
        for (u, why) in [
            ("http://example.com/r", "scheme"),
            ("resources", "not a URI"),
            ("file:relative/path", "not absolute"),
            ("file:///tmp/a%2", "percent-escape"),
            ("file:///tmp/a%zz", "percent-escape"),
            ("file:///tmp/%FF%FE", "UTF-8"),
            ("file:///tmp/x?y=1", "query"),
            ("file:///tmp/%00", "NUL"),
        ] {
            let e = posix(u).unwrap_err();
            assert!(e.contains(why), "{u}: {e}");
        }
        assert!(win("file:///Sim/resources").unwrap_err().contains("drive"));
    }
}
