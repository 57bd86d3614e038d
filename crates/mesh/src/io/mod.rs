//! Import and export of [`Mesh`]es: the [`Format`] enum and [`write()`] dispatch, the
//! [`ReadLimits`], and what every writer shares (mesh validation, byte counting). Both
//! directions fail with [`crate::Error`]. [`write_cancellable`] writes as [`write()`] does and
//! stops with [`Error::Cancelled`] soon after its `frep::Cancel` is raised (at the next block
//! of bytes), so a job past its deadline does not go on writing a large file.
//!
//! Writers: OBJ, X3D, STL (binary and ASCII), PLY (binary) and glTF binary (`.glb`). Readers:
//! OBJ and STL. Readers take the whole input as a byte slice and refuse anything beyond their
//! [`ReadLimits`] before allocating for it, so an upload cannot make them exhaust memory.

mod glb;
mod obj;
mod ply;
mod stl;
#[cfg(test)]
mod testing;
mod x3d;

use std::fmt;
use std::io::{self, BufWriter, Read, Write};

use frep::Cancel;

use crate::topology::{check_finite, check_indices};
use crate::{Error, Location, Mesh};

pub use glb::write_glb;
pub use obj::{read_obj, write_obj};
pub use ply::write_ply;
pub use stl::{read_stl, write_stl_ascii, write_stl_binary};
pub use x3d::write_x3d;

/// A file format the writers produce. STL comes in two encodings, which share the extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    Obj,
    X3d,
    StlBinary,
    StlAscii,
    Ply,
    Glb,
}

impl Format {
    pub const ALL: [Format; 6] =
        [Format::Obj, Format::X3d, Format::StlBinary, Format::StlAscii, Format::Ply, Format::Glb];

    /// The format for a file extension or format name, ignoring case and a leading dot:
    /// `obj`, `x3d`, `stl` (binary), `stl-ascii`, `ply`, `glb`.
    pub fn from_extension(extension: &str) -> Option<Format> {
        let name = extension.strip_prefix('.').unwrap_or(extension).to_ascii_lowercase();
        Some(match name.as_str() {
            "obj" => Format::Obj,
            "x3d" => Format::X3d,
            "stl" => Format::StlBinary,
            "stl-ascii" => Format::StlAscii,
            "ply" => Format::Ply,
            "glb" => Format::Glb,
            _ => return None,
        })
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::X3d => "x3d",
            Format::StlBinary | Format::StlAscii => "stl",
            Format::Ply => "ply",
            Format::Glb => "glb",
        }
    }

    /// The IANA media type; PLY has none registered, so it goes out as plain bytes.
    pub fn mime_type(self) -> &'static str {
        match self {
            Format::Obj => "model/obj",
            Format::X3d => "model/x3d+xml",
            Format::StlBinary | Format::StlAscii => "model/stl",
            Format::Ply => "application/octet-stream",
            Format::Glb => "model/gltf-binary",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Obj => "OBJ",
            Format::X3d => "X3D",
            Format::StlBinary => "binary STL",
            Format::StlAscii => "ASCII STL",
            Format::Ply => "PLY",
            Format::Glb => "glTF binary",
        })
    }
}

/// Writes `mesh` in `format`, returning the number of bytes written. Fails with
/// [`Error::Invalid`] for a mesh that breaks the [`Mesh`] invariants (an index out of range, a
/// normal or colour list of the wrong length, a non-finite number), [`Error::TooLargeFor`] for
/// one too large for the format's counters, and [`Error::Io`] where the writer fails.
pub fn write<W: Write>(mesh: &Mesh, format: Format, writer: W) -> Result<u64, Error> {
    match format {
        Format::Obj => write_obj(mesh, writer),
        Format::X3d => write_x3d(mesh, writer),
        Format::StlBinary => write_stl_binary(mesh, writer),
        Format::StlAscii => write_stl_ascii(mesh, writer),
        Format::Ply => write_ply(mesh, writer),
        Format::Glb => write_glb(mesh, writer),
    }
}

/// [`write()`], stopping with [`Error::Cancelled`] once `cancel` is raised: the token is
/// looked at before every block of bytes reaches `writer` (the writers buffer 8 KiB).
pub fn write_cancellable<W: Write>(mesh: &Mesh, format: Format, writer: W, cancel: &Cancel) -> Result<u64, Error> {
    cancel.check()?;
    match write(mesh, format, Polled { inner: writer, cancel }) {
        Err(Error::Io(e)) if e.get_ref().is_some_and(|inner| inner.is::<StoppedWriting>()) => Err(Error::Cancelled),
        other => other,
    }
}

/// A writer that fails with [`StoppedWriting`] once its token is raised.
struct Polled<'a, W> {
    inner: W,
    cancel: &'a Cancel,
}

/// The I/O error of a write stopped by its token.
#[derive(Debug)]
struct StoppedWriting;

impl fmt::Display for StoppedWriting {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("writing was cancelled")
    }
}

impl std::error::Error for StoppedWriting {}

impl<W: Write> Write for Polled<'_, W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.cancel.is_cancelled() {
            return Err(io::Error::other(StoppedWriting));
        }
        self.inner.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// Reads an OBJ or STL mesh from `reader`, taking at most `limits.max_input_bytes`.
pub fn read<R: Read>(format: Format, reader: R, limits: &ReadLimits) -> Result<Mesh, Error> {
    if !matches!(format, Format::Obj | Format::StlBinary | Format::StlAscii) {
        return Err(Error::Unsupported(format));
    }
    let mut bytes = Vec::new();
    // One byte past the limit tells an input at the limit from one beyond it.
    reader.take(limits.max_input_bytes.saturating_add(1)).read_to_end(&mut bytes)?;
    match format {
        Format::Obj => read_obj(&bytes, limits),
        _ => read_stl(&bytes, limits),
    }
}

/// Bounds on what a reader accepts. The defaults allow meshes of ten million vertices and
/// triangles from inputs of up to 1 GiB, which keeps a reader's peak memory to a few GiB.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadLimits {
    /// The longest input accepted, checked before parsing starts.
    pub max_input_bytes: u64,
    /// The most vertices in the file (OBJ `v` and `vn` lines) and in the mesh built from it.
    pub max_vertices: usize,
    /// The most triangles, counted after polygons are split.
    pub max_triangles: usize,
}

impl ReadLimits {
    pub const DEFAULT: ReadLimits =
        ReadLimits { max_input_bytes: 1 << 30, max_vertices: 10_000_000, max_triangles: 10_000_000 };

    /// `max_vertices`, but never more than [`Mesh`]'s `u32` indices can number.
    fn indexable_vertices(&self) -> usize {
        self.max_vertices.min(u32::MAX as usize)
    }

    fn check_input(&self, bytes: &[u8]) -> Result<(), Error> {
        let limit = usize::try_from(self.max_input_bytes).unwrap_or(usize::MAX);
        check_limit(bytes.len(), limit, "input bytes")
    }
}

impl Default for ReadLimits {
    fn default() -> Self {
        ReadLimits::DEFAULT
    }
}

fn check_limit(count: usize, limit: usize, what: &'static str) -> Result<(), Error> {
    if count > limit {
        return Err(Error::TooLarge { what, count: count as u64, limit: limit as u64 });
    }
    Ok(())
}

/// The error of a reader that found its input broken at `at`.
fn malformed(format: &'static str, at: Location, message: impl Into<String>) -> Error {
    Error::Malformed { format, at, message: message.into() }
}

/// A number in a text format: finite, since no mesh has use for infinities or NaNs.
fn number(word: &[u8]) -> Result<f32, String> {
    std::str::from_utf8(word)
        .ok()
        .and_then(|text| text.parse::<f32>().ok())
        .filter(|value| value.is_finite())
        .ok_or_else(|| format!("`{}` is not a finite number", excerpt(word)))
}

/// A bounded, printable rendering of input bytes for error messages.
fn excerpt(word: &[u8]) -> String {
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(&word[..word.len().min(MAX)]);
    if word.len() > MAX {
        format!("{text}…")
    } else {
        text.into_owned()
    }
}

/// Refuses a mesh whose file would be invalid: writers call this before their first byte.
fn validate(mesh: &Mesh) -> Result<(), Error> {
    check_finite(mesh)?;
    check_indices(mesh)
}

/// A colour clamped into 0..1, since interpolated colours can overshoot by an ulp or so.
fn clamped(color: [f32; 3]) -> [f32; 3] {
    color.map(|c| c.clamp(0.0, 1.0))
}

/// `v` scaled to unit length, or zero when it has none to scale.
fn normalized(v: [f32; 3]) -> [f32; 3] {
    let length = v.iter().map(|c| c * c).sum::<f32>().sqrt();
    if length > 0.0 && length.is_finite() {
        v.map(|c| c / length)
    } else {
        [0.0; 3]
    }
}

/// The unit normal of a triangle CCW seen from outside, zero for a degenerate one.
fn facet_normal(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> [f32; 3] {
    let u: [f32; 3] = std::array::from_fn(|i| b[i] - a[i]);
    let v: [f32; 3] = std::array::from_fn(|i| c[i] - a[i]);
    normalized([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])
}

/// The buffered sink every writer writes through, counting the bytes for the caller.
struct Output<W: Write> {
    inner: BufWriter<W>,
    written: u64,
}

impl<W: Write> Output<W> {
    fn new(writer: W) -> Self {
        Output { inner: BufWriter::new(writer), written: 0 }
    }

    /// Flushes and returns the byte count: only then has everything reached the writer.
    fn finish(mut self) -> Result<u64, Error> {
        self.inner.flush()?;
        Ok(self.written)
    }
}

impl<W: Write> Write for Output<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.written += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use testing::{cube, icosphere};

    /// A writer that raises a token once it has taken `after` bytes.
    struct RaisesAfter {
        taken: Vec<u8>,
        after: usize,
        token: Cancel,
    }

    impl Write for RaisesAfter {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.taken.extend_from_slice(buf);
            if self.taken.len() >= self.after {
                self.token.cancel();
            }
            Ok(buf.len())
        }

        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_cancelled_write_stops_at_the_next_block_and_an_uncancelled_one_is_whole() {
        let mesh = icosphere(4);
        for format in Format::ALL {
            let mut whole = Vec::new();
            let n = write(&mesh, format, &mut whole).unwrap();
            let mut same = Vec::new();
            assert_eq!(write_cancellable(&mesh, format, &mut same, &Cancel::never()).unwrap(), n);
            assert_eq!(same, whole, "{format}");
            let token = Cancel::new();
            let mut sink = RaisesAfter { taken: Vec::new(), after: 1, token: token.clone() };
            let stopped = write_cancellable(&mesh, format, &mut sink, &token);
            assert!(matches!(stopped, Err(Error::Cancelled)), "{format}: {stopped:?}");
            assert!(
                sink.taken.len() <= 16 << 10 && sink.taken.len() < whole.len(),
                "{format}: {} of {} bytes written after the token was raised",
                sink.taken.len(),
                whole.len()
            );
        }
        assert!(matches!(
            write_cancellable(&mesh, Format::Obj, Vec::new(), &Cancel::with_timeout(std::time::Duration::ZERO)),
            Err(Error::Cancelled)
        ));
    }

    #[test]
    fn extensions_round_trip_and_names_are_case_blind() {
        for format in Format::ALL {
            let back = Format::from_extension(format.extension()).unwrap();
            assert_eq!(back.extension(), format.extension());
            assert!(!format.mime_type().is_empty());
        }
        assert_eq!(Format::from_extension(".GLB"), Some(Format::Glb));
        assert_eq!(Format::from_extension("stl-ascii"), Some(Format::StlAscii));
        assert_eq!(Format::from_extension("3mf"), None);
    }

    #[test]
    fn every_format_counts_the_bytes_it_writes() {
        for format in Format::ALL {
            for mesh in [cube(), icosphere(1), Mesh::default()] {
                let mut bytes = Vec::new();
                let written = write(&mesh, format, &mut bytes).unwrap();
                assert_eq!(written, bytes.len() as u64, "{format}");
                assert!(!bytes.is_empty(), "{format}");
            }
        }
    }

    #[test]
    fn writers_refuse_broken_meshes() {
        let mut past_end = cube();
        past_end.triangles[3][1] = 8;
        let mut short_normals = cube();
        short_normals.normals.pop();
        let mut nan = cube();
        nan.positions[2][0] = f32::NAN;
        for mesh in [past_end, short_normals, nan] {
            for format in Format::ALL {
                let mut bytes = Vec::new();
                let error = write(&mesh, format, &mut bytes).unwrap_err();
                assert!(matches!(error, Error::Invalid(_)), "{format}: {error}");
                assert!(bytes.is_empty(), "{format} wrote before validating");
            }
        }
    }

    #[test]
    fn files_written_read_back() {
        let mesh = icosphere(1);
        for format in [Format::Obj, Format::StlBinary, Format::StlAscii] {
            let mut file = tempfile::tempfile().unwrap();
            let written = write(&mesh, format, &mut file).unwrap();
            assert_eq!(file.metadata().unwrap().len(), written);
            io::Seek::rewind(&mut file).unwrap();
            let back = read(format, file, &ReadLimits::default()).unwrap();
            assert_eq!(back.triangle_count(), mesh.triangle_count(), "{format}");
            assert_eq!(back.bounds(), mesh.bounds(), "{format}");
        }
    }

    #[test]
    fn read_dispatches_and_bounds_the_input() {
        let mut bytes = Vec::new();
        write(&cube(), Format::StlBinary, &mut bytes).unwrap();
        let mesh = read(Format::StlBinary, bytes.as_slice(), &ReadLimits::default()).unwrap();
        assert_eq!(mesh.triangle_count(), 12);

        let small = ReadLimits { max_input_bytes: 100, ..ReadLimits::default() };
        let error = read(Format::StlBinary, bytes.as_slice(), &small).unwrap_err();
        assert!(matches!(error, Error::TooLarge { what: "input bytes", .. }), "{error}");
        assert!(matches!(read(Format::Ply, &b""[..], &ReadLimits::default()), Err(Error::Unsupported(Format::Ply))));
    }
}
