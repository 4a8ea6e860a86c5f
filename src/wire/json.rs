//! Reading JSON documents into wire types, with every failure as problem
//! details naming the member at fault by its JSON pointer (RFC 6901).
//!
//! Two steps. The bytes are parsed into a [`serde_json::Value`], refusing a
//! member given twice in one object: JSON leaves duplicates undefined, and a
//! reader that keeps the last would act on a value its sender may not have
//! meant. The value is then read into the wire type by [`Strict`], which
//! holds a request to the shapes the OpenAPI document describes: an object
//! is an object (serde's derived structs would also take an array of the
//! members in order), an integer may be written `100000.0` (JSON Schema's
//! `integer` is any number without a fraction), a point is exactly `[x, y]`,
//! and a message says what is allowed in JSON's terms, never in Rust's.
//! Unknown members and invalid values are reported together: an invalid
//! member that may be left out is set aside and the request read again, so
//! one answer lists every member at fault.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt;

use serde::de::value::BorrowedStrDeserializer;
use serde::de::{
    self, DeserializeOwned, DeserializeSeed, EnumAccess, IntoDeserializer, MapAccess, SeqAccess,
    VariantAccess, Visitor,
};
use serde_json::{Map, Value};

use crate::error::{FieldError, ServiceError};

/// Parses a JSON document into `T`, mapping failures to problem details with
/// the JSON pointer of the member at fault. The one JSON reader of HTTP
/// bodies and the command line's files.
///
/// # Errors
/// [`ServiceError::Malformed`] for bytes that are not JSON,
/// [`ServiceError::Invalid`] for JSON that is not a valid `T` (a member
/// given twice included), with every member at fault.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ServiceError> {
    from_value(&parse_value(bytes)?)
}

/// [`parse_json`] of a document already parsed into a [`serde_json::Value`]
/// by [`parse_json`] (a body inspected before its type is known).
///
/// # Errors
/// As [`parse_json`].
pub fn parse_json_value<T: DeserializeOwned>(value: serde_json::Value) -> Result<T, ServiceError> {
    from_value(&value)
}

/// Where a value is in the document: the JSON pointer, built only when an
/// error needs it.
#[derive(Debug, Clone, Copy)]
enum Path<'a> {
    Root,
    Member(&'a Path<'a>, &'a str),
    Index(&'a Path<'a>, usize),
}

impl Path<'_> {
    fn pointer(&self) -> String {
        let mut out = String::new();
        self.write(&mut out);
        out
    }

    fn write(&self, out: &mut String) {
        match self {
            Path::Root => {}
            Path::Member(parent, key) => {
                parent.write(out);
                out.push('/');
                push_escaped(out, key);
            }
            Path::Index(parent, index) => {
                parent.write(out);
                out.push('/');
                out.push_str(&index.to_string());
            }
        }
    }
}

fn push_escaped(out: &mut String, key: &str) {
    out.push_str(&key.replace('~', "~0").replace('/', "~1"));
}

// ---------------------------------------------------------------------------
// Bytes to a value, refusing duplicate members.

/// Where parsing stopped, recorded by the innermost value that saw it.
#[derive(Debug)]
enum Fault {
    /// A member given twice: its pointer and the message.
    Duplicate(String, String),
    /// Any other error, inside the value at this pointer.
    At(String),
}

fn parse_value(bytes: &[u8]) -> Result<Value, ServiceError> {
    let fault = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let parsed = ValueSeed {
        path: Path::Root,
        fault: &fault,
    }
    .deserialize(&mut de);
    let value = match parsed {
        Ok(value) => value,
        Err(e) => return Err(parse_error(&e, fault.into_inner())),
    };
    de.end().map_err(|e| ServiceError::Malformed {
        detail: e.to_string(),
        pointer: None,
    })?;
    Ok(value)
}

fn parse_error(e: &serde_json::Error, fault: Option<Fault>) -> ServiceError {
    use serde_json::error::Category;
    let pointer = match fault {
        Some(Fault::Duplicate(pointer, detail)) => return ServiceError::invalid(pointer, detail),
        Some(Fault::At(pointer)) => pointer,
        None => String::new(),
    };
    let message = e.to_string();
    match e.classify() {
        Category::Data => ServiceError::invalid(pointer, message),
        // Well-formed JSON whose number binary64 cannot hold is a value
        // problem, not a syntax one.
        Category::Syntax if message.starts_with("number out of range") => {
            ServiceError::invalid(pointer, message)
        }
        Category::Syntax | Category::Eof | Category::Io => ServiceError::Malformed {
            detail: message,
            pointer: Some(pointer),
        },
    }
}

struct ValueSeed<'a> {
    path: Path<'a>,
    fault: &'a RefCell<Option<Fault>>,
}

impl ValueSeed<'_> {
    /// Records that an error arose inside the value at `path`, unless a
    /// value inside it already did.
    fn stopped_at(&self, path: &Path<'_>) {
        let mut fault = self.fault.borrow_mut();
        if fault.is_none() {
            *fault = Some(Fault::At(path.pointer()));
        }
    }
}

impl<'de> DeserializeSeed<'de> for ValueSeed<'_> {
    type Value = Value;

    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for ValueSeed<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        // The parser yields finite numbers only.
        Ok(serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        loop {
            let path = Path::Index(&self.path, items.len());
            let seed = ValueSeed {
                path,
                fault: self.fault,
            };
            match seq.next_element_seed(seed) {
                Ok(Some(item)) => items.push(item),
                Ok(None) => return Ok(Value::Array(items)),
                Err(e) => {
                    self.stopped_at(&path);
                    return Err(e);
                }
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<Value, A::Error> {
        let mut map = Map::new();
        loop {
            let key: String = match access.next_key() {
                Ok(Some(key)) => key,
                Ok(None) => return Ok(Value::Object(map)),
                Err(e) => {
                    self.stopped_at(&self.path);
                    return Err(e);
                }
            };
            let value = {
                let path = Path::Member(&self.path, &key);
                if map.contains_key(&key) {
                    let detail = format!(
                        "duplicate member `{key}`: a member may appear only once in an object"
                    );
                    *self.fault.borrow_mut() =
                        Some(Fault::Duplicate(path.pointer(), detail.clone()));
                    return Err(de::Error::custom(detail));
                }
                let seed = ValueSeed {
                    path,
                    fault: self.fault,
                };
                match access.next_value_seed(seed) {
                    Ok(value) => value,
                    Err(e) => {
                        self.stopped_at(&path);
                        return Err(e);
                    }
                }
            };
            map.insert(key, value);
        }
    }
}

// ---------------------------------------------------------------------------
// A value to a wire type.

/// Most readings of one request: each sets aside one invalid member.
const MAX_READINGS: usize = 32;

fn from_value<T: DeserializeOwned>(value: &Value) -> Result<T, ServiceError> {
    let mut doc = std::borrow::Cow::Borrowed(value);
    let mut invalid: Vec<FieldError> = Vec::new();
    let mut unknown: BTreeMap<String, FieldError> = BTreeMap::new();
    // Members set aside so far; an error about one of them (or inside it)
    // is an effect of setting it aside, not a fault of the request.
    let mut set_aside: Vec<String> = Vec::new();
    let finish = |mut invalid: Vec<FieldError>, unknown: BTreeMap<String, FieldError>| {
        invalid.extend(unknown.into_values());
        invalid.sort_by(|a, b| a.pointer.cmp(&b.pointer));
        ServiceError::Invalid(invalid)
    };
    for _ in 0..MAX_READINGS {
        let sink = Sink::default();
        let read = T::deserialize(Strict {
            value: &doc,
            path: Path::Root,
            sink: &sink,
        });
        for e in sink.unknown.into_inner() {
            unknown.entry(e.pointer.clone()).or_insert(e);
        }
        let e = match read {
            Ok(v) if invalid.is_empty() && unknown.is_empty() => return Ok(v),
            Ok(_) => return Err(finish(invalid, unknown)),
            Err(e) => e,
        };
        let pointer = e.pointer.unwrap_or_default();
        let artifact = set_aside
            .iter()
            .find(|p| pointer == **p || pointer.starts_with(&format!("{p}/")))
            .cloned();
        let next = match artifact {
            // Its container may be left out instead.
            Some(p) => parent_member(&p),
            None => {
                invalid.push(FieldError::new(pointer.clone(), e.message));
                Some(pointer)
            }
        };
        match next.and_then(|p| set_member_aside(doc.to_mut(), &p)) {
            Some(removed) => set_aside.push(removed),
            None => return Err(finish(invalid, unknown)),
        }
    }
    Err(finish(invalid, unknown))
}

/// The pointer's segments, unescaped.
fn segments(pointer: &str) -> Vec<String> {
    pointer
        .split('/')
        .skip(1)
        .map(|s| s.replace("~1", "/").replace("~0", "~"))
        .collect()
}

/// The pointer of the member that holds the value at `pointer`, one level
/// up; `None` at the top.
fn parent_member(pointer: &str) -> Option<String> {
    let cut = pointer.rfind('/')?;
    (cut > 0).then(|| pointer[..cut].to_owned())
}

/// Removes the innermost object member at or above `pointer` (array items
/// are not removed: the indices after them would move). Returns the
/// pointer of the member removed.
fn set_member_aside(doc: &mut Value, pointer: &str) -> Option<String> {
    let segments = segments(pointer);
    // The deepest prefix that names an existing object member.
    let mut best = None;
    let mut node = &*doc;
    for (depth, segment) in segments.iter().enumerate() {
        node = match node {
            Value::Object(map) => match map.get(segment) {
                Some(child) => {
                    best = Some(depth);
                    child
                }
                None => break,
            },
            Value::Array(items) => match segment.parse::<usize>().ok().and_then(|i| items.get(i)) {
                Some(child) => child,
                None => break,
            },
            _ => break,
        };
    }
    let depth = best?;
    let mut node = &mut *doc;
    for segment in &segments[..depth] {
        node = match node {
            Value::Object(map) => map.get_mut(segment)?,
            Value::Array(items) => items.get_mut(segment.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    node.as_object_mut()?.remove(&segments[depth])?;
    let mut removed = String::new();
    for segment in &segments[..=depth] {
        removed.push('/');
        push_escaped(&mut removed, segment);
    }
    Some(removed)
}

/// Unknown members found while reading, each already with its pointer.
#[derive(Debug, Default)]
struct Sink {
    unknown: RefCell<Vec<FieldError>>,
}

/// An error of [`Strict`]: its message, and the pointer of the member at
/// fault once known.
#[derive(Debug)]
struct Error {
    pointer: Option<String>,
    message: String,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

impl de::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self {
            pointer: None,
            message: msg.to_string(),
        }
    }

    fn invalid_type(unexpected: de::Unexpected<'_>, _expected: &dyn de::Expected) -> Self {
        // `expected` names a Rust type (`u64`, `struct X`): say what came.
        Self::custom(format!("{unexpected} is not allowed here"))
    }

    fn invalid_length(len: usize, _expected: &dyn de::Expected) -> Self {
        Self::custom(format!("{len} items is not allowed here"))
    }
}

impl Error {
    /// Sets the pointer, if no inner value did, to `path`'s (or, for a
    /// missing or unknown member, the member's).
    fn at(mut self, path: &Path<'_>) -> Self {
        if self.pointer.is_none() {
            let mut pointer = path.pointer();
            for prefix in ["missing field `", "unknown field `"] {
                if let Some(name) = self
                    .message
                    .strip_prefix(prefix)
                    .and_then(|rest| rest.split('`').next())
                {
                    pointer.push('/');
                    push_escaped(&mut pointer, name);
                }
            }
            self.pointer = Some(pointer);
        }
        self
    }
}

/// A value's kind, for messages: `got …`.
fn got(value: &Value) -> String {
    match value {
        Value::Null => "null".to_owned(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => n.to_string(),
        Value::String(s) if s.chars().count() <= 40 => format!("the string {s:?}"),
        Value::String(_) => "a string".to_owned(),
        Value::Array(items) if items.len() == 1 => "an array of 1 item".to_owned(),
        Value::Array(items) => format!("an array of {} items", items.len()),
        Value::Object(_) => "an object".to_owned(),
    }
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads a [`Value`] into a wire type, strictly: see the module's doc.
#[derive(Debug, Clone, Copy)]
struct Strict<'v, 'p> {
    value: &'v Value,
    path: Path<'p>,
    sink: &'p Sink,
}

impl Strict<'_, '_> {
    fn error(&self, message: impl Into<String>) -> Error {
        Error {
            pointer: Some(self.path.pointer()),
            message: message.into(),
        }
    }

    /// An integer in `[min, max]`; an integral number such as `2.0` counts.
    fn integer(&self, min: i128, max: i128) -> Result<i128, Error> {
        let n = match self.value {
            Value::Number(n) => n
                .as_u64()
                .map(i128::from)
                .or_else(|| n.as_i64().map(i128::from))
                .or_else(|| {
                    let f = n.as_f64()?;
                    // Exact: every integral binary64 below 2^64 in
                    // magnitude is an i128.
                    (f.fract() == 0.0 && f.abs() < 18_446_744_073_709_551_616.0)
                        .then_some(f as i128)
                }),
            _ => None,
        };
        match n {
            Some(n) if (min..=max).contains(&n) => Ok(n),
            _ => {
                let allowed = match (min, max) {
                    (0, m) if m == i128::from(u64::MAX) => {
                        "a non-negative integer below 2^64".to_owned()
                    }
                    (min, max) => format!("an integer from {min} to {max}"),
                };
                Err(self.error(format!("expected {allowed}, got {}", got(self.value))))
            }
        }
    }

    fn wrap<T>(&self, r: Result<T, Error>) -> Result<T, Error> {
        r.map_err(|e| e.at(&self.path))
    }
}

macro_rules! integers {
    ($($method:ident $visit:ident $t:ty),* $(,)?) => {$(
        fn $method<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            let n = self.integer(i128::from(<$t>::MIN), i128::from(<$t>::MAX))?;
            // In range: checked just above.
            self.wrap(v.$visit(n as $t))
        }
    )*};
}

impl<'de> de::Deserializer<'de> for Strict<'de, '_> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        let r = match self.value {
            Value::Null => v.visit_unit(),
            Value::Bool(b) => v.visit_bool(*b),
            Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
                (Some(u), _, _) => v.visit_u64(u),
                (_, Some(i), _) => v.visit_i64(i),
                (_, _, f) => v.visit_f64(f.unwrap_or(f64::NAN)),
            },
            Value::String(s) => v.visit_borrowed_str(s),
            Value::Array(items) => v.visit_seq(Items::new(items, self)),
            Value::Object(map) => v.visit_map(Members::new(map, None, self)),
        };
        self.wrap(r)
    }

    integers! {
        deserialize_u8 visit_u8 u8,
        deserialize_u16 visit_u16 u16,
        deserialize_u32 visit_u32 u32,
        deserialize_u64 visit_u64 u64,
        deserialize_i8 visit_i8 i8,
        deserialize_i16 visit_i16 i16,
        deserialize_i32 visit_i32 i32,
        deserialize_i64 visit_i64 i64,
    }

    fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self.value {
            Value::Number(n) => self.wrap(v.visit_f64(n.as_f64().unwrap_or(f64::NAN))),
            other => Err(self.error(format!("expected a number, got {}", got(other)))),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.deserialize_f64(v)
    }

    fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self.value {
            Value::Bool(b) => self.wrap(v.visit_bool(*b)),
            other => Err(self.error(format!("expected true or false, got {}", got(other)))),
        }
    }

    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self.value {
            Value::String(s) => self.wrap(v.visit_borrowed_str(s)),
            other => Err(self.error(format!("expected a string, got {}", got(other)))),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.deserialize_str(v)
    }

    fn deserialize_char<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.deserialize_str(v)
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.deserialize_str(v)
    }

    fn deserialize_bytes<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.deserialize_any(v)
    }

    fn deserialize_byte_buf<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.deserialize_any(v)
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        // An optional member given as null is left out.
        match self.value {
            Value::Null => self.wrap(v.visit_none()),
            _ => self.wrap(v.visit_some(self)),
        }
    }

    fn deserialize_unit<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self.value {
            Value::Null => self.wrap(v.visit_unit()),
            other => Err(self.error(format!("expected null, got {}", got(other)))),
        }
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_unit(v)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, Error> {
        self.wrap(v.visit_newtype_struct(self))
    }

    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self.value {
            Value::Array(items) => self.wrap(v.visit_seq(Items::new(items, self))),
            other => Err(self.error(format!("expected an array, got {}", got(other)))),
        }
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, v: V) -> Result<V::Value, Error> {
        match self.value {
            Value::Array(items) if items.len() == len => {
                self.wrap(v.visit_seq(Items::new(items, self)))
            }
            // The only pairs in requests are points.
            other if len == 2 => Err(self.error(format!(
                "a point is [x, y]: expected an array of 2 numbers, got {}",
                got(other)
            ))),
            other => Err(self.error(format!(
                "expected an array of {len} items, got {}",
                got(other)
            ))),
        }
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        len: usize,
        v: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_tuple(len, v)
    }

    fn deserialize_map<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self.value {
            Value::Object(map) => self.wrap(v.visit_map(Members::new(map, None, self))),
            other => Err(self.error(format!("expected an object, got {}", got(other)))),
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Error> {
        match self.value {
            Value::Object(map) => {
                for key in map.keys().filter(|k| !fields.contains(&k.as_str())) {
                    let pointer = Path::Member(&self.path, key).pointer();
                    let detail =
                        format!("unknown field `{key}`, expected one of {}", quoted(fields));
                    self.sink
                        .unknown
                        .borrow_mut()
                        .push(FieldError::new(pointer, detail));
                }
                self.wrap(v.visit_map(Members::new(map, Some(fields), self)))
            }
            other => Err(self.error(format!(
                "expected an object with the members {}, got {}",
                quoted(fields),
                got(other)
            ))),
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Error> {
        match self.value {
            Value::String(s) => self.wrap(v.visit_enum(UnitVariant(s))),
            other => Err(self.error(format!(
                "expected one of {}, got {}",
                quoted(variants),
                got(other)
            ))),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.wrap(v.visit_unit())
    }
}

/// An object's members; with `fields`, only those (the others are unknown,
/// reported by [`Strict::deserialize_struct`]).
struct Members<'v, 'p> {
    iter: serde_json::map::Iter<'v>,
    fields: Option<&'static [&'static str]>,
    pending: Option<(&'v str, &'v Value)>,
    parent: Strict<'v, 'p>,
}

impl<'v, 'p> Members<'v, 'p> {
    fn new(
        map: &'v Map<String, Value>,
        fields: Option<&'static [&'static str]>,
        parent: Strict<'v, 'p>,
    ) -> Self {
        Self {
            iter: map.iter(),
            fields,
            pending: None,
            parent,
        }
    }
}

impl<'de> MapAccess<'de> for Members<'de, '_> {
    type Error = Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        for (key, value) in self.iter.by_ref() {
            if self.fields.is_some_and(|f| !f.contains(&key.as_str())) {
                continue;
            }
            self.pending = Some((key, value));
            return seed
                .deserialize(BorrowedStrDeserializer::<Error>::new(key))
                .map(Some);
        }
        Ok(None)
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, Error> {
        let Some((key, value)) = self.pending.take() else {
            return Err(de::Error::custom(
                "a member's value was read before its name",
            ));
        };
        let path = Path::Member(&self.parent.path, key);
        seed.deserialize(Strict {
            value,
            path,
            sink: self.parent.sink,
        })
        .map_err(|e| e.at(&path))
    }
}

/// An array's items.
struct Items<'v, 'p> {
    iter: std::iter::Enumerate<std::slice::Iter<'v, Value>>,
    len: usize,
    parent: Strict<'v, 'p>,
}

impl<'v, 'p> Items<'v, 'p> {
    fn new(items: &'v [Value], parent: Strict<'v, 'p>) -> Self {
        Self {
            iter: items.iter().enumerate(),
            len: items.len(),
            parent,
        }
    }
}

impl<'de> SeqAccess<'de> for Items<'de, '_> {
    type Error = Error;

    fn next_element_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Error> {
        let Some((index, value)) = self.iter.next() else {
            return Ok(None);
        };
        let path = Path::Index(&self.parent.path, index);
        seed.deserialize(Strict {
            value,
            path,
            sink: self.parent.sink,
        })
        .map(Some)
        .map_err(|e| e.at(&path))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.len)
    }
}

/// An enum given as its variant's name.
struct UnitVariant<'v>(&'v str);

impl UnitVariant<'_> {
    // No request has an enum whose variants carry data.
    fn needs_a_value(&self) -> Error {
        de::Error::custom(format!("`{}` cannot be given as a name alone", self.0))
    }
}

impl<'de> EnumAccess<'de> for UnitVariant<'de> {
    type Error = Error;
    type Variant = Self;

    fn variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<(S::Value, Self), Error> {
        let variant =
            seed.deserialize(IntoDeserializer::<'de, Error>::into_deserializer(self.0))?;
        Ok((variant, self))
    }
}

impl<'de> VariantAccess<'de> for UnitVariant<'de> {
    type Error = Error;

    fn unit_variant(self) -> Result<(), Error> {
        Ok(())
    }

    fn newtype_variant_seed<S: DeserializeSeed<'de>>(self, _seed: S) -> Result<S::Value, Error> {
        Err(self.needs_a_value())
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, _v: V) -> Result<V::Value, Error> {
        Err(self.needs_a_value())
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        _v: V,
    ) -> Result<V::Value, Error> {
        Err(self.needs_a_value())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::plan::PlanRequest;

    fn pointer_of(body: &str) -> (u16, Option<String>) {
        match parse_json::<PlanRequest>(body.as_bytes()) {
            Ok(_) => (200, None),
            Err(e) => {
                let p = e.problem();
                (p.status, p.errors.first().map(|f| f.pointer.clone()))
            }
        }
    }

    #[test]
    fn errors_point_at_the_member() {
        let ok = r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":4}"#;
        assert_eq!(pointer_of(ok), (200, None));
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":"5"},"samples":40}"#),
            (422, Some("/contour/radius".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle"},"samples":40}"#),
            (422, Some("/contour/radius".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"polygon","vertices":[[0,0],[1]]},"samples":40}"#),
            (422, Some("/contour/vertices/1".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5},"sample":40}"#),
            (422, Some("/sample".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5,"vertices":[]},"samples":40}"#),
            (422, Some("/contour/vertices".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":1e999}"#),
            (422, Some("/count".into()))
        );
        assert_eq!(
            pointer_of(
                r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":99999999999999999999}"#
            ),
            (422, Some("/count".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5},"chaos":{"seed":{"x":1}}}"#),
            (422, Some("/chaos/seed/y".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5}"#).0,
            400
        );
        assert_eq!(
            pointer_of(r#"{"contour": nope}"#),
            (400, Some("/contour".into()))
        );
        assert_eq!(pointer_of(&format!("{ok} x")).0, 400);
        assert_eq!(pointer_of(r#"[]"#).0, 422);
    }

    fn errors_of(body: &str) -> Vec<(String, String)> {
        match parse_json::<PlanRequest>(body.as_bytes()) {
            Err(ServiceError::Invalid(errors)) => {
                errors.into_iter().map(|e| (e.pointer, e.detail)).collect()
            }
            other => panic!("{body}: {other:?}"),
        }
    }

    #[test]
    fn members_given_twice_are_refused_at_any_depth() {
        let e = errors_of(r#"{"contour":{"type":"circle","radius":5},"samples":4,"samples":5}"#);
        assert_eq!(e[0].0, "/samples");
        assert!(e[0].1.starts_with("duplicate member `samples`"), "{e:?}");
        let e = errors_of(r#"{"contour":{"type":"circle","radius":5,"radius":6},"samples":4}"#);
        assert_eq!(e[0].0, "/contour/radius");
        let e = parse_json::<serde_json::Value>(br#"{"a":[{"b":1,"b":2}]}"#).unwrap_err();
        assert_eq!(e.problem().errors[0].pointer, "/a/0/b");
    }

    #[test]
    fn objects_must_be_objects_and_integers_may_be_integral_numbers() {
        let e = errors_of(r#"{"contour":["circle",5],"samples":4}"#);
        assert_eq!(e[0].0, "/contour");
        assert!(
            e[0].1
                .starts_with("expected an object with the members `type`"),
            "{e:?}"
        );
        let r: PlanRequest =
            parse_json(br#"{"contour":{"type":"circle","radius":5},"samples":40.0,"count":1e2}"#)
                .unwrap();
        assert_eq!((r.samples, r.count), (Some(40), Some(100)));
        for bad in ["40.5", "-1", "1e20", "\"40\"", "true"] {
            let e = errors_of(&format!(
                r#"{{"contour":{{"type":"circle","radius":5}},"samples":{bad}}}"#
            ));
            assert_eq!(e[0].0, "/samples", "{bad}");
            assert!(
                e[0].1.starts_with("expected a non-negative integer"),
                "{bad}: {e:?}"
            );
        }
        let e =
            errors_of(r#"{"contour":{"type":"circle","radius":5,"center":[1,2,3]},"samples":4}"#);
        assert_eq!(e[0].0, "/contour/center");
        assert!(e[0].1.starts_with("a point is [x, y]"), "{e:?}");
    }

    #[test]
    fn every_member_at_fault_is_reported() {
        let e = errors_of(
            r#"{"contour":{"type":"circle","radius":5},"samples":"4","zz":1,"chaos":{"a":"x","q":1}}"#,
        );
        let pointers: Vec<&str> = e.iter().map(|(p, _)| p.as_str()).collect();
        assert_eq!(pointers, ["/chaos/a", "/chaos/q", "/samples", "/zz"]);
        for (_, detail) in &e {
            for rust in ["u64", "f64", "struct", "invalid type"] {
                assert!(!detail.contains(rust), "{detail}");
            }
        }
    }
}
