//! The text header of OctoMap's `.bt` and `.ot` files. It is parsed here, in Rust, with
//! the grammar of liboctomap's `AbstractOcTree::readHeader`, so that liboctomap is only
//! ever handed a tree body this crate has already checked.

/// First line of a `.bt` file (occupied / free bits only).
pub(crate) const BINARY_FIRST_LINE: &str = "# Octomap OcTree binary file";
/// First line of an `.ot` file (every node's full value).
pub(crate) const FULL_FIRST_LINE: &str = "# Octomap OcTree file";

/// How the tree body after the header is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// `.bt`: two bits per child (unknown, free, occupied, inner).
    Binary,
    /// `.ot`: each node's value, then a byte saying which children follow.
    Full,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FileHeader {
    pub encoding: Encoding,
    /// liboctomap's class name, e.g. `OcTree` or `ColorOcTree`.
    pub tree_type: String,
    /// Number of nodes the body holds, root included.
    pub size: usize,
    pub resolution: f64,
    /// Offset of the body: the byte after the `data` line.
    pub body_start: usize,
}

/// Reads the header at the start of `bytes`; the error says what is wrong with it.
pub(crate) fn parse_header(bytes: &[u8]) -> Result<FileHeader, String> {
    let first_line_end = bytes.iter().position(|&b| b == b'\n').unwrap_or(bytes.len());
    let first_line = &bytes[..first_line_end];
    let encoding = if first_line.starts_with(BINARY_FIRST_LINE.as_bytes()) {
        Encoding::Binary
    } else if first_line.starts_with(FULL_FIRST_LINE.as_bytes()) {
        Encoding::Full
    } else {
        return Err(format!("the first line is not {BINARY_FIRST_LINE:?} (.bt) or {FULL_FIRST_LINE:?} (.ot)"));
    };

    let mut tokens = Tokens { bytes, position: first_line_end };
    let mut tree_type = String::new();
    let mut size = 0;
    let mut resolution = 0.0;
    loop {
        let keyword = tokens.next().ok_or("the header ends before its `data` line")?;
        match keyword {
            b"data" => {
                tokens.skip_line();
                break;
            }
            b"id" => tree_type = tokens.value("id")?.to_owned(),
            b"size" => size = parse_value::<u32>("size", tokens.value("size")?)? as usize,
            b"res" => resolution = parse_value::<f64>("res", tokens.value("res")?)?,
            // Comments and keywords liboctomap does not know: it skips the line too.
            _ => tokens.skip_line(),
        }
    }

    if tree_type.is_empty() {
        return Err("the header has no `id` line".to_owned());
    }
    if tree_type == "1" {
        // The id of files written before liboctomap 1.0; it still reads them as OcTree.
        tree_type = "OcTree".to_owned();
    }
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(format!("the header's resolution {resolution} is not a finite number > 0"));
    }
    Ok(FileHeader { encoding, tree_type, size, resolution, body_start: tokens.position })
}

fn parse_value<T: std::str::FromStr>(keyword: &str, text: &str) -> Result<T, String> {
    text.parse().map_err(|_| format!("the header's {keyword} {text:?} is not a valid number"))
}

/// Whitespace-separated tokens, as C++'s `stream >> std::string` yields them.
struct Tokens<'a> {
    bytes: &'a [u8],
    position: usize,
}

impl<'a> Tokens<'a> {
    fn next(&mut self) -> Option<&'a [u8]> {
        let rest = &self.bytes[self.position..];
        let start = self.position + rest.iter().position(|b| !is_c_space(*b))?;
        let length = self.bytes[start..].iter().position(|b| is_c_space(*b)).unwrap_or(self.bytes.len() - start);
        self.position = start + length;
        Some(&self.bytes[start..self.position])
    }

    fn value(&mut self, keyword: &str) -> Result<&'a str, String> {
        let token = self.next().ok_or_else(|| format!("the header ends after `{keyword}`"))?;
        std::str::from_utf8(token).map_err(|_| format!("the header's {keyword} is not text"))
    }

    /// Moves past the next newline (or to the end).
    fn skip_line(&mut self) {
        let rest = &self.bytes[self.position..];
        self.position += rest.iter().position(|&b| b == b'\n').map_or(rest.len(), |newline| newline + 1);
    }
}

/// C's `isspace` in the "C" locale.
fn is_c_space(byte: u8) -> bool {
    matches!(byte, b' ' | b'\t' | b'\n' | b'\x0b' | b'\x0c' | b'\r')
}

#[cfg(test)]
mod tests {
    use super::*;

    const WRITTEN_BY_OCTOMAP: &[u8] = b"# Octomap OcTree binary file\n\
        # (feel free to add / change comments, but leave the first line as it is!)\n\
        #\nid OcTree\nsize 171287\nres 0.1\ndata\n\x00\xff";

    #[test]
    fn reads_the_header_liboctomap_writes() {
        let header = parse_header(WRITTEN_BY_OCTOMAP).unwrap();
        assert_eq!(header.encoding, Encoding::Binary);
        assert_eq!(header.tree_type, "OcTree");
        assert_eq!(header.size, 171_287);
        assert_eq!(header.resolution, 0.1);
        assert_eq!(&WRITTEN_BY_OCTOMAP[header.body_start..], b"\x00\xff");
    }

    #[test]
    fn accepts_what_liboctomap_tolerates() {
        let text = b"# Octomap OcTree file  (extra words)\n\
            #comment\nunknown keyword here\n  id   ColorOcTree\nres\n0.05\ndata  \n\x01";
        let header = parse_header(text).unwrap();
        assert_eq!(header.encoding, Encoding::Full);
        assert_eq!(header.tree_type, "ColorOcTree");
        assert_eq!(header.size, 0, "a missing size means 0, as in liboctomap");
        assert_eq!(header.resolution, 0.05);
        assert_eq!(&text[header.body_start..], b"\x01");
    }

    #[test]
    fn renames_the_legacy_id() {
        let header = parse_header(b"# Octomap OcTree file\nid 1\nres 0.2\ndata\n").unwrap();
        assert_eq!(header.tree_type, "OcTree");
    }

    #[test]
    fn rejects_broken_headers() {
        let cases: [(&[u8], &str); 7] = [
            (b"", "first line"),
            (b"# Octomap OcTree binari file\nid OcTree\nres 0.1\ndata\n", "first line"),
            (b"# Octomap OcTree binary file\nid OcTree\nres 0.1\n", "`data`"),
            (b"# Octomap OcTree binary file\nres 0.1\ndata\n", "`id`"),
            (b"# Octomap OcTree binary file\nid OcTree\ndata\n", "resolution 0"),
            (b"# Octomap OcTree binary file\nid OcTree\nres -1\ndata\n", "resolution -1"),
            (b"# Octomap OcTree binary file\nid OcTree\nsize x\ndata\n", "size \"x\""),
        ];
        for (text, expected) in cases {
            let error = parse_header(text).unwrap_err();
            assert!(error.contains(expected), "{error:?} should mention {expected:?}");
        }
    }
}
