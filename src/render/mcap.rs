//! MCAP recordings of plans and simulated runs with Foxglove's schemas, for
//! Foxglove's 3D and Map panels.
//!
//! | Topic | Schema | Messages | Present |
//! |---|---|---|---|
//! | [`BOUNDARY`] | `foxglove.GeoJSON` | one, at time 0 | with a frame |
//! | [`WAYPOINTS`] | `foxglove.GeoJSON` | one, at time 0 | with a frame |
//! | [`SCENE`] | `foxglove.SceneUpdate` | one, at time 0 | always |
//! | [`ROBOT_POSE`] | `foxglove.PoseInFrame` | one per sample | simulations |
//! | [`ROBOT_FIX`] | `foxglove.LocationFix` | one per sample | simulations with a frame |
//!
//! Messages are JSON (`json`), their schemas JSON Schema (`jsonschema`).
//! The GeoJSON messages hold RFC 7946 FeatureCollections in WGS 84
//! `[lon, lat]`: the boundary is the sampled contour as a closed LineString
//! (with its perimeter, samples and vicinity diameter); the waypoints are
//! the path through them as a LineString (from two waypoints on) and each
//! waypoint as a Point with its `index` and `yaw` (REP 103, radians in the
//! local frame). The scene is one entity in [`ExportOptions::frame_id`]
//! with two line strips in local metres, the contour (closed) and the path.
//! Each pose is the robot's `x`, `y` and the quaternion of `theta` in that
//! frame, so that the 3D panel can follow it; each fix is the point of the
//! ellipsoid under the robot (altitude 0), its covariance unknown (type 0,
//! all zeros). A metadata record [`METADATA`] holds the frame id and, with a
//! frame, its origin.
//!
//! A plan in local metres without an origin still records: the local
//! channels, without the geographic ones. A reader lists a recording's
//! channels before it opens any, so a recording without a map is complete
//! for what it holds; refusing it with
//! [`ServiceError::NeedsOrigin`], as the exports whose every field is
//! geographic do (QGroundControl, Nav2's GPS waypoints), would withhold the
//! 3D view, which needs no origin.
//!
//! The bytes are a function of the input: the robot's messages are logged
//! and published at their simulation time (nanoseconds, rounded), the
//! static ones at 0, and nothing reads the clock. Chunks of about 1 MiB are
//! indexed and summarised, so a viewer seeks without reading the whole file;
//! they are not compressed (the crate is built without zstd and lz4, which
//! build C libraries).
//!
//! Like the other bodies (`writer.rs`), a recording is written twice, once
//! to measure it and once into a buffer of exactly its length. Each
//! message's JSON goes through one reused buffer, the GeoJSON escaped into
//! its message's string as it is written, so a recording of 100,000 samples
//! holds itself and its largest message, never a second copy of either.
//!
//! # Schemas
//!
//! The four schemas are Foxglove's JSON Schemas, `schemas/jsonschema/` of
//! github.com/foxglove/foxglove-sdk at commit
//! `ca8a1ced73b2737d03e2e3f282b57359a1a4cb72`, embedded as `jq -c` compacts
//! them (the same JSON, without the indentation, which would more than
//! double each recording's share of schema text). They are © Foxglove
//! Technologies Inc under the MIT licence, whose notice is reproduced with
//! them (`mod schema`, below).

use std::collections::BTreeMap;
use std::io::{self, Cursor, Seek, SeekFrom, Write};

use patrol_core::robot::RobotSample;

use super::export::{ExportOptions, Route, Run, quaternion};
use super::writer::{Sink, Writer};
use crate::error::ServiceError;
use crate::geo::LocalFrame;

/// The contour on the map (`foxglove.GeoJSON`), with a frame only.
pub const BOUNDARY: &str = "/boundary";
/// The waypoints on the map (`foxglove.GeoJSON`), with a frame only.
pub const WAYPOINTS: &str = "/waypoints";
/// The contour and the path in local metres (`foxglove.SceneUpdate`).
pub const SCENE: &str = "/scene";
/// The robot's pose in local metres (`foxglove.PoseInFrame`), simulations
/// only.
pub const ROBOT_POSE: &str = "/robot/pose";
/// The robot's position on the map (`foxglove.LocationFix`), simulations
/// with a frame only.
pub const ROBOT_FIX: &str = "/robot/fix";
/// The name of the metadata record: `frame_id`, and with a frame
/// `origin_longitude` and `origin_latitude` (degrees).
pub const METADATA: &str = "patrol";

/// A plan as an MCAP recording: [`BOUNDARY`] and [`WAYPOINTS`] with a
/// frame, [`SCENE`] always.
///
/// # Errors
/// [`ServiceError::Internal`] if the MCAP writer fails, which writing into
/// memory does not.
pub fn plan(route: &Route<'_>, options: &ExportOptions) -> Result<Vec<u8>, ServiceError> {
    Recording {
        route,
        samples: None,
        frame_id: &options.frame_id,
    }
    .exact()
}

/// A simulated run as an MCAP recording: the plan's channels, then
/// [`ROBOT_POSE`] and, with a frame, [`ROBOT_FIX`], one message each per
/// sample at its time.
///
/// # Errors
/// [`ServiceError::Internal`] for a sample time that is not a finite
/// number of seconds in `[0, 2³²)` (to the nanosecond), which a Foxglove
/// timestamp cannot hold.
pub fn simulation(run: &Run<'_>, options: &ExportOptions) -> Result<Vec<u8>, ServiceError> {
    Recording {
        route: &run.route,
        samples: Some(run.samples),
        frame_id: &options.frame_id,
    }
    .exact()
}

/// What a recording holds: a route, and for a run its samples.
struct Recording<'a> {
    route: &'a Route<'a>,
    samples: Option<&'a [RobotSample]>,
    frame_id: &'a str,
}

impl Recording<'_> {
    /// The recording in a buffer of exactly its length.
    fn exact(&self) -> Result<Vec<u8>, ServiceError> {
        let length = self.write(Measure::default())?.length;
        let length = usize::try_from(length)
            .map_err(|_| ServiceError::Internal(format!("an MCAP of {length} bytes")))?;
        let bytes = self
            .write(Cursor::new(Vec::with_capacity(length)))?
            .into_inner();
        debug_assert_eq!(
            bytes.len(),
            length,
            "a recording wrote different bytes twice"
        );
        Ok(bytes)
    }

    /// Writes the recording into `sink`, and hands it back.
    fn write<W: Write + Seek>(&self, sink: W) -> Result<W, ServiceError> {
        let route = self.route;
        let frame = route.frame;
        let mut out = Recorder::new(sink)?;
        out.metadata(self.metadata())?;
        let map = match frame {
            Some(frame) => Some((
                frame,
                out.channel(BOUNDARY, &GEOJSON)?,
                out.channel(WAYPOINTS, &GEOJSON)?,
            )),
            None => None,
        };
        let scene = out.channel(SCENE, &SCENE_UPDATE)?;
        let robot = match self.samples {
            Some(samples) => Some((
                samples,
                out.channel(ROBOT_POSE, &POSE_IN_FRAME)?,
                match frame {
                    Some(frame) => Some((frame, out.channel(ROBOT_FIX, &LOCATION_FIX)?)),
                    None => None,
                },
            )),
            None => None,
        };

        if let Some((frame, boundary, waypoints)) = map {
            out.geojson(boundary, |w| boundary_collection(w, route, frame))?;
            out.geojson(waypoints, |w| waypoint_collection(w, route, frame))?;
        }
        out.message(scene, 0, Stamp::ZERO, |w| {
            scene_update(w, route, self.frame_id)
        })?;
        if let Some((samples, pose, fix)) = robot {
            for (i, s) in samples.iter().enumerate() {
                let at = Stamp::of(s.t)?;
                // A sequence number only orders a channel's messages; past
                // 2³² it saturates rather than wraps.
                let sequence = u32::try_from(i).unwrap_or(u32::MAX);
                out.message(pose, sequence, at, |w| {
                    pose_in_frame(w, s, at, self.frame_id)
                })?;
                if let Some((frame, fix)) = fix {
                    let lon_lat = frame.to_geographic([s.x, s.y]);
                    out.message(fix, sequence, at, |w| {
                        location_fix(w, lon_lat, at, self.frame_id);
                    })?;
                }
            }
        }
        out.finish()
    }

    /// The members of the [`METADATA`] record.
    fn metadata(&self) -> BTreeMap<String, String> {
        let mut members = BTreeMap::from([("frame_id".to_owned(), self.frame_id.to_owned())]);
        if let Some(frame) = self.route.frame {
            let [lon, lat] = frame.origin();
            members.insert("origin_longitude".to_owned(), lon.to_string());
            members.insert("origin_latitude".to_owned(), lat.to_string());
        }
        members
    }
}

/// A Foxglove schema: its name and its JSON Schema.
struct Schema {
    name: &'static str,
    text: &'static str,
}

const GEOJSON: Schema = Schema {
    name: "foxglove.GeoJSON",
    text: schema::GEOJSON,
};
const LOCATION_FIX: Schema = Schema {
    name: "foxglove.LocationFix",
    text: schema::LOCATION_FIX,
};
const POSE_IN_FRAME: Schema = Schema {
    name: "foxglove.PoseInFrame",
    text: schema::POSE_IN_FRAME,
};
const SCENE_UPDATE: Schema = Schema {
    name: "foxglove.SceneUpdate",
    text: schema::SCENE_UPDATE,
};

/// The MCAP writer and the buffer every message's JSON is written into.
struct Recorder<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    json: Vec<u8>,
}

impl<W: Write + Seek> Recorder<W> {
    fn new(sink: W) -> Result<Self, ServiceError> {
        let options = mcap::WriteOptions::new().compression(None).library(format!(
            "patrol/{} {}",
            env!("CARGO_PKG_VERSION"),
            mcap::LIBRARY_IDENTIFIER
        ));
        Ok(Self {
            mcap: options.create(sink).map_err(failed)?,
            json: Vec::new(),
        })
    }

    fn metadata(&mut self, members: BTreeMap<String, String>) -> Result<(), ServiceError> {
        self.mcap
            .write_metadata(&mcap::records::Metadata {
                name: METADATA.to_owned(),
                metadata: members,
            })
            .map_err(failed)
    }

    /// A channel of `schema` messages in JSON on `topic`. The writer keeps
    /// one schema record for the channels that share a schema.
    fn channel(&mut self, topic: &str, schema: &Schema) -> Result<u16, ServiceError> {
        let id = self
            .mcap
            .add_schema(schema.name, "jsonschema", schema.text.as_bytes())
            .map_err(failed)?;
        self.mcap
            .add_channel(id, topic, "json", &BTreeMap::new())
            .map_err(failed)
    }

    /// A message that `write` writes, on `channel` at `at`.
    fn message(
        &mut self,
        channel: u16,
        sequence: u32,
        at: Stamp,
        write: impl FnOnce(&mut Writer<'_>),
    ) -> Result<(), ServiceError> {
        self.json.clear();
        write(&mut Writer::new(&mut self.json));
        self.put(channel, sequence, at)
    }

    /// A static `foxglove.GeoJSON` message: `{"geojson": "…"}`, the text
    /// `write` writes escaped into the string as it goes.
    fn geojson(
        &mut self,
        channel: u16,
        write: impl FnOnce(&mut Writer<'_>),
    ) -> Result<(), ServiceError> {
        self.json.clear();
        self.json.extend_from_slice(b"{\"geojson\":\"");
        write(&mut Writer::new(&mut Escaped(&mut self.json)));
        self.json.extend_from_slice(b"\"}");
        self.put(channel, 0, Stamp::ZERO)
    }

    fn put(&mut self, channel_id: u16, sequence: u32, at: Stamp) -> Result<(), ServiceError> {
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: at.nanoseconds,
            publish_time: at.nanoseconds,
        };
        self.mcap
            .write_to_known_channel(&header, &self.json)
            .map_err(failed)
    }

    /// Writes the summary and the footer, and hands the sink back.
    fn finish(mut self) -> Result<W, ServiceError> {
        self.mcap.finish().map_err(failed)?;
        Ok(self.mcap.into_inner())
    }
}

fn failed(e: mcap::McapError) -> ServiceError {
    ServiceError::Internal(format!("writing MCAP: {e}"))
}

/// A time as MCAP logs it (nanoseconds) and as Foxglove's messages stamp it
/// (`{"sec", "nsec"}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    nanoseconds: u64,
    sec: u32,
    nsec: u32,
}

impl Stamp {
    const ZERO: Self = Self {
        nanoseconds: 0,
        sec: 0,
        nsec: 0,
    };

    /// `t` seconds, rounded to the nearest nanosecond, so that `n·dt`
    /// computed a hair off a whole step (0.30000000000000004 s) is stamped
    /// at it. Whole seconds and the fraction are rounded apart: `t · 10⁹`
    /// would lose nanoseconds from 2⁵³ ns (104 days) on.
    fn of(t: f64) -> Result<Self, ServiceError> {
        const NANOS: u32 = 1_000_000_000;
        let out_of_range = || {
            ServiceError::Internal(format!(
                "a sample at {t} s, which an MCAP timestamp (u32 seconds) cannot hold"
            ))
        };
        if !(t.is_finite() && t >= 0.0) {
            return Err(out_of_range());
        }
        let whole = t.floor();
        // Exact: below 1 it is `t`; above, a multiple of `t`'s ulp that is
        // smaller than `t`.
        let fraction = t - whole;
        // In [0, 10⁹] after rounding, so the casts are exact.
        let mut nsec = (fraction * f64::from(NANOS)).round() as u32;
        let mut sec = whole;
        if nsec == NANOS {
            nsec = 0;
            sec += 1.0;
        }
        if sec > f64::from(u32::MAX) {
            return Err(out_of_range());
        }
        let sec = sec as u32;
        Ok(Self {
            nanoseconds: u64::from(sec) * u64::from(NANOS) + u64::from(nsec),
            sec,
            nsec,
        })
    }
}

/// A sink that escapes what is put into it as the inside of a JSON string:
/// the GeoJSON text of a `foxglove.GeoJSON` message, written in place.
struct Escaped<'a>(&'a mut Vec<u8>);

impl Sink for Escaped<'_> {
    fn put(&mut self, bytes: &[u8]) {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        let mut plain = 0;
        for (i, &b) in bytes.iter().enumerate() {
            let escape: &[u8] = match b {
                b'"' => b"\\\"",
                b'\\' => b"\\\\",
                0x00..=0x1f => &[
                    b'\\',
                    b'u',
                    b'0',
                    b'0',
                    HEX[usize::from(b >> 4)],
                    HEX[usize::from(b & 0xf)],
                ],
                _ => continue,
            };
            self.0.extend_from_slice(&bytes[plain..i]);
            self.0.extend_from_slice(escape);
            plain = i + 1;
        }
        self.0.extend_from_slice(&bytes[plain..]);
    }
}

/// A sink that keeps only its length and position: what the writer seeks
/// back over (each chunk's header) it overwrites, not appends.
#[derive(Debug, Default)]
struct Measure {
    position: u64,
    length: u64,
}

impl Write for Measure {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.position += bytes.len() as u64;
        self.length = self.length.max(self.position);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for Measure {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        let position = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::End(d) => self.length.checked_add_signed(d),
            SeekFrom::Current(d) => self.position.checked_add_signed(d),
        };
        self.position = position
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "seek before the start"))?;
        Ok(self.position)
    }
}

/// `{"sec":…,"nsec":…}`.
fn stamp(w: &mut Writer<'_>, at: Stamp) {
    w.raw(b"{\"sec\":");
    w.integer(at.sec.into());
    w.raw(b",\"nsec\":");
    w.integer(at.nsec.into());
    w.raw(b"}");
}

/// `{"x":…,"y":…,"z":0}`: a point of the ground plane.
fn ground(w: &mut Writer<'_>, [x, y]: [f64; 2]) {
    w.raw(b"{\"x\":");
    w.number(x);
    w.raw(b",\"y\":");
    w.number(y);
    w.raw(b",\"z\":0}");
}

/// The sampled contour, local metres, closed back to its first sample.
fn closed_contour(route: &Route<'_>) -> impl Iterator<Item = [f64; 2]> {
    let samples = route.contour.samples();
    samples
        .iter()
        .chain(samples.first())
        .map(|s| [s.point.x, s.point.y])
}

/// `[p, p, …]`, `point` writing each.
fn list<T>(
    w: &mut Writer<'_>,
    items: impl Iterator<Item = T>,
    mut point: impl FnMut(&mut Writer<'_>, T),
) {
    w.raw(b"[");
    for (i, item) in items.enumerate() {
        if i > 0 {
            w.raw(b",");
        }
        point(w, item);
    }
    w.raw(b"]");
}

/// A GeoJSON LineString feature through `lon_lat`; `properties` writes
/// its members after `role`.
fn line_feature(
    w: &mut Writer<'_>,
    role: &[u8],
    lon_lat: impl Iterator<Item = [f64; 2]>,
    properties: impl FnOnce(&mut Writer<'_>),
) {
    w.raw(b"{\"type\":\"Feature\",\"id\":\"");
    w.raw(role);
    w.raw(b"\",\"geometry\":{\"type\":\"LineString\",\"coordinates\":");
    list(w, lon_lat, |w, p| w.point(p));
    w.raw(b"},\"properties\":{\"role\":\"");
    w.raw(role);
    w.raw(b"\"");
    properties(w);
    w.raw(b"}}");
}

/// [`BOUNDARY`]'s FeatureCollection: the closed contour.
fn boundary_collection(w: &mut Writer<'_>, route: &Route<'_>, frame: &LocalFrame) {
    w.raw(b"{\"type\":\"FeatureCollection\",\"features\":[");
    let lon_lat = frame.to_geographic_all(closed_contour(route));
    line_feature(w, b"contour", lon_lat, |w| {
        w.raw(b",\"perimeter\":");
        w.number(route.contour.perimeter());
        w.raw(b",\"samples\":");
        w.integer(route.contour.len() as u64);
        w.raw(b",\"vicinity_diameter\":");
        match route.vicinity_diameter {
            Some(d) => w.number(d),
            None => w.raw(b"null"),
        }
    });
    w.raw(b"]}");
}

/// [`WAYPOINTS`]' FeatureCollection: the path, from two waypoints on (a
/// LineString needs two positions), then a Point per waypoint.
fn waypoint_collection(w: &mut Writer<'_>, route: &Route<'_>, frame: &LocalFrame) {
    let lon_lat = || frame.to_geographic_all(route.waypoints.iter().map(|p| [p.x, p.y]));
    w.raw(b"{\"type\":\"FeatureCollection\",\"features\":[");
    let path = route.waypoints.len() >= 2;
    if path {
        line_feature(w, b"path", lon_lat(), |w| {
            w.raw(b",\"first_index\":");
            w.integer(route.waypoints[0].index);
        });
    }
    for (i, (p, point)) in route.waypoints.iter().zip(lon_lat()).enumerate() {
        if path || i > 0 {
            w.raw(b",");
        }
        w.raw(b"{\"type\":\"Feature\",\"geometry\":{\"type\":\"Point\",\"coordinates\":");
        w.point(point);
        w.raw(b"},\"properties\":{\"role\":\"waypoint\",\"index\":");
        w.integer(p.index);
        w.raw(b",\"yaw\":");
        // One yaw per waypoint; a missing one is written `null`.
        w.number(route.yaws.get(i).copied().unwrap_or(f64::NAN));
        w.raw(b"}}");
    }
    w.raw(b"]}");
}

/// A `foxglove.LinePrimitive` strip through `points`, at the frame's
/// origin, `thickness` screen pixels wide, in one colour `[r, g, b]`.
fn line_strip(
    w: &mut Writer<'_>,
    points: impl Iterator<Item = [f64; 2]>,
    thickness: u64,
    [r, g, b]: [f64; 3],
) {
    w.raw(b"{\"type\":0,\"pose\":{\"position\":{\"x\":0,\"y\":0,\"z\":0},");
    w.raw(b"\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}},\"thickness\":");
    w.integer(thickness);
    w.raw(b",\"scale_invariant\":true,\"points\":");
    list(w, points, ground);
    w.raw(b",\"color\":{\"r\":");
    w.number(r);
    w.raw(b",\"g\":");
    w.number(g);
    w.raw(b",\"b\":");
    w.number(b);
    w.raw(b",\"a\":1},\"colors\":[],\"indices\":[]}");
}

/// [`SCENE`]'s `foxglove.SceneUpdate`: one entity, `plan`, that stays until
/// replaced, with the contour and the path as line strips.
fn scene_update(w: &mut Writer<'_>, route: &Route<'_>, frame_id: &str) {
    w.raw(b"{\"deletions\":[],\"entities\":[{\"timestamp\":");
    stamp(w, Stamp::ZERO);
    w.raw(b",\"frame_id\":");
    w.string(frame_id);
    w.raw(b",\"id\":\"plan\",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false,");
    w.raw(b"\"metadata\":[],\"arrows\":[],\"cubes\":[],\"spheres\":[],\"cylinders\":[],");
    w.raw(b"\"lines\":[");
    line_strip(w, closed_contour(route), 2, [0.2, 0.5, 1.0]);
    w.raw(b",");
    let path = route.waypoints.iter().map(|p| [p.x, p.y]);
    line_strip(w, path, 1, [1.0, 0.5, 0.0]);
    w.raw(b"],\"triangles\":[],\"texts\":[],\"models\":[]}]}");
}

/// [`ROBOT_POSE`]'s `foxglove.PoseInFrame` of a sample.
fn pose_in_frame(w: &mut Writer<'_>, s: &RobotSample, at: Stamp, frame_id: &str) {
    let [qx, qy, qz, qw] = quaternion(s.theta);
    w.raw(b"{\"timestamp\":");
    stamp(w, at);
    w.raw(b",\"frame_id\":");
    w.string(frame_id);
    w.raw(b",\"pose\":{\"position\":");
    ground(w, [s.x, s.y]);
    w.raw(b",\"orientation\":{\"x\":");
    w.number(qx);
    w.raw(b",\"y\":");
    w.number(qy);
    w.raw(b",\"z\":");
    w.number(qz);
    w.raw(b",\"w\":");
    w.number(qw);
    w.raw(b"}}}");
}

/// [`ROBOT_FIX`]'s `foxglove.LocationFix` at `[lon, lat]`.
fn location_fix(w: &mut Writer<'_>, [lon, lat]: [f64; 2], at: Stamp, frame_id: &str) {
    w.raw(b"{\"timestamp\":");
    stamp(w, at);
    w.raw(b",\"frame_id\":");
    w.string(frame_id);
    w.raw(b",\"latitude\":");
    w.number(lat);
    w.raw(b",\"longitude\":");
    w.number(lon);
    w.raw(b",\"altitude\":0,\"position_covariance\":[0,0,0,0,0,0,0,0,0],");
    w.raw(b"\"position_covariance_type\":0}");
}

/// Foxglove's JSON Schemas, from `schemas/jsonschema/` of
/// github.com/foxglove/foxglove-sdk at commit
/// `ca8a1ced73b2737d03e2e3f282b57359a1a4cb72`, each as `jq -c` writes
/// it. They come with this notice:
///
/// ```text
/// MIT License
///
/// Copyright (c) Foxglove Technologies Inc
///
/// Permission is hereby granted, free of charge, to any person obtaining a copy
/// of this software and associated documentation files (the "Software"), to deal
/// in the Software without restriction, including without limitation the rights
/// to use, copy, modify, merge, publish, distribute, sublicense, and/or sell
/// copies of the Software, and to permit persons to whom the Software is
/// furnished to do so, subject to the following conditions:
///
/// The above copyright notice and this permission notice shall be included in all
/// copies or substantial portions of the Software.
///
/// THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR
/// IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY,
/// FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
/// AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER
/// LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
/// OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE
/// SOFTWARE.
/// ```
mod schema {
    /// `GeoJSON.json`: `foxglove.GeoJSON`.
    pub(super) const GEOJSON: &str = r#"{"title":"foxglove.GeoJSON","description":"GeoJSON data for annotating maps","$comment":"Generated by https://github.com/foxglove/foxglove-sdk","type":"object","properties":{"geojson":{"type":"string","description":"GeoJSON data encoded as a UTF-8 string"}},"required":["geojson"]}"#;
    /// `LocationFix.json`: `foxglove.LocationFix`.
    pub(super) const LOCATION_FIX: &str = r#"{"title":"foxglove.LocationFix","description":"A navigation satellite fix for any Global Navigation Satellite System","$comment":"Generated by https://github.com/foxglove/foxglove-sdk","type":"object","properties":{"timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"description":"Timestamp of the message"},"frame_id":{"type":"string","description":"Frame for the sensor. Latitude and longitude readings are at the origin of the frame."},"latitude":{"type":"number","description":"Latitude in degrees"},"longitude":{"type":"number","description":"Longitude in degrees"},"altitude":{"type":"number","description":"Altitude in meters"},"position_covariance":{"type":"array","items":{"type":"number"},"minItems":9,"maxItems":9,"description":"Position covariance (m^2) defined relative to a tangential plane through the reported position. The components are East, North, and Up (ENU), in row-major order."},"position_covariance_type":{"title":"foxglove.PositionCovarianceType","description":"If `position_covariance` is available, `position_covariance_type` must be set to indicate the type of covariance.","oneOf":[{"title":"UNKNOWN","const":0,"description":"Unknown position covariance type"},{"title":"APPROXIMATED","const":1,"description":"Position covariance is approximated"},{"title":"DIAGONAL_KNOWN","const":2,"description":"Position covariance is per-axis, so put it along the diagonal"},{"title":"KNOWN","const":3,"description":"Position covariance of the fix is known"}]},"heading":{"type":"number","description":"Heading (yaw angle), in radians, measured clockwise from north"},"velocity":{"title":"foxglove.Vector3","description":"Velocity in local East-North-Up (ENU) frame in m/s","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"color":{"title":"foxglove.Color","description":"Color used to visualize the location","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]},"metadata":{"type":"array","items":{"title":"foxglove.KeyValuePair","description":"A key with its associated value","type":"object","properties":{"key":{"type":"string","description":"Key"},"value":{"type":"string","description":"Value"}},"required":["key","value"]},"description":"Additional user-provided metadata associated with the location fix. Keys must be unique."}},"required":["timestamp","frame_id","latitude","longitude","altitude","position_covariance","position_covariance_type"]}"#;
    /// `PoseInFrame.json`: `foxglove.PoseInFrame`.
    pub(super) const POSE_IN_FRAME: &str = r#"{"title":"foxglove.PoseInFrame","description":"A timestamped pose for an object or reference frame in 3D space","$comment":"Generated by https://github.com/foxglove/foxglove-sdk","type":"object","properties":{"timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"description":"Timestamp of pose"},"frame_id":{"type":"string","description":"Frame of reference for pose position and orientation"},"pose":{"title":"foxglove.Pose","description":"Pose in 3D space","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]}},"required":["timestamp","frame_id","pose"]}"#;
    /// `SceneUpdate.json`: `foxglove.SceneUpdate`.
    pub(super) const SCENE_UPDATE: &str = r#"{"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene","$comment":"Generated by https://github.com/foxglove/foxglove-sdk","type":"object","properties":{"deletions":{"type":"array","items":{"title":"foxglove.SceneEntityDeletion","description":"Command to remove previously published entities","type":"object","properties":{"timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"description":"Timestamp of the deletion. Only matching entities earlier than this timestamp will be deleted."},"type":{"title":"foxglove.SceneEntityDeletionType","description":"Type of deletion action to perform","oneOf":[{"title":"MATCHING_ID","const":0,"description":"Delete the existing entity on the same topic that has the provided `id`"},{"title":"ALL","const":1,"description":"Delete all existing entities on the same topic"}]},"id":{"type":"string","description":"Identifier which must match if `type` is `MATCHING_ID`."}},"required":["timestamp","type","id"]},"description":"Scene entities to delete"},"entities":{"type":"array","items":{"title":"foxglove.SceneEntity","description":"A visual element in a 3D scene. An entity may be composed of multiple primitives which all share the same frame of reference.","type":"object","properties":{"timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"description":"Timestamp of the entity"},"frame_id":{"type":"string","description":"Frame of reference"},"id":{"type":"string","description":"Identifier for the entity. A entity will replace any prior entity on the same topic with the same `id`."},"lifetime":{"type":"object","title":"duration","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"description":"Length of time (relative to `timestamp`) after which the entity should be automatically removed. Zero value indicates the entity should remain visible until it is replaced or deleted."},"frame_locked":{"type":"boolean","description":"False indicates the entity should keep its location in the fixed frame until a new entity is published. True indicates the entity should follow the frame specified in `frame_id` as it moves relative to the fixed frame when new transform messages are received."},"metadata":{"type":"array","items":{"title":"foxglove.KeyValuePair","description":"A key with its associated value","type":"object","properties":{"key":{"type":"string","description":"Key"},"value":{"type":"string","description":"Value"}},"required":["key","value"]},"description":"Additional user-provided metadata associated with the entity. Keys must be unique."},"arrows":{"type":"array","items":{"title":"foxglove.ArrowPrimitive","description":"A primitive representing an arrow","type":"object","properties":{"pose":{"title":"foxglove.Pose","description":"Position of the arrow's tail and orientation of the arrow. Identity orientation means the arrow points in the +x direction.","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"shaft_length":{"type":"number","description":"Length of the arrow shaft"},"shaft_diameter":{"type":"number","description":"Diameter of the arrow shaft"},"head_length":{"type":"number","description":"Length of the arrow head"},"head_diameter":{"type":"number","description":"Diameter of the arrow head"},"color":{"title":"foxglove.Color","description":"Color of the arrow","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]}},"required":["pose","shaft_length","shaft_diameter","head_length","head_diameter","color"]},"description":"Arrow primitives"},"cubes":{"type":"array","items":{"title":"foxglove.CubePrimitive","description":"A primitive representing a cube or rectangular prism","type":"object","properties":{"pose":{"title":"foxglove.Pose","description":"Position of the center of the cube and orientation of the cube","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"size":{"title":"foxglove.Vector3","description":"Size of the cube along each axis","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"color":{"title":"foxglove.Color","description":"Color of the cube","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]}},"required":["pose","size","color"]},"description":"Cube primitives"},"spheres":{"type":"array","items":{"title":"foxglove.SpherePrimitive","description":"A primitive representing a sphere or ellipsoid","type":"object","properties":{"pose":{"title":"foxglove.Pose","description":"Position of the center of the sphere and orientation of the sphere","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"size":{"title":"foxglove.Vector3","description":"Size (diameter) of the sphere along each axis","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"color":{"title":"foxglove.Color","description":"Color of the sphere","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]}},"required":["pose","size","color"]},"description":"Sphere primitives"},"cylinders":{"type":"array","items":{"title":"foxglove.CylinderPrimitive","description":"A primitive representing a cylinder, elliptic cylinder, or truncated cone","type":"object","properties":{"pose":{"title":"foxglove.Pose","description":"Position of the center of the cylinder and orientation of the cylinder. The flat face(s) are perpendicular to the z-axis.","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"size":{"title":"foxglove.Vector3","description":"Size of the cylinder's bounding box","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"bottom_scale":{"type":"number","description":"0-1, ratio of the diameter of the cylinder's bottom face (min z) to the bottom of the bounding box"},"top_scale":{"type":"number","description":"0-1, ratio of the diameter of the cylinder's top face (max z) to the top of the bounding box"},"color":{"title":"foxglove.Color","description":"Color of the cylinder","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]}},"required":["pose","size","bottom_scale","top_scale","color"]},"description":"Cylinder primitives"},"lines":{"type":"array","items":{"title":"foxglove.LinePrimitive","description":"A primitive representing a series of points connected by lines","type":"object","properties":{"type":{"title":"foxglove.LineType","description":"Drawing primitive to use for lines","oneOf":[{"title":"LINE_STRIP","const":0,"description":"Connected line segments: 0-1, 1-2, ..., (n-1)-n"},{"title":"LINE_LOOP","const":1,"description":"Closed polygon: 0-1, 1-2, ..., (n-1)-n, n-0"},{"title":"LINE_LIST","const":2,"description":"Individual line segments: 0-1, 2-3, 4-5, ..."}]},"pose":{"title":"foxglove.Pose","description":"Origin of lines relative to reference frame","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"thickness":{"type":"number","description":"Line thickness"},"scale_invariant":{"type":"boolean","description":"Indicates whether `thickness` is a fixed size in screen pixels (true), or specified in world coordinates and scales with distance from the camera (false)"},"points":{"type":"array","items":{"title":"foxglove.Point3","description":"A point representing a position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x coordinate position"},"y":{"type":"number","description":"y coordinate position"},"z":{"type":"number","description":"z coordinate position"}},"required":["x","y","z"]},"description":"Points along the line"},"color":{"title":"foxglove.Color","description":"Solid color to use for the whole line. Ignored if `colors` is non-empty.","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]},"colors":{"type":"array","items":{"title":"foxglove.Color","description":"A color in RGBA format","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]},"description":"Per-point colors (if non-empty, must have the same length as `points`)."},"indices":{"type":"array","items":{"type":"integer","minimum":0},"description":"Indices into the `points` and `colors` attribute arrays, which can be used to avoid duplicating attribute data.\n\nIf omitted or empty, indexing will not be used. This default behavior is equivalent to specifying [0, 1, ..., N-1] for the indices (where N is the number of `points` provided)."}},"required":["type","pose","thickness","scale_invariant","points","color","colors","indices"]},"description":"Line primitives"},"triangles":{"type":"array","items":{"title":"foxglove.TriangleListPrimitive","description":"A primitive representing a set of triangles or a surface tiled by triangles","type":"object","properties":{"pose":{"title":"foxglove.Pose","description":"Origin of triangles relative to reference frame","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"points":{"type":"array","items":{"title":"foxglove.Point3","description":"A point representing a position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x coordinate position"},"y":{"type":"number","description":"y coordinate position"},"z":{"type":"number","description":"z coordinate position"}},"required":["x","y","z"]},"description":"Vertices to use for triangles, interpreted as a list of triples (0-1-2, 3-4-5, ...)"},"color":{"title":"foxglove.Color","description":"Solid color to use for the whole shape. Ignored if `colors` is non-empty.","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]},"colors":{"type":"array","items":{"title":"foxglove.Color","description":"A color in RGBA format","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]},"description":"Per-vertex colors (if specified, must have the same length as `points`)."},"indices":{"type":"array","items":{"type":"integer","minimum":0},"description":"Indices into the `points` and `colors` attribute arrays, which can be used to avoid duplicating attribute data.\n\nIf omitted or empty, indexing will not be used. This default behavior is equivalent to specifying [0, 1, ..., N-1] for the indices (where N is the number of `points` provided)."}},"required":["pose","points","color","colors","indices"]},"description":"Triangle list primitives"},"texts":{"type":"array","items":{"title":"foxglove.TextPrimitive","description":"A primitive representing a text label","type":"object","properties":{"pose":{"title":"foxglove.Pose","description":"Position of the center of the text box and orientation of the text. Identity orientation means the text is oriented in the xy-plane and flows from -x to +x.","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"billboard":{"type":"boolean","description":"Whether the text should respect `pose.orientation` (false) or always face the camera (true)"},"font_size":{"type":"number","description":"Font size (height of one line of text)"},"scale_invariant":{"type":"boolean","description":"Indicates whether `font_size` is a fixed size in screen pixels (true), or specified in world coordinates and scales with distance from the camera (false)"},"color":{"title":"foxglove.Color","description":"Color of the text","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]},"text":{"type":"string","description":"Text"}},"required":["pose","billboard","font_size","scale_invariant","color","text"]},"description":"Text primitives"},"models":{"type":"array","items":{"title":"foxglove.ModelPrimitive","description":"A primitive representing a 3D model file loaded from an external URL or embedded data","type":"object","properties":{"pose":{"title":"foxglove.Pose","description":"Origin of model relative to reference frame","type":"object","properties":{"position":{"title":"foxglove.Vector3","description":"Point denoting position in 3D space","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"orientation":{"title":"foxglove.Quaternion","description":"Quaternion denoting orientation in 3D space","type":"object","properties":{"x":{"type":"number","description":"x value"},"y":{"type":"number","description":"y value"},"z":{"type":"number","description":"z value"},"w":{"type":"number","description":"w value"}},"required":["x","y","z","w"]}},"required":["position","orientation"]},"scale":{"title":"foxglove.Vector3","description":"Scale factor to apply to the model along each axis","type":"object","properties":{"x":{"type":"number","description":"x component"},"y":{"type":"number","description":"y component"},"z":{"type":"number","description":"z component"}},"required":["x","y","z"]},"color":{"title":"foxglove.Color","description":"Solid color to use for the whole model if `override_color` is true.","type":"object","properties":{"r":{"type":"number","description":"Red value between 0 and 1"},"g":{"type":"number","description":"Green value between 0 and 1"},"b":{"type":"number","description":"Blue value between 0 and 1"},"a":{"type":"number","description":"Alpha value between 0 and 1"}},"required":["r","g","b","a"]},"override_color":{"type":"boolean","description":"Whether to use the color specified in `color` instead of any materials embedded in the original model."},"url":{"type":"string","description":"URL pointing to model file. One of `url` or `data` should be non-empty."},"media_type":{"type":"string","description":"[Media type](https://developer.mozilla.org/en-US/docs/Web/HTTP/Basics_of_HTTP/MIME_types) of embedded model (e.g. `model/gltf-binary`). Required if `data` is provided instead of `url`. Overrides the inferred media type if `url` is provided."},"data":{"type":"string","contentEncoding":"base64","description":"Embedded model. One of `url` or `data` should be non-empty. If `data` is non-empty, `media_type` must be set to indicate the type of the data."}},"required":["pose","scale","color","override_color","url","media_type","data"]},"description":"Model primitives"}},"required":["timestamp","frame_id","id","lifetime","frame_locked","metadata","arrows","cubes","spheres","cylinders","lines","triangles","texts","models"]},"description":"Scene entities to add or replace"}},"required":["deletions","entities"]}"#;
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use patrol_core::contour::{SampledContour, Sampling};
    use patrol_core::robot::{EndCondition, RobotParams, RunConfig, Simulation};
    use patrol_core::{Plan, Vicinity, Waypoint, paper};
    use serde_json::Value;

    use super::*;
    use crate::render::export::headings;

    /// Timișoara, where the paper's patrols were planned.
    const ORIGIN: [f64; 2] = [21.2257, 45.7537];

    /// The paper's circle, a run of the default robot to its twelfth
    /// waypoint, and the waypoints it reached.
    struct Case {
        contour: SampledContour,
        waypoints: Vec<Waypoint>,
        yaws: Vec<f64>,
        samples: Vec<RobotSample>,
        frame: LocalFrame,
    }

    impl Case {
        fn new() -> Self {
            let circle = paper::circle();
            let contour = circle
                .sample(Sampling::Count(paper::CIRCLE_SAMPLES))
                .unwrap();
            let plan = || Plan::new(contour.clone(), Vicinity::NONE, paper::chaos());
            let run = RunConfig::new(EndCondition::Waypoints(12));
            let samples = Simulation::new(plan(), &circle, RobotParams::default(), run)
                .unwrap()
                .collect::<Result<Vec<_>, _>>()
                .unwrap();
            let reached = samples.last().unwrap().target_index;
            let waypoints = plan()
                .waypoints()
                .take(usize::try_from(reached).unwrap())
                .collect::<Result<Vec<_>, _>>()
                .unwrap();
            let yaws = headings(&waypoints, None);
            Self {
                contour,
                waypoints,
                yaws,
                samples,
                frame: LocalFrame::new(ORIGIN),
            }
        }

        fn route(&self, geographic: bool) -> Route<'_> {
            Route {
                waypoints: &self.waypoints,
                yaws: &self.yaws,
                contour: &self.contour,
                vicinity_diameter: Some(1.6),
                frame: geographic.then_some(&self.frame),
            }
        }

        fn run(&self, geographic: bool) -> Run<'_> {
            Run {
                route: self.route(geographic),
                samples: &self.samples,
            }
        }
    }

    fn options() -> ExportOptions {
        ExportOptions {
            frame_id: "odom".to_owned(),
            ..ExportOptions::default()
        }
    }

    /// A recording read back with the crate's reader.
    struct Read {
        /// Topic → (schema name, schema encoding, message encoding).
        channels: BTreeMap<String, (String, String, String)>,
        /// Topic → messages, from the summary's statistics.
        counts: BTreeMap<String, u64>,
        /// (topic, log time, publish time, sequence, JSON), in file order.
        messages: Vec<(String, u64, u64, u32, Value)>,
        metadata: BTreeMap<String, BTreeMap<String, String>>,
    }

    impl Read {
        fn on(&self, topic: &str) -> Vec<&(String, u64, u64, u32, Value)> {
            self.messages.iter().filter(|m| m.0 == topic).collect()
        }

        /// The one message on a static topic.
        fn only(&self, topic: &str) -> &Value {
            let on = self.on(topic);
            assert_eq!(on.len(), 1, "{topic}");
            assert_eq!((on[0].1, on[0].2, on[0].3), (0, 0, 0), "{topic}");
            &on[0].4
        }

        /// The GeoJSON inside the `foxglove.GeoJSON` message on `topic`.
        fn geojson(&self, topic: &str) -> Value {
            serde_json::from_str(self.only(topic)["geojson"].as_str().unwrap()).unwrap()
        }
    }

    /// Reads `bytes`, holding every message to its channel's schema.
    fn read_back(bytes: &[u8]) -> Read {
        let summary = mcap::Summary::read(bytes).unwrap().expect("a summary");
        let mut channels = BTreeMap::new();
        let mut schemas = BTreeMap::new();
        for channel in summary.channels.values() {
            let schema = channel.schema.as_ref().expect("a schema");
            let text: Value = serde_json::from_slice(&schema.data).unwrap();
            schemas.insert(channel.topic.clone(), text);
            channels.insert(
                channel.topic.clone(),
                (
                    schema.name.clone(),
                    schema.encoding.clone(),
                    channel.message_encoding.clone(),
                ),
            );
        }
        let stats = summary.stats.as_ref().expect("statistics");
        let counts = stats
            .channel_message_counts
            .iter()
            .map(|(id, n)| (summary.channels[id].topic.clone(), *n))
            .collect();
        let mut messages = Vec::new();
        for message in mcap::MessageStream::new(bytes).unwrap() {
            let m = message.unwrap();
            let value: Value = serde_json::from_slice(&m.data).unwrap();
            let topic = m.channel.topic.clone();
            if let Err(why) = conforms(&value, &schemas[&topic]) {
                panic!("a {topic} message does not conform: {why}: {value}");
            }
            messages.push((topic, m.log_time, m.publish_time, m.sequence, value));
        }
        assert_eq!(stats.message_count, messages.len() as u64);
        let metadata = summary
            .metadata_indexes
            .iter()
            .map(|index| {
                let record = mcap::read::metadata(bytes, index).unwrap();
                (record.name, record.metadata)
            })
            .collect();
        Read {
            channels,
            counts,
            messages,
            metadata,
        }
    }

    /// Whether `value` is what `schema` describes, for the parts of JSON
    /// Schema that Foxglove's schemas use; members the schema does not
    /// name are refused too, so a misspelt one fails.
    fn conforms(value: &Value, schema: &Value) -> Result<(), String> {
        if let Some(options) = schema.get("oneOf") {
            let options = options.as_array().unwrap();
            return if options.iter().any(|o| o.get("const") == Some(value)) {
                Ok(())
            } else {
                Err(format!("{value} is none of {}", schema["title"]))
            };
        }
        let kind = schema["type"].as_str().unwrap();
        let fits = match kind {
            "object" => {
                let object = value.as_object().ok_or("not an object")?;
                for required in schema["required"].as_array().into_iter().flatten() {
                    let required = required.as_str().unwrap();
                    if !object.contains_key(required) {
                        return Err(format!("`{required}` is missing"));
                    }
                }
                for (name, member) in object {
                    let described = schema["properties"]
                        .get(name)
                        .ok_or_else(|| format!("`{name}` is not in the schema"))?;
                    conforms(member, described).map_err(|why| format!("{name}: {why}"))?;
                }
                true
            }
            "array" => {
                let items = value.as_array().ok_or("not an array")?;
                let n = items.len() as u64;
                if schema
                    .get("minItems")
                    .is_some_and(|min| n < min.as_u64().unwrap())
                    || schema
                        .get("maxItems")
                        .is_some_and(|max| n > max.as_u64().unwrap())
                {
                    return Err(format!("{n} items"));
                }
                for item in items {
                    conforms(item, &schema["items"])?;
                }
                true
            }
            "string" => value.is_string(),
            "number" => value.is_number(),
            "integer" => value.as_i64().is_some_and(|i| {
                schema
                    .get("minimum")
                    .is_none_or(|min| i >= min.as_i64().unwrap())
                    && schema
                        .get("maximum")
                        .is_none_or(|max| i <= max.as_i64().unwrap())
            }),
            "boolean" => value.is_boolean(),
            other => return Err(format!("the test knows no type `{other}`")),
        };
        if fits {
            Ok(())
        } else {
            Err(format!("{value} is not a valid {kind}"))
        }
    }

    fn channel(schema: &str) -> (String, String, String) {
        (
            schema.to_owned(),
            "jsonschema".to_owned(),
            "json".to_owned(),
        )
    }

    /// `[lon, lat]` of a GeoJSON position.
    fn lon_lat(position: &Value) -> [f64; 2] {
        let p = position.as_array().unwrap();
        assert_eq!(p.len(), 2);
        let [lon, lat] = [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()];
        assert!((-180.0..=180.0).contains(&lon) && (-90.0..=90.0).contains(&lat));
        [lon, lat]
    }

    /// `[x, y]` of a point on the ground.
    fn xy(point: &Value) -> [f64; 2] {
        assert_eq!(point["z"], 0);
        [point["x"].as_f64().unwrap(), point["y"].as_f64().unwrap()]
    }

    #[test]
    fn a_geographic_plan_records_the_map_and_the_scene() {
        let case = Case::new();
        let route = case.route(true);
        let read = read_back(&plan(&route, &options()).unwrap());
        assert_eq!(
            read.channels,
            BTreeMap::from([
                (BOUNDARY.to_owned(), channel("foxglove.GeoJSON")),
                (SCENE.to_owned(), channel("foxglove.SceneUpdate")),
                (WAYPOINTS.to_owned(), channel("foxglove.GeoJSON")),
            ])
        );
        assert_eq!(
            read.counts,
            BTreeMap::from([
                (BOUNDARY.to_owned(), 1),
                (SCENE.to_owned(), 1),
                (WAYPOINTS.to_owned(), 1),
            ])
        );
        assert_eq!(
            read.metadata[METADATA],
            BTreeMap::from([
                ("frame_id".to_owned(), "odom".to_owned()),
                ("origin_latitude".to_owned(), "45.7537".to_owned()),
                ("origin_longitude".to_owned(), "21.2257".to_owned()),
            ])
        );

        let samples = case.contour.samples();
        let boundary = read.geojson(BOUNDARY);
        assert_eq!(boundary["type"], "FeatureCollection");
        let features = boundary["features"].as_array().unwrap();
        assert_eq!(features.len(), 1);
        assert_eq!(features[0]["geometry"]["type"], "LineString");
        assert_eq!(features[0]["properties"]["vicinity_diameter"], 1.6);
        assert_eq!(features[0]["properties"]["samples"], 40);
        let ring = features[0]["geometry"]["coordinates"].as_array().unwrap();
        assert_eq!(ring.len(), samples.len() + 1);
        assert_eq!(ring[0], ring[samples.len()]);
        for (position, sample) in ring.iter().zip(samples) {
            let expected = case.frame.to_geographic([sample.point.x, sample.point.y]);
            assert_eq!(lon_lat(position), expected);
            // The paper's circle is 5 m across: within 10⁻⁴° of the origin.
            assert!((expected[0] - ORIGIN[0]).abs() < 1e-4);
            assert!((expected[1] - ORIGIN[1]).abs() < 1e-4);
        }

        let waypoints = read.geojson(WAYPOINTS);
        let features = waypoints["features"].as_array().unwrap();
        assert_eq!(features.len(), 1 + case.waypoints.len());
        assert_eq!(features[0]["geometry"]["type"], "LineString");
        let path = features[0]["geometry"]["coordinates"].as_array().unwrap();
        assert_eq!(path.len(), case.waypoints.len());
        for (i, (feature, w)) in features[1..].iter().zip(&case.waypoints).enumerate() {
            assert_eq!(feature["geometry"]["type"], "Point");
            let expected = case.frame.to_geographic([w.x, w.y]);
            assert_eq!(lon_lat(&feature["geometry"]["coordinates"]), expected);
            assert_eq!(lon_lat(&path[i]), expected);
            assert_eq!(feature["properties"]["index"], w.index);
            assert_eq!(feature["properties"]["yaw"], case.yaws[i]);
        }

        let scene = read.only(SCENE);
        let entities = scene["entities"].as_array().unwrap();
        assert_eq!(entities.len(), 1);
        assert_eq!(entities[0]["frame_id"], "odom");
        let lines = entities[0]["lines"].as_array().unwrap();
        assert_eq!(lines.len(), 2);
        let contour = lines[0]["points"].as_array().unwrap();
        assert_eq!(contour.len(), samples.len() + 1);
        assert_eq!(contour[0], contour[samples.len()]);
        for (point, sample) in contour.iter().zip(samples) {
            assert_eq!(xy(point), [sample.point.x, sample.point.y]);
        }
        let path = lines[1]["points"].as_array().unwrap();
        assert_eq!(path.len(), case.waypoints.len());
        for (point, w) in path.iter().zip(&case.waypoints) {
            assert_eq!(xy(point), [w.x, w.y]);
        }
    }

    #[test]
    fn a_geographic_run_records_a_pose_and_a_fix_per_sample_at_its_time() {
        let case = Case::new();
        let n = case.samples.len();
        assert!(n > 100, "{n} samples");
        let read = read_back(&simulation(&case.run(true), &options()).unwrap());
        assert_eq!(read.channels.len(), 5);
        assert_eq!(read.channels[ROBOT_POSE], channel("foxglove.PoseInFrame"));
        assert_eq!(read.channels[ROBOT_FIX], channel("foxglove.LocationFix"));
        for topic in [BOUNDARY, WAYPOINTS, SCENE] {
            assert_eq!(read.counts[topic], 1, "{topic}");
            read.only(topic);
        }
        assert_eq!(read.counts[ROBOT_POSE], n as u64);
        assert_eq!(read.counts[ROBOT_FIX], n as u64);

        let times: Vec<u64> = read.messages.iter().map(|m| m.1).collect();
        assert!(times.windows(2).all(|t| t[0] <= t[1]));
        let poses = read.on(ROBOT_POSE);
        let fixes = read.on(ROBOT_FIX);
        for (i, s) in case.samples.iter().enumerate() {
            let ns = (s.t * 1e9).round() as u64;
            for (topic, message) in [(ROBOT_POSE, poses[i]), (ROBOT_FIX, fixes[i])] {
                let (_, log, publish, sequence, value) = message;
                assert_eq!(
                    (*log, *publish, *sequence),
                    (ns, ns, i as u32),
                    "{topic} {i}"
                );
                assert_eq!(value["timestamp"]["sec"], ns / 1_000_000_000);
                assert_eq!(value["timestamp"]["nsec"], ns % 1_000_000_000);
                assert_eq!(value["frame_id"], "odom");
            }
            let pose = &poses[i].4["pose"];
            assert_eq!(xy(&pose["position"]), [s.x, s.y]);
            let [qx, qy, qz, qw] = quaternion(s.theta);
            let q = &pose["orientation"];
            assert_eq!([&q["x"], &q["y"], &q["z"], &q["w"]], [qx, qy, qz, qw]);
            let fix = &fixes[i].4;
            let [lon, lat] = case.frame.to_geographic([s.x, s.y]);
            assert_eq!(
                [fix["longitude"].as_f64(), fix["latitude"].as_f64()],
                [Some(lon), Some(lat)]
            );
            assert_eq!(fix["altitude"], 0);
            assert_eq!(fix["position_covariance_type"], 0);
            assert_eq!(
                fix["position_covariance"],
                serde_json::json!([0, 0, 0, 0, 0, 0, 0, 0, 0])
            );
        }
        // The default output interval, 0.1 s, from 0.
        assert_eq!(read.on(ROBOT_POSE)[3].1, 300_000_000);
    }

    #[test]
    fn without_a_frame_only_the_local_channels_are_recorded() {
        let case = Case::new();
        let read = read_back(&plan(&case.route(false), &options()).unwrap());
        assert_eq!(
            read.channels,
            BTreeMap::from([(SCENE.to_owned(), channel("foxglove.SceneUpdate"))])
        );
        assert_eq!(read.messages.len(), 1);
        assert_eq!(
            read.metadata[METADATA],
            BTreeMap::from([("frame_id".to_owned(), "odom".to_owned())])
        );

        let read = read_back(&simulation(&case.run(false), &options()).unwrap());
        assert_eq!(
            read.channels,
            BTreeMap::from([
                (ROBOT_POSE.to_owned(), channel("foxglove.PoseInFrame")),
                (SCENE.to_owned(), channel("foxglove.SceneUpdate")),
            ])
        );
        assert_eq!(read.counts[SCENE], 1);
        assert_eq!(read.counts[ROBOT_POSE], case.samples.len() as u64);
    }

    #[test]
    fn recordings_are_deterministic_and_exactly_sized() {
        let case = Case::new();
        for geographic in [true, false] {
            let run = case.run(geographic);
            let first = simulation(&run, &options()).unwrap();
            assert_eq!(simulation(&run, &options()).unwrap(), first);
            let recording = Recording {
                route: &run.route,
                samples: Some(run.samples),
                frame_id: "odom",
            };
            let measured = recording.write(Measure::default()).unwrap();
            assert_eq!(measured.length, first.len() as u64);
            assert_eq!(first.capacity(), first.len());
            assert_eq!(
                plan(&run.route, &options()).unwrap(),
                plan(&run.route, &options()).unwrap()
            );
        }
    }

    #[test]
    fn sample_times_round_to_the_nanosecond() {
        let at = |t: f64| Stamp::of(t).map(|s| (s.nanoseconds, s.sec, s.nsec));
        assert_eq!(at(0.0).unwrap(), (0, 0, 0));
        assert_eq!(at(0.1 * 3.0).unwrap(), (300_000_000, 0, 300_000_000));
        assert_eq!(at(2.9999999999).unwrap(), (3_000_000_000, 3, 0));
        assert_eq!(
            at(12.345_678_901_4).unwrap(),
            (12_345_678_901, 12, 345_678_901)
        );
        assert_eq!(
            at(4_294_967_295.5).unwrap(),
            (4_294_967_295_500_000_000, u32::MAX, 500_000_000)
        );
        for t in [
            -1e-9,
            4_294_967_295.999_999_9,
            4_294_967_296.0,
            f64::NAN,
            f64::INFINITY,
        ] {
            assert!(
                matches!(Stamp::of(t), Err(ServiceError::Internal(_))),
                "{t}"
            );
        }
    }

    #[test]
    fn geojson_is_escaped_into_its_string() {
        let mut out = b"\"".to_vec();
        let mut escaped = Escaped(&mut out);
        let mut w = Writer::new(&mut escaped);
        w.raw(b"{\"a\":");
        w.string("b\\\"c\"\n\u{1}\u{e9}");
        w.raw(b",\"raw\":\"\x1f\"}");
        out.push(b'"');
        let text = String::from_utf8(out).unwrap();
        assert_eq!(
            text,
            r#""{\"a\":\"b\\\\\\\"c\\\"\\n\\u0001é\",\"raw\":\"\u001f\"}""#
        );
        let inner: String = serde_json::from_str(&text).unwrap();
        assert_eq!(
            inner,
            "{\"a\":\"b\\\\\\\"c\\\"\\n\\u0001é\",\"raw\":\"\u{1f}\"}"
        );
    }

    #[test]
    fn the_schemas_are_foxgloves_compacted() {
        for (schema, length) in [
            (&GEOJSON, 281),
            (&LOCATION_FIX, 2905),
            (&POSE_IN_FRAME, 1323),
            (&SCENE_UPDATE, 21_644),
        ] {
            let value: Value = serde_json::from_str(schema.text).unwrap();
            assert_eq!(value["title"], schema.name);
            assert_eq!(
                value["$comment"],
                "Generated by https://github.com/foxglove/foxglove-sdk"
            );
            assert_eq!(schema.text.len(), length, "{}", schema.name);
        }
    }
}
