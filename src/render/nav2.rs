//! Nav2 (ROS 2) messages of a plan, as JSON or as YAML.
//!
//! Three messages, with their members in the order of their definitions
//! (`nav_msgs` and `geometry_msgs` of ros2/common_interfaces, `nav2_msgs`
//! of Nav2 Jazzy and later, `geographic_msgs` of geographic_info's ROS 2
//! branch):
//!
//! - `nav_msgs/msg/Path`: `std_msgs/Header header`,
//!   `geometry_msgs/PoseStamped[] poses`; a PoseStamped is a `header` and a
//!   `pose` (`position` x, y, z and `orientation` x, y, z, w).
//! - The goal of `nav2_msgs/action/FollowWaypoints`: `uint32
//!   number_of_loops`, `uint32 goal_index`, `geometry_msgs/PoseStamped[]
//!   poses`.
//! - The goal of `nav2_msgs/action/FollowGPSWaypoints`: `uint32
//!   number_of_loops`, `uint32 goal_index`, `geographic_msgs/GeoPose[]
//!   gps_poses`; a GeoPose is a `position` (latitude, longitude, altitude)
//!   and an `orientation`.
//!
//! Every stamp is zero (`sec: 0, nanosec: 0`), so the same plan gives the
//! same bytes; every header names [`ExportOptions::frame_id`]. Both goals
//! run the waypoints once (`number_of_loops: 0`) from the first
//! (`goal_index: 0`). Positions are the plan's local metres, height 0; an
//! orientation is the waypoint's heading (REP 103) as a rotation about up.
//!
//! GPS poses are the waypoints' WGS 84 latitude and longitude, altitude 0.
//! Nav2's waypoint follower copies a GeoPose's orientation unchanged onto
//! the map-frame pose it makes of it, so the orientation is the heading in
//! the local frame, which is the map frame when robot_localization's datum
//! is the plan's origin. The goal holds nothing but the message's members,
//! so `ros2 action send_goal` takes it as it is; the GPS waypoint demo's
//! file (`waypoints`: latitude, longitude, yaw) follows from it, yaw being
//! `2·atan2(z, w)` of the orientation.
//!
//! JSON is compact. YAML is what `ros2 topic pub` and `ros2 action
//! send_goal` read with PyYAML: the message's top-level members in block
//! style, each list item a flow mapping on a line of its own. Its numbers
//! are the JSON's shortest round-trip digits, with `.0` before a bare
//! exponent (`1.0e+21`), because YAML 1.1 reads `1e+21` as a string; its
//! strings are double-quoted with every character outside printable ASCII
//! escaped. Either parses to the same tree.

use super::export::{ExportOptions, Route, quaternion};
use super::writer::{Writer, exact};
use super::{Nav2Message, Syntax};
use crate::error::ServiceError;

/// What a geographic export without an origin is called in its 406.
const GPS_FORMAT: &str = "Nav2 FollowGPSWaypoints";

/// A plan as a Nav2 message in `syntax`.
///
/// # Errors
/// [`ServiceError::NeedsOrigin`] for GPS waypoints of a plan without a
/// frame; [`ServiceError::Internal`] when the route has not one heading per
/// waypoint.
pub fn render(
    route: &Route<'_>,
    options: &ExportOptions,
    message: Nav2Message,
    syntax: Syntax,
) -> Result<Vec<u8>, ServiceError> {
    if route.yaws.len() != route.waypoints.len() {
        return Err(ServiceError::Internal(format!(
            "{} headings for {} waypoints",
            route.yaws.len(),
            route.waypoints.len()
        )));
    }
    let frame_id = options.frame_id.as_str();
    let body = match message {
        Nav2Message::Path => exact(|w| {
            let mut out = Out::new(w, syntax);
            out.begin();
            out.top_member(true, "header");
            header(&mut out, frame_id);
            poses(&mut out, route, frame_id);
            out.end();
        }),
        Nav2Message::FollowWaypoints => exact(|w| {
            let mut out = Out::new(w, syntax);
            goal_start(&mut out);
            poses(&mut out, route, frame_id);
            out.end();
        }),
        Nav2Message::FollowGpsWaypoints => {
            let Some(frame) = route.frame else {
                return Err(ServiceError::NeedsOrigin { format: GPS_FORMAT });
            };
            // Converted once: `exact` writes the body twice.
            let lon_lat: Vec<[f64; 2]> = frame
                .to_geographic_all(route.waypoints.iter().map(|p| [p.x, p.y]))
                .collect();
            exact(|w| {
                let mut out = Out::new(w, syntax);
                goal_start(&mut out);
                out.top_list(
                    false,
                    "gps_poses",
                    lon_lat.iter().zip(route.yaws),
                    |out, (&geo, &yaw)| {
                        geo_pose(out, geo, yaw);
                    },
                );
                out.end();
            })
        }
    };
    Ok(body)
}

/// `poses`, the route's waypoints as PoseStamped in `frame_id`: the Path's
/// and the FollowWaypoints goal's.
fn poses(out: &mut Out<'_, '_>, route: &Route<'_>, frame_id: &str) {
    out.top_list(
        false,
        "poses",
        route.waypoints.iter().zip(route.yaws),
        |out, (p, &yaw)| {
            pose_stamped(out, frame_id, [p.x, p.y], yaw);
        },
    );
}

/// `number_of_loops` and `goal_index` of both goals: the waypoints once,
/// from the first.
fn goal_start(out: &mut Out<'_, '_>) {
    out.begin();
    out.top_member(true, "number_of_loops");
    out.integer(0);
    out.top_member(false, "goal_index");
    out.integer(0);
}

/// A `std_msgs/Header` stamped at time zero.
fn header(out: &mut Out<'_, '_>, frame_id: &str) {
    out.open();
    out.member(true, "stamp");
    out.open();
    out.member(true, "sec");
    out.integer(0);
    out.member(false, "nanosec");
    out.integer(0);
    out.close();
    out.member(false, "frame_id");
    out.string(frame_id);
    out.close();
}

/// A `geometry_msgs/PoseStamped` at `position_in_local` (metres, height 0)
/// facing `yaw`.
fn pose_stamped(out: &mut Out<'_, '_>, frame_id: &str, position_in_local: [f64; 2], yaw: f64) {
    out.open();
    out.member(true, "header");
    header(out, frame_id);
    out.member(false, "pose");
    out.open();
    out.member(true, "position");
    out.open();
    out.member(true, "x");
    out.number(position_in_local[0]);
    out.member(false, "y");
    out.number(position_in_local[1]);
    out.member(false, "z");
    out.number(0.0);
    out.close();
    out.member(false, "orientation");
    orientation(out, yaw);
    out.close();
    out.close();
}

/// A `geographic_msgs/GeoPose` at `[lon, lat]` (degrees, altitude 0)
/// facing `yaw`.
fn geo_pose(out: &mut Out<'_, '_>, [lon, lat]: [f64; 2], yaw: f64) {
    out.open();
    out.member(true, "position");
    out.open();
    out.member(true, "latitude");
    out.number(lat);
    out.member(false, "longitude");
    out.number(lon);
    out.member(false, "altitude");
    out.number(0.0);
    out.close();
    out.member(false, "orientation");
    orientation(out, yaw);
    out.close();
}

/// A `geometry_msgs/Quaternion` turning by `yaw` about up.
fn orientation(out: &mut Out<'_, '_>, yaw: f64) {
    let [x, y, z, w] = quaternion(yaw);
    out.open();
    for (i, (name, value)) in [("x", x), ("y", y), ("z", z), ("w", w)]
        .into_iter()
        .enumerate()
    {
        out.member(i == 0, name);
        out.number(value);
    }
    out.close();
}

/// A message written in one syntax: the top level (JSON object, YAML block
/// mapping), mappings within it (JSON object, YAML flow mapping), scalars
/// and the one list of the message.
struct Out<'w, 'a> {
    w: &'w mut Writer<'a>,
    syntax: Syntax,
    floats: zmij::Buffer,
}

impl<'w, 'a> Out<'w, 'a> {
    fn new(w: &'w mut Writer<'a>, syntax: Syntax) -> Self {
        Self {
            w,
            syntax,
            floats: zmij::Buffer::new(),
        }
    }

    fn begin(&mut self) {
        if self.syntax == Syntax::Json {
            self.w.raw(b"{");
        }
    }

    fn end(&mut self) {
        match self.syntax {
            Syntax::Json => self.w.raw(b"}"),
            Syntax::Yaml => self.w.raw(b"\n"),
        }
    }

    /// A member of the top-level mapping, its value (a scalar or a
    /// mapping) to follow.
    fn top_member(&mut self, first: bool, name: &str) {
        match self.syntax {
            Syntax::Json => self.member(first, name),
            Syntax::Yaml => {
                if !first {
                    self.w.raw(b"\n");
                }
                self.w.raw(name.as_bytes());
                self.w.raw(b": ");
            }
        }
    }

    /// A member of a nested mapping, its value to follow.
    fn member(&mut self, first: bool, name: &str) {
        match self.syntax {
            Syntax::Json => {
                self.w.raw(if first { b"\"" } else { b",\"" });
                self.w.raw(name.as_bytes());
                self.w.raw(b"\":");
            }
            Syntax::Yaml => {
                if !first {
                    self.w.raw(b", ");
                }
                self.w.raw(name.as_bytes());
                self.w.raw(b": ");
            }
        }
    }

    fn open(&mut self) {
        self.w.raw(b"{");
    }

    fn close(&mut self) {
        self.w.raw(b"}");
    }

    /// A top-level member whose value is a list, each item as `each`
    /// writes it (in YAML a block sequence, one item a line, or `[]`).
    fn top_list<T>(
        &mut self,
        first: bool,
        name: &str,
        items: impl Iterator<Item = T>,
        mut each: impl FnMut(&mut Self, T),
    ) {
        match self.syntax {
            Syntax::Json => {
                self.member(first, name);
                self.w.raw(b"[");
                for (i, item) in items.enumerate() {
                    if i > 0 {
                        self.w.raw(b",");
                    }
                    each(self, item);
                }
                self.w.raw(b"]");
            }
            Syntax::Yaml => {
                if !first {
                    self.w.raw(b"\n");
                }
                self.w.raw(name.as_bytes());
                self.w.raw(b":");
                let mut empty = true;
                for item in items {
                    self.w.raw(b"\n- ");
                    each(self, item);
                    empty = false;
                }
                if empty {
                    self.w.raw(b" []");
                }
            }
        }
    }

    fn integer(&mut self, value: u64) {
        self.w.integer(value);
    }

    fn number(&mut self, value: f64) {
        match self.syntax {
            Syntax::Json => self.w.number(value),
            Syntax::Yaml => yaml_number(self.w, &mut self.floats, value),
        }
    }

    fn string(&mut self, value: &str) {
        match self.syntax {
            Syntax::Json => self.w.string(value),
            Syntax::Yaml => yaml_string(self.w, value),
        }
    }
}

/// A float as YAML 1.1 (PyYAML) and 1.2 both read it back to the same
/// bits: the shortest round-trip digits, with a `.` and a signed exponent
/// when there is an exponent (`1.0e+21`, `5.0e-324`); `.nan`, `.inf`,
/// `-.inf` for the rest.
fn yaml_number(w: &mut Writer<'_>, floats: &mut zmij::Buffer, value: f64) {
    if value.is_nan() {
        w.raw(b".nan");
    } else if value.is_infinite() {
        w.raw(if value > 0.0 { b".inf" } else { b"-.inf" });
    } else {
        let text = floats.format_finite(value);
        match text.split_once(['e', 'E']) {
            None => w.raw(text.as_bytes()),
            Some((mantissa, exponent)) => {
                w.raw(mantissa.as_bytes());
                if !mantissa.contains('.') {
                    w.raw(b".0");
                }
                w.raw(b"e");
                if !exponent.starts_with(['+', '-']) {
                    w.raw(b"+");
                }
                w.raw(exponent.as_bytes());
            }
        }
    }
}

/// A double-quoted YAML string: printable ASCII as it is, `"` and `\`
/// escaped, everything else as `\uXXXX` or `\UXXXXXXXX`, so that no reader
/// meets a character YAML forbids in a stream.
fn yaml_string(w: &mut Writer<'_>, value: &str) {
    use std::fmt::Write as _;
    w.raw(b"\"");
    for c in value.chars() {
        match c {
            '"' => w.raw(b"\\\""),
            '\\' => w.raw(b"\\\\"),
            ' '..='~' => w.raw(&[c as u8]),
            c if (c as u32) <= 0xFFFF => {
                let _ = write!(w, "\\u{:04X}", c as u32);
            }
            c => {
                let _ = write!(w, "\\U{:08X}", c as u32);
            }
        }
    }
    w.raw(b"\"");
}

#[cfg(test)]
mod tests {
    use patrol_core::Waypoint;
    use serde_json::{Value, json};

    use super::*;
    use crate::domain::Limits;
    use crate::domain::plan::{Finiteness, PlanOutput, PlanSpec};
    use crate::geo::LocalFrame;
    use crate::render::plan::{route, yaws};
    use crate::wire::plan::PlanRequest;

    const MESSAGES: [Nav2Message; 3] = [
        Nav2Message::Path,
        Nav2Message::FollowWaypoints,
        Nav2Message::FollowGpsWaypoints,
    ];

    fn spec(json: &str) -> PlanSpec {
        let request: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&request, &Limits::default(), Finiteness::Finite).unwrap()
    }

    /// A circle of 5 m about the frame's origin in Zürich, 200 waypoints.
    fn circle() -> (PlanSpec, PlanOutput, Vec<f64>, LocalFrame) {
        let spec = spec(
            r#"{"contour":{"type":"circle","center":[0,0],"radius":5},"samples":40,"vicinity":{"diameter":1.6},"count":200}"#,
        );
        let out = spec.compute().unwrap();
        let yaws = yaws(&out);
        (spec, out, yaws, LocalFrame::new([8.545_594, 47.397_742]))
    }

    fn body(
        route: &Route<'_>,
        options: &ExportOptions,
        message: Nav2Message,
        syntax: Syntax,
    ) -> Vec<u8> {
        let body = render(route, options, message, syntax).unwrap();
        assert_eq!(body.capacity(), body.len());
        body
    }

    fn parsed(body: &[u8]) -> Value {
        serde_json::from_slice(body).unwrap()
    }

    fn bits(value: &Value) -> u64 {
        value.as_f64().unwrap().to_bits()
    }

    /// The orientation holds the quaternion of `yaw`, bit for bit.
    fn assert_faces(orientation: &Value, yaw: f64) {
        let q = quaternion(yaw);
        for (name, want) in ["x", "y", "z", "w"].into_iter().zip(q) {
            assert_eq!(bits(&orientation[name]), want.to_bits(), "{name} of {yaw}");
        }
        let z = orientation["z"].as_f64().unwrap();
        let w = orientation["w"].as_f64().unwrap();
        let back = 2.0 * z.atan2(w);
        let turn = (back - yaw).rem_euclid(2.0 * std::f64::consts::PI);
        assert!(
            turn.min(2.0 * std::f64::consts::PI - turn) < 1e-12,
            "{back} for {yaw}"
        );
    }

    fn assert_stamped(header: &Value, frame_id: &str) {
        assert_eq!(
            header,
            &json!({"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id})
        );
    }

    fn assert_poses(poses: &Value, waypoints: &[Waypoint], yaws: &[f64], frame_id: &str) {
        let poses = poses.as_array().unwrap();
        assert_eq!(poses.len(), waypoints.len());
        for ((pose, w), &yaw) in poses.iter().zip(waypoints).zip(yaws) {
            assert_eq!(pose.as_object().unwrap().len(), 2);
            assert_stamped(&pose["header"], frame_id);
            let position = &pose["pose"]["position"];
            assert_eq!(bits(&position["x"]), w.x.to_bits());
            assert_eq!(bits(&position["y"]), w.y.to_bits());
            assert_eq!(bits(&position["z"]), 0.0_f64.to_bits());
            assert_faces(&pose["pose"]["orientation"], yaw);
        }
    }

    #[test]
    fn a_path_holds_every_waypoint_bit_for_bit_in_the_frame_asked_for() {
        let (mut spec, out, yaws, _) = circle();
        spec.export.frame_id = "odom".into();
        let route = route(&spec, &out, &yaws);
        let path = parsed(&body(&route, &spec.export, Nav2Message::Path, Syntax::Json));
        assert_eq!(path.as_object().unwrap().len(), 2);
        assert_stamped(&path["header"], "odom");
        assert_poses(&path["poses"], &out.waypoints, &yaws, "odom");
    }

    #[test]
    fn a_follow_waypoints_goal_runs_its_poses_once_from_the_first() {
        let (spec, out, yaws, _) = circle();
        let route = route(&spec, &out, &yaws);
        let bytes = body(
            &route,
            &spec.export,
            Nav2Message::FollowWaypoints,
            Syntax::Json,
        );
        // Members in the order of the goal's definition.
        assert!(bytes.starts_with(br#"{"number_of_loops":0,"goal_index":0,"poses":[{"header":"#));
        let goal = parsed(&bytes);
        assert_eq!(goal.as_object().unwrap().len(), 3);
        assert_poses(&goal["poses"], &out.waypoints, &yaws, "map");
    }

    #[test]
    fn a_follow_gps_waypoints_goal_holds_latitude_longitude_and_heading() {
        let (spec, out, yaws, frame) = circle();
        let mut route = route(&spec, &out, &yaws);
        route.frame = Some(&frame);
        let bytes = body(
            &route,
            &spec.export,
            Nav2Message::FollowGpsWaypoints,
            Syntax::Json,
        );
        assert!(bytes.starts_with(
            br#"{"number_of_loops":0,"goal_index":0,"gps_poses":[{"position":{"latitude":47.39"#
        ));
        let goal = parsed(&bytes);
        assert_eq!(goal.as_object().unwrap().len(), 3);
        let poses = goal["gps_poses"].as_array().unwrap();
        assert_eq!(poses.len(), out.waypoints.len());
        for ((pose, w), &yaw) in poses.iter().zip(&out.waypoints).zip(&yaws) {
            let [lon, lat] = frame.to_geographic([w.x, w.y]);
            let position = &pose["position"];
            assert_eq!(bits(&position["latitude"]), lat.to_bits());
            assert_eq!(bits(&position["longitude"]), lon.to_bits());
            assert_eq!(bits(&position["altitude"]), 0.0_f64.to_bits());
            // Within 10 m of the origin.
            assert!((lat - 47.397_742).abs() < 1e-4 && (lon - 8.545_594).abs() < 1e-4);
            assert_faces(&pose["orientation"], yaw);
        }
    }

    #[test]
    fn gps_waypoints_need_an_origin_and_local_messages_do_not() {
        let (spec, out, yaws, _) = circle();
        let route = route(&spec, &out, &yaws);
        for syntax in [Syntax::Json, Syntax::Yaml] {
            assert!(matches!(
                render(
                    &route,
                    &spec.export,
                    Nav2Message::FollowGpsWaypoints,
                    syntax
                ),
                Err(ServiceError::NeedsOrigin { format: GPS_FORMAT })
            ));
            let empty = Route {
                waypoints: &[],
                yaws: &[],
                ..route
            };
            assert!(matches!(
                render(
                    &empty,
                    &spec.export,
                    Nav2Message::FollowGpsWaypoints,
                    syntax
                ),
                Err(ServiceError::NeedsOrigin { .. })
            ));
            assert!(render(&route, &spec.export, Nav2Message::Path, syntax).is_ok());
        }
        let short = Route {
            yaws: &yaws[1..],
            ..route
        };
        assert!(matches!(
            render(&short, &spec.export, Nav2Message::Path, Syntax::Json),
            Err(ServiceError::Internal(_))
        ));
    }

    /// The YAML this module writes, as JSON: the top-level block mapping
    /// line by line, each flow mapping with its keys quoted. A reader of
    /// this subset only; the CI check reads the YAML with PyYAML.
    fn yaml_as_json(yaml: &str) -> Value {
        fn flow(text: &str) -> Value {
            let mut json = String::new();
            let mut in_string = false;
            let mut escaped = false;
            let mut word = String::new();
            for c in text.chars() {
                if in_string {
                    json.push(c);
                    match c {
                        _ if escaped => escaped = false,
                        '\\' => escaped = true,
                        '"' => in_string = false,
                        _ => {}
                    }
                } else if c.is_ascii_lowercase() || c == '_' {
                    word.push(c);
                } else {
                    if !word.is_empty() {
                        if c == ':' {
                            json.push_str(&format!("\"{word}\""));
                        } else {
                            json.push_str(&word);
                        }
                        word.clear();
                    }
                    in_string = c == '"';
                    json.push(c);
                }
            }
            json.push_str(&word);
            serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"))
        }
        let mut top = serde_json::Map::new();
        let mut list: Option<(String, Vec<Value>)> = None;
        for line in yaml.lines() {
            if let Some(item) = line.strip_prefix("- ") {
                list.as_mut().expect("an item in a list").1.push(flow(item));
                continue;
            }
            if let Some((name, items)) = list.take() {
                top.insert(name, Value::Array(items));
            }
            let (name, value) = line.split_once(':').expect("a member");
            if value.is_empty() {
                list = Some((name.to_owned(), Vec::new()));
            } else {
                let value = value.strip_prefix(' ').expect("a space after the colon");
                top.insert(name.to_owned(), flow(value));
            }
        }
        if let Some((name, items)) = list {
            top.insert(name, Value::Array(items));
        }
        Value::Object(top)
    }

    #[test]
    fn yaml_reads_as_the_json_for_every_message_empty_or_not() {
        let (mut spec, out, yaws, frame) = circle();
        spec.export.frame_id = "base \"link\" \\ é".into();
        let mut full = route(&spec, &out, &yaws);
        full.frame = Some(&frame);
        let empty = Route {
            waypoints: &[],
            yaws: &[],
            ..full
        };
        for route in [full, empty] {
            for message in MESSAGES {
                let json = parsed(&body(&route, &spec.export, message, Syntax::Json));
                let yaml =
                    String::from_utf8(body(&route, &spec.export, message, Syntax::Yaml)).unwrap();
                assert!(
                    yaml.is_ascii() && (yaml.ends_with("]\n") || yaml.ends_with("}\n")),
                    "{yaml}"
                );
                // The top-level members, then one line a pose.
                let members = if message == Nav2Message::Path { 2 } else { 3 };
                assert_eq!(yaml.lines().count(), members + route.waypoints.len());
                assert_eq!(yaml_as_json(&yaml), json, "{message:?}");
            }
        }
    }

    #[test]
    fn two_waypoints_give_these_bytes() {
        let (spec, _, _, _) = circle();
        let waypoints = [
            Waypoint {
                index: 7,
                x: 1.5,
                y: -0.25,
            },
            Waypoint {
                index: 8,
                x: 1e21,
                y: 5e-324,
            },
        ];
        let yaws = [0.0, std::f64::consts::PI];
        let route = Route {
            waypoints: &waypoints,
            yaws: &yaws,
            contour: spec.plan.contour(),
            vicinity_diameter: None,
            frame: None,
        };
        let [_, _, z, w] = quaternion(std::f64::consts::PI);
        assert_eq!((z, w), (1.0, 6.123233995736766e-17));
        assert_eq!(
            String::from_utf8(body(&route, &spec.export, Nav2Message::Path, Syntax::Json)).unwrap(),
            concat!(
                r#"{"header":{"stamp":{"sec":0,"nanosec":0},"frame_id":"map"},"poses":["#,
                r#"{"header":{"stamp":{"sec":0,"nanosec":0},"frame_id":"map"},"pose":{"position":{"x":1.5,"y":-0.25,"z":0.0},"orientation":{"x":0.0,"y":0.0,"z":0.0,"w":1.0}}},"#,
                r#"{"header":{"stamp":{"sec":0,"nanosec":0},"frame_id":"map"},"pose":{"position":{"x":1e+21,"y":5e-324,"z":0.0},"orientation":{"x":0.0,"y":0.0,"z":1.0,"w":6.123233995736766e-17}}}]}"#,
            )
        );
        assert_eq!(
            String::from_utf8(body(
                &route,
                &spec.export,
                Nav2Message::FollowWaypoints,
                Syntax::Yaml
            ))
            .unwrap(),
            concat!(
                "number_of_loops: 0\n",
                "goal_index: 0\n",
                "poses:\n",
                "- {header: {stamp: {sec: 0, nanosec: 0}, frame_id: \"map\"}, pose: {position: {x: 1.5, y: -0.25, z: 0.0}, orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}}}\n",
                "- {header: {stamp: {sec: 0, nanosec: 0}, frame_id: \"map\"}, pose: {position: {x: 1.0e+21, y: 5.0e-324, z: 0.0}, orientation: {x: 0.0, y: 0.0, z: 1.0, w: 6.123233995736766e-17}}}\n",
            )
        );
    }

    #[test]
    fn yaml_numbers_have_a_point_before_any_exponent_and_read_back_to_their_bits() {
        let cases = [
            (1e21, "1.0e+21"),
            (5e-324, "5.0e-324"),
            (1e-7, "1.0e-7"),
            (-1.5e300, "-1.5e+300"),
            (-0.0, "-0.0"),
            (0.1, "0.1"),
            (123.0, "123.0"),
            (f64::NAN, ".nan"),
            (f64::INFINITY, ".inf"),
            (f64::NEG_INFINITY, "-.inf"),
        ];
        for (value, want) in cases {
            let text = exact(|w| yaml_number(w, &mut zmij::Buffer::new(), value));
            assert_eq!(String::from_utf8(text).unwrap(), want);
            if value.is_finite() {
                assert_eq!(
                    want.parse::<f64>().unwrap().to_bits(),
                    value.to_bits(),
                    "{want}"
                );
            }
        }
    }

    #[test]
    fn yaml_strings_escape_all_but_printable_ascii() {
        let text = exact(|w| yaml_string(w, "a \"b\" \\c\u{85}é\u{1F600}\n"));
        assert_eq!(
            String::from_utf8(text).unwrap(),
            r#""a \"b\" \\c\u0085\u00E9\U0001F600\u000A""#
        );
    }
}
