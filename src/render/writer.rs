//! The byte writer response bodies go through, and bodies written into a
//! buffer of exactly their size.
//!
//! The largest bodies (GeoJSON of 100,000 waypoints, a simulation of
//! 100,000 states) are tens of megabytes. A buffer grown by doubling holds,
//! while it grows for the last time, up to three times the body; a tree of
//! `serde_json::Value`s built first costs some twenty-five times. So
//! [`exact`] and [`json`] write a body twice with the same code: into a
//! [`Count`], which only adds up lengths, then into a buffer allocated once
//! at that length. Formatting twice costs time, about 2 ms a megabyte
//! through serde_json and less written directly; what a request holds is
//! the result it rendered and one body, never more.

use std::fmt;
use std::io;

use serde::{Serialize, Serializer};

use crate::error::ServiceError;

/// Where a body's bytes go: a buffer, or a count of them.
pub(crate) trait Sink {
    /// Appends `bytes`.
    fn put(&mut self, bytes: &[u8]);
}

impl Sink for Vec<u8> {
    #[inline]
    fn put(&mut self, bytes: &[u8]) {
        self.extend_from_slice(bytes);
    }
}

/// A sink that keeps only how many bytes were put into it.
#[derive(Debug, Default)]
pub(crate) struct Count(usize);

impl Sink for Count {
    #[inline]
    fn put(&mut self, bytes: &[u8]) {
        self.0 += bytes.len();
    }
}

/// Bytes into a [`Sink`], with serde_json's compact formatting of scalars
/// (shortest round-trip `f64`, plain integers) for JSON and Rust's
/// `Display` through [`fmt::Write`] for text.
pub(crate) struct Writer<'a> {
    out: &'a mut dyn Sink,
    integers: itoa::Buffer,
    floats: zmij::Buffer,
    /// Where [`Writer::record`] assembles its records, reused by each.
    scratch: [u8; MAX_RECORD_BYTES],
}

/// The longest record [`Writer::record`] assembles.
const MAX_RECORD_BYTES: usize = 256;

impl<'a> Writer<'a> {
    /// A writer into `out`.
    pub(crate) fn new(out: &'a mut dyn Sink) -> Self {
        Self {
            out,
            integers: itoa::Buffer::new(),
            floats: zmij::Buffer::new(),
            scratch: [0; MAX_RECORD_BYTES],
        }
    }

    /// Bytes as they are.
    #[inline]
    pub(crate) fn raw(&mut self, text: &[u8]) {
        self.out.put(text);
    }

    /// An integer, as JSON writes it.
    #[inline]
    pub(crate) fn integer(&mut self, value: u64) {
        self.out.put(self.integers.format(value).as_bytes());
    }

    /// As serde_json: the shortest round-trip form, `null` when not finite.
    #[inline]
    pub(crate) fn number(&mut self, value: f64) {
        if value.is_finite() {
            self.out.put(self.floats.format_finite(value).as_bytes());
        } else {
            self.out.put(b"null");
        }
    }

    /// `[x,y]`.
    #[inline]
    pub(crate) fn point(&mut self, [x, y]: [f64; 2]) {
        self.raw(b"[");
        self.number(x);
        self.raw(b",");
        self.number(y);
        self.raw(b"]");
    }

    /// A JSON string, escaped as serde_json escapes it.
    pub(crate) fn string(&mut self, value: &str) {
        self.serialize(value);
    }

    /// `value` as serde_json writes it.
    pub(crate) fn serialize<T: Serialize + ?Sized>(&mut self, value: &T) {
        // A sink cannot fail, and the values written here (strings, wire
        // types, `Value`s) have no map keys other than strings, the one
        // other way serde_json can fail.
        serde_json::to_writer(Io(&mut *self.out), value).expect("writing JSON into memory");
    }
}

impl Writer<'_> {
    /// One record of up to `N` bytes made of many short pieces (a waypoint
    /// is seven), assembled by `fill` in the writer's scratch and put into
    /// the sink in one piece: the sink is called once, not once per piece,
    /// and the pieces of known length are copied as fixed moves. The
    /// scratch is kept from record to record, where an array made for each
    /// would be cleared each time (a dozen stores a waypoint, some 4 % of
    /// writing a plan's JSON).
    ///
    /// # Panics
    /// If `fill` writes more than `N` bytes; callers size `N` for their
    /// longest record, at most [`MAX_RECORD_BYTES`].
    #[inline]
    pub(crate) fn record<const N: usize>(&mut self, fill: impl FnOnce(&mut Record<'_, N>)) {
        const { assert!(N <= MAX_RECORD_BYTES) };
        let Self {
            out,
            integers,
            floats,
            scratch,
        } = self;
        // Nothing of an earlier record is put: a record's pieces write
        // every byte up to its length.
        let bytes: &mut [u8; N] = (&mut scratch[..N])
            .try_into()
            .expect("a record of at most MAX_RECORD_BYTES");
        let mut record = Record {
            bytes,
            len: 0,
            integers,
            floats,
        };
        fill(&mut record);
        let len = record.len;
        out.put(&scratch[..len]);
    }
}

/// A record being assembled by [`Writer::record`], with the writer's
/// formatting.
pub(crate) struct Record<'a, const N: usize> {
    bytes: &'a mut [u8; N],
    len: usize,
    integers: &'a mut itoa::Buffer,
    floats: &'a mut zmij::Buffer,
}

impl<const N: usize> Record<'_, N> {
    /// Bytes as they are.
    #[inline(always)]
    pub(crate) fn raw(&mut self, text: &[u8]) {
        append_short(self.bytes, &mut self.len, text);
    }

    /// An integer, as JSON writes it ([`Writer::integer`]).
    #[inline(always)]
    pub(crate) fn integer(&mut self, value: u64) {
        let text = self.integers.format(value).as_bytes();
        append_short(self.bytes, &mut self.len, text);
    }

    /// A number, as JSON writes it ([`Writer::number`]).
    #[inline(always)]
    pub(crate) fn number(&mut self, value: f64) {
        if value.is_finite() {
            let text = self.floats.format_finite(value).as_bytes();
            append_short(self.bytes, &mut self.len, text);
        } else {
            self.raw(b"null");
        }
    }
}

/// Appends `text` to `bytes[..*len]`. A formatted number's length is known
/// only at run time, and a copy of unknown length is a call to `memcpy`;
/// up to 32 bytes, two copies of a fixed length that overlap in the middle
/// write the same bytes without one.
#[inline(always)]
fn append_short(bytes: &mut [u8], len: &mut usize, text: &[u8]) {
    let n = text.len();
    let to = &mut bytes[*len..*len + n];
    match n {
        0 => {}
        1..4 => {
            to[0] = text[0];
            to[n / 2] = text[n / 2];
            to[n - 1] = text[n - 1];
        }
        4..8 => {
            to[..4].copy_from_slice(&text[..4]);
            to[n - 4..].copy_from_slice(&text[n - 4..]);
        }
        8..16 => {
            to[..8].copy_from_slice(&text[..8]);
            to[n - 8..].copy_from_slice(&text[n - 8..]);
        }
        16..=32 => {
            to[..16].copy_from_slice(&text[..16]);
            to[n - 16..].copy_from_slice(&text[n - 16..]);
        }
        _ => to.copy_from_slice(text),
    }
    *len += n;
}

impl fmt::Write for Writer<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.out.put(s.as_bytes());
        Ok(())
    }
}

/// A [`Sink`] as the `io::Write` serde_json writes to.
struct Io<'a>(&'a mut dyn Sink);

impl io::Write for Io<'_> {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.0.put(bytes);
        Ok(bytes.len())
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.0.put(bytes);
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The body `write` writes, in a buffer of exactly its size. `write` runs
/// twice and must write the same bytes both times.
pub(crate) fn exact(write: impl Fn(&mut Writer<'_>)) -> Vec<u8> {
    let mut count = Count::default();
    write(&mut Writer::new(&mut count));
    let mut bytes = Vec::with_capacity(count.0);
    write(&mut Writer::new(&mut bytes));
    debug_assert_eq!(bytes.len(), count.0, "a body wrote different bytes twice");
    bytes
}

/// `serde_json::to_vec(value)`, in a buffer of exactly its size.
///
/// # Errors
/// [`ServiceError::Internal`] if serde_json refuses the value.
pub(crate) fn json<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, ServiceError> {
    let failed = |e: serde_json::Error| ServiceError::Internal(format!("serialising JSON: {e}"));
    let mut count = Count::default();
    serde_json::to_writer(Io(&mut count), value).map_err(failed)?;
    let mut bytes = Vec::with_capacity(count.0);
    serde_json::to_writer(&mut bytes, value).map_err(failed)?;
    Ok(bytes)
}

/// A slice serialised as a JSON array of `map`'s wire values, made one at
/// a time, so that a response borrows its records instead of copying them
/// all into wire types first.
pub(crate) struct Each<'a, T, W> {
    items: &'a [T],
    map: fn(&T) -> W,
}

impl<'a, T, W> Each<'a, T, W> {
    /// `items`, each serialised as `map` makes it.
    pub(crate) fn new(items: &'a [T], map: fn(&T) -> W) -> Self {
        Self { items, map }
    }
}

impl<T, W: Serialize> Serialize for Each<'_, T, W> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.items.iter().map(self.map))
    }
}

#[cfg(test)]
mod tests {
    use std::fmt::Write as _;

    use super::*;

    #[test]
    fn an_exact_body_is_allocated_once_at_its_length() {
        let body = exact(|w| {
            w.raw(b"[");
            w.integer(18_446_744_073_709_551_615);
            w.raw(b",");
            w.number(-0.1);
            w.raw(b",");
            w.number(f64::NAN);
            w.raw(b",");
            w.point([1e21, 5e-324]);
            w.raw(b",");
            w.string("a \"cursor\"\n\u{7}é");
            w.raw(b",");
            let _ = write!(w, "{}", 1e21);
            w.raw(b"]");
        });
        assert_eq!(
            String::from_utf8(body.clone()).unwrap(),
            r#"[18446744073709551615,-0.1,null,[1e+21,5e-324],"a \"cursor\"\n\u0007é",1000000000000000000000]"#
        );
        assert_eq!(body.capacity(), body.len());
    }

    #[test]
    fn a_record_puts_what_its_pieces_would() {
        let pieces = |w: &mut Writer<'_>| {
            w.raw(b"{\"n\":");
            w.integer(u64::MAX);
            w.raw(b",\"v\":");
            w.number(-2.2250738585072014e-308);
            w.raw(b",");
            w.number(f64::NEG_INFINITY);
            w.raw(b"}");
        };
        let record = exact(|w| {
            w.record::<64>(|r| {
                r.raw(b"{\"n\":");
                r.integer(u64::MAX);
                r.raw(b",\"v\":");
                r.number(-2.2250738585072014e-308);
                r.raw(b",");
                r.number(f64::NEG_INFINITY);
                r.raw(b"}");
            })
        });
        assert_eq!(record, exact(pieces));
        assert_eq!(record.len(), 60);
    }

    #[test]
    fn short_appends_copy_every_length() {
        let text: Vec<u8> = (1..=40).collect();
        for n in 0..=text.len() {
            let mut bytes = [0u8; 48];
            let mut len = 3;
            append_short(&mut bytes, &mut len, &text[..n]);
            assert_eq!(len, 3 + n);
            assert_eq!(&bytes[..3], &[0; 3]);
            assert_eq!(&bytes[3..len], &text[..n], "{n} bytes");
            assert!(bytes[len..].iter().all(|&b| b == 0), "{n} bytes");
        }
    }

    #[test]
    fn json_is_serde_jsons_in_a_buffer_of_its_size() {
        #[derive(Serialize)]
        struct Body<'a> {
            values: Each<'a, (u64, f64), [f64; 2]>,
            name: &'a str,
        }
        let values = [(1, 0.5), (2, f64::INFINITY), (3, -0.0)];
        let body = json(&Body {
            values: Each::new(&values, |&(n, v)| [n as f64, v]),
            name: "n",
        })
        .unwrap();
        assert_eq!(
            body,
            br#"{"values":[[1.0,0.5],[2.0,null],[3.0,-0.0]],"name":"n"}"#
        );
        assert_eq!(body.capacity(), body.len());
    }
}
