//! Reading a user's input file (run options, a scenario's or an
//! identification's CSV): only a regular file, and only up to
//! [`MAX_INPUT_BYTES`], so that a device (`/dev/zero`), a named pipe or a
//! runaway file gives an error instead of filling the memory or waiting
//! forever.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// Largest input file read [bytes]: 1 GiB, some ten million lines of CSV.
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// The text of the regular file at `path`, at most [`MAX_INPUT_BYTES`]
/// long; anything else is an error of kind `InvalidInput` that says what
/// the path is (`NotFound` and the like as the system gives them).
pub fn read_text(path: &Path) -> Result<String, Error> {
    read_text_within(path, MAX_INPUT_BYTES)
}

/// [`read_text`] with the limit `max_bytes`.
pub fn read_text_within(path: &Path, max_bytes: u64) -> Result<String, Error> {
    let bytes = read_within(path, max_bytes)?;
    // the words of std's read_to_string
    String::from_utf8(bytes).map_err(|_| Error::new(ErrorKind::InvalidData, "stream did not contain valid UTF-8"))
}

/// The bytes of the regular file at `path`, at most `max_bytes` of them.
pub fn read_within(path: &Path, max_bytes: u64) -> Result<Vec<u8>, Error> {
    // looked at before it is opened: opening a named pipe waits for a writer
    // (a directory is left to the system, whose error says so)
    let kind = std::fs::metadata(path)?.file_type();
    if !(kind.is_file() || kind.is_dir()) {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "is not a regular file (a device, a pipe or a socket); give a file",
        ));
    }
    let too_long = || Error::new(ErrorKind::InvalidInput, format!("is longer than {max_bytes} bytes, the most read"));
    let file = std::fs::File::open(path)?;
    if file.metadata()?.len() > max_bytes {
        return Err(too_long());
    }
    let mut bytes = Vec::new();
    // one byte past the limit tells a file that grew while it was read
    file.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_long());
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_within_the_limit_are_read() {
        let dir = std::env::temp_dir().join(format!("stewart-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a.csv");
        std::fs::write(&file, "t,x\n0,1\n").unwrap();
        assert_eq!(read_text(&file).unwrap(), "t,x\n0,1\n");
        let long = read_text_within(&file, 4).unwrap_err();
        assert_eq!(long.kind(), ErrorKind::InvalidInput);
        assert!(long.to_string().contains("longer than 4 bytes"), "{long}");
        assert_eq!(read_text(&dir).unwrap_err().kind(), ErrorKind::IsADirectory);
        // a device that never ends is refused without reading it
        let zero = read_text(Path::new("/dev/zero")).unwrap_err();
        assert!(zero.to_string().contains("not a regular file"), "{zero}");
        assert_eq!(read_text(&dir.join("missing")).unwrap_err().kind(), ErrorKind::NotFound);
        std::fs::write(&file, [0xff, 0xfe]).unwrap();
        assert_eq!(read_text(&file).unwrap_err().kind(), ErrorKind::InvalidData);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
