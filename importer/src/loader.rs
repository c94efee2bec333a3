//! What both importers stand on: the `file:` URI of a folder, safe
//! unpacking of an archive, scratch folders that clean up after
//! themselves, typed symbols of a loaded library, and the log that the
//! FMU's logger callbacks write into.

use std::ffi::{CStr, c_char, c_void};
use std::io::Read;
use std::path::{Component as PathPart, Path, PathBuf};
use std::sync::{Arc, Mutex};

pub(crate) type Str = *const c_char;

/// The `file:` URI of an absolute `path`, as an importer on this platform
/// builds it (RFC 8089): `file:///opt/x`, `file:///C:/Sim/x`,
/// `file://server/share/x`, every byte outside the unreserved characters
/// percent-encoded (spaces, `%`, `#`, non-ASCII as UTF-8).
pub fn file_uri(path: &Path) -> String {
    let text = path.to_string_lossy().into_owned();
    let (prefix, rest) = if cfg!(windows) {
        let t = text
            .strip_prefix(r"\\?\UNC\")
            .map(|r| format!(r"\\{r}"))
            .unwrap_or(text.clone());
        let t = t.strip_prefix(r"\\?\").map(str::to_string).unwrap_or(t);
        let t = t.replace('\\', "/");
        match t.strip_prefix("//") {
            Some(unc) => ("file://", unc.to_string()),
            None => ("file:///", t),
        }
    } else {
        ("file://", text)
    };
    let mut uri = String::from(prefix);
    for b in rest.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/:".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

// ------------------------------------------------------------ unpacking

/// The largest entry [`unpack`] inflates (an FMU's binaries are a few MB).
pub const MAX_ENTRY_BYTES: u64 = 256 << 20;
/// The largest total [`unpack`] inflates.
pub const MAX_TOTAL_BYTES: u64 = 1 << 30;

/// Extracts `fmu` into `dest` with the default limits ([`unpack_limited`]).
pub fn unpack(fmu: &Path, dest: &Path) -> Result<(), String> {
    unpack_limited(fmu, dest, MAX_ENTRY_BYTES, MAX_TOTAL_BYTES)
}

/// Extracts `fmu` into `dest`, all or nothing: every entry is checked
/// before anything is written — no path that would leave `dest` (absolute
/// paths, `..`, drive prefixes, backslashes), no symbolic link, no entry
/// larger than `max_entry` bytes, at most `max_total` in all — and the
/// sizes are enforced while inflating too (a header may lie). On any error
/// the files written so far are removed again.
pub fn unpack_limited(fmu: &Path, dest: &Path, max_entry: u64, max_total: u64) -> Result<(), String> {
    let file = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{}: not a zip archive: {e}", fmu.display()))?;
    let mut plan = Vec::new();
    let mut total = 0u64;
    for i in 0..zip.len() {
        let entry = zip.by_index(i).map_err(|e| e.to_string())?;
        let name = entry.name().map_err(|e| e.to_string())?.to_string();
        let rel = Path::new(&name);
        let safe = !name.is_empty()
            && !name.contains('\\')
            && rel
                .components()
                .all(|c| matches!(c, PathPart::Normal(_) | PathPart::CurDir));
        if !safe {
            return Err(format!(
                "{}: entry \"{name}\" would leave the extraction folder",
                fmu.display()
            ));
        }
        if entry.is_symlink() {
            return Err(format!("{}: entry \"{name}\" is a symbolic link", fmu.display()));
        }
        if entry.size() > max_entry {
            return Err(format!(
                "{}: entry \"{name}\" inflates to {} bytes, more than {max_entry}",
                fmu.display(),
                entry.size()
            ));
        }
        total += entry.size();
        if total > max_total {
            return Err(format!(
                "{}: the entries inflate to more than {max_total} bytes",
                fmu.display()
            ));
        }
        plan.push((i, rel.to_path_buf(), entry.is_dir()));
    }
    let existed = dest.exists();
    let mut written: Vec<PathBuf> = Vec::new();
    let result = (|| -> Result<(), String> {
        std::fs::create_dir_all(dest).map_err(|e| e.to_string())?;
        for (i, rel, is_dir) in plan {
            let out = dest.join(&rel);
            if is_dir {
                std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
                continue;
            }
            if let Some(p) = out.parent() {
                std::fs::create_dir_all(p).map_err(|e| e.to_string())?;
            }
            let entry = zip.by_index(i).map_err(|e| e.to_string())?;
            let mut data = Vec::new();
            entry
                .take(max_entry + 1)
                .read_to_end(&mut data)
                .map_err(|e| format!("{}: {}: {e}", fmu.display(), rel.display()))?;
            if data.len() as u64 > max_entry {
                return Err(format!(
                    "{}: entry \"{}\" inflates to more than {max_entry} bytes (its header says less)",
                    fmu.display(),
                    rel.display()
                ));
            }
            written.push(out.clone());
            std::fs::write(&out, data).map_err(|e| e.to_string())?;
        }
        Ok(())
    })();
    if result.is_err() {
        for f in &written {
            let _ = std::fs::remove_file(f);
        }
        if !existed {
            let _ = std::fs::remove_dir_all(dest);
        }
    }
    result
}

/// A fresh folder name under the system's temporary folder (nothing removes
/// it: for a test that unpacks by hand; [`Scratch`] is the owning kind).
pub fn scratch_dir(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "isolator-harness-{}-{tag}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A fresh folder under the system's temporary folder, removed with all it
/// holds when dropped (an unpacked FMU is 18 MB, an SSP 90 MB: a test run
/// unpacks some hundred of them).
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// A fresh folder name tagged `tag` (the folder itself is made by
    /// whoever unpacks into it).
    pub fn new(tag: &str) -> Scratch {
        Scratch(scratch_dir(tag))
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// One logged message.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// Status the FMU logged with.
    pub status: i32,
    /// Category.
    pub category: String,
    /// Text.
    pub message: String,
}

/// The log an instance's logger callback appends to.
pub type Log = Arc<Mutex<Vec<LogMessage>>>;

/// The text of a C string (empty for NULL).
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
pub(crate) unsafe fn text(p: Str) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: a NUL-terminated string, by the caller's contract
        unsafe { CStr::from_ptr(p).to_string_lossy().into_owned() }
    }
}

/// Appends one message to the log behind `env` (a [`Log`]'s mutex; nothing
/// for a NULL `env`): what the FMI 2.0 and FMI 3.0 logger callbacks share.
///
/// # Safety
/// `env` is NULL or the address of a live `Mutex<Vec<LogMessage>>`; the
/// strings are NULL or NUL-terminated.
pub(crate) unsafe fn record(env: *mut c_void, status: i32, category: Str, message: Str) {
    if env.is_null() {
        return;
    }
    // SAFETY: the caller's contract
    let (log, category, message) = unsafe { (&*(env as *const Mutex<Vec<LogMessage>>), text(category), text(message)) };
    if let Ok(mut l) = log.lock() {
        l.push(LogMessage {
            status,
            category,
            message,
        });
    }
}

/// One exported function of `lib`, typed by the caller.
pub(crate) unsafe fn symbol<T: Copy>(lib: &libloading::Library, name: &str) -> Result<T, String> {
    unsafe {
        let mut c = name.as_bytes().to_vec();
        c.push(0);
        let s: libloading::Symbol<T> = lib
            .get(c.as_slice())
            .map_err(|e| format!("{name} is not exported: {e}"))?;
        Ok(*s)
    }
}

/// The struct `$functions` of the named entry points of `$lib`, each
/// resolved by [`symbol`] (an error names the first one missing).
macro_rules! resolve {
    ($functions:ident, $lib:expr_2021, $($name:ident),* $(,)?) => {
        $functions { $($name: $crate::loader::symbol(&$lib, stringify!($name))?),* }
    };
}
pub(crate) use resolve;
