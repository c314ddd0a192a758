//! Reading input text files with a bound on their size, so that a path such as
//! `/dev/zero` (or a mistaken multi-gigabyte file) is an error instead of exhausting memory.

use std::io::Read;
use std::path::Path;

/// The largest input text file read: 256 MiB (the largest shipped URDF, Talos, is 40 kB).
pub const MAX_TEXT_FILE_BYTES: u64 = 256 << 20;

/// Read a UTF-8 text file of at most [`MAX_TEXT_FILE_BYTES`]. A longer file (or an endless
/// device) is an [`std::io::ErrorKind::InvalidData`] error saying so.
pub fn read_bounded(path: &Path) -> std::io::Result<String> {
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_TEXT_FILE_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_TEXT_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} MiB", MAX_TEXT_FILE_BYTES >> 20),
        ));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    #[cfg(unix)]
    #[test]
    fn an_endless_device_is_an_error_not_an_allocation_of_its_size() {
        let e = super::read_bounded(std::path::Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("larger than 256 MiB"), "{e}");
    }
}
