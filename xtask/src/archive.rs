//! Writing archives: zip bytes that are the same for the same entries, and
//! files that are never seen half-written.

use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;

/// Zip archive bytes of `entries` (name, data, Unix mode), reproducibly.
pub fn zip_bytes(entries: &[(String, &[u8], u32)]) -> Result<Vec<u8>, String> {
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut z = zip::ZipWriter::new(&mut buf);
        for (name, data, mode) in entries {
            let opts = SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated)
                .last_modified_time(zip::DateTime::default())
                .unix_permissions(*mode);
            z.start_file(name.as_str(), opts).map_err(|e| e.to_string())?;
            z.write_all(data).map_err(|e| e.to_string())?;
        }
        z.finish().map_err(|e| e.to_string())?;
    }
    Ok(buf.into_inner())
}

/// Writes `bytes` to `path` through a temporary file (never half-written):
/// the project's one atomic writer, the `isolator` command's.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    isolator_cli::write_atomic(path, bytes).map_err(|e| e.to_string())
}
