//! VDA 5050 2.1 `order` messages (§6.6 Topic "order"): a finite plan as
//! one order, an endless plan as a stream of order updates.
//!
//! # Mapping
//!
//! - **Waypoint → node.** Waypoint n is the node `wp-n`: its `nodePosition`
//!   is the waypoint in the plan's local metric frame (`x`, `y` in metres,
//!   on the map `mapId`), its `theta` the waypoint's heading (REP 103, the
//!   same counter-clockwise radians from local +x as the VDA 5050 map
//!   coordinate system), in (−π, π]. A node faces the next waypoint, so
//!   the robot arrives pointing where it goes next.
//! - **Consecutive pair → edge.** Waypoints i and j = i + 1 are joined by
//!   the edge `e-i-j`. The plan does not say how to drive between them, so
//!   edges carry no `trajectory`, no `orientation` and no speed limit: the
//!   vehicle plans the way itself (§6.1.1: optional fields only where the
//!   vehicle supports them).
//! - **Vicinity radius → `allowedDeviationXY`.** Every waypoint lies in a
//!   circle of diameter d around its contour sample, and no point of that
//!   circle is more predictable than another; passing within d/2 of a node
//!   counts as traversing it (§6.6.6, nodePosition). Without a vicinity the
//!   member is left out, and the vehicle's own tolerance applies.
//! - **`sequenceId`.** Counted over nodes and edges from the order's first
//!   node (§6.6.2): node k has 2k, the edge leaving it 2k + 1, whatever the
//!   waypoints' plan indices are.
//! - No actions (`actions: []`), no `zoneSetId`. The header's `timestamp`,
//!   `manufacturer`, `serialNumber`, `orderId` and `mapId` are the request's
//!   [`ExportOptions`]; `version` is [`VERSION`].
//!
//! # Order updates
//!
//! An endless plan cannot be one message. [`OrderUpdates`] cuts it into
//! updates of one order, following §6.6.1 (Concept and logic) and §6.6.2
//! (Orders and order update):
//!
//! - Every update has the same `orderId`; `orderUpdateId` and `headerId`
//!   count the messages from 0.
//! - Update 0 releases the first `window` nodes (the base; its last node is
//!   the decision point) and shows the next `horizon` nodes unreleased (the
//!   horizon).
//! - Every later update begins with the stitching node, the previous
//!   update's decision point, resent unchanged (same `nodeId`, `sequenceId`
//!   and contents: "the contents of the stitching node … are not changed"),
//!   then releases the next `window` nodes and shows the following `horizon`
//!   nodes unreleased. The previous base is never resent.
//! - An edge is released when both its nodes are; edges into the horizon
//!   are not. Nothing released follows something unreleased.
//! - A `sequenceId`, once given, never changes: a horizon node keeps its
//!   number, and its contents, when a later update releases it.
//!
//! Each update needs one waypoint past the last node it shows, for that
//! node's heading; the last update of a finite stream ([`OrderUpdates::finish`])
//! releases everything left, its last node keeping the heading before it.
//!
//! `sequenceId`, `headerId` and `orderUpdateId` are `uint32` in §6.6.6.
//! [`order`] refuses a plan whose numbers would pass 2³² − 1; a stream
//! passes it after 2³¹ nodes, long after a master control should have
//! issued a new order.
//!
//! Messages are compact JSON without a trailing newline, members in the
//! order of §6.6.6, numbers in serde_json's shortest round-trip form; the
//! same input gives the same bytes. The vendored `order.schema` (in
//! `vendor/vda5050-2.1.0/`) and `.ci/exports/check_vda5050.py` check them.

use std::collections::VecDeque;
use std::f64::consts::{PI, TAU};

use patrol_core::Waypoint;

use super::export::{ExportOptions, Route, headings};
use super::writer::{Writer, exact};
use crate::error::ServiceError;
use crate::session::OrderProgress;

/// The protocol version every message declares (`version`, §6.4).
pub const VERSION: &str = "2.1.0";

/// Largest `sequenceId` (and `headerId`, `orderUpdateId`) the protocol
/// carries: a `uint32`.
const MAX_ID: u64 = u32::MAX as u64;

/// A finite plan as one VDA 5050 order, every node and edge released.
///
/// Node k is the route's waypoint k, with `sequenceId` 2k and `theta` the
/// route's yaw k; `allowedDeviationXY` is half the vicinity diameter.
///
/// # Errors
/// [`ServiceError::Internal`] if the order cannot be written: a route
/// without waypoints, with a yaw count that is not its waypoint count, a
/// number that is not finite, a negative vicinity diameter, or more than
/// 2³¹ waypoints (`sequenceId` is a `uint32`). Plans that pass validation
/// have none of these.
pub fn order(route: &Route<'_>, options: &ExportOptions) -> Result<Vec<u8>, ServiceError> {
    check_route(route)?;
    let header = Header {
        options,
        header_id: 0,
        order_update_id: 0,
        allowed_deviation: route.vicinity_diameter.map(|d| d / 2.0),
    };
    let nodes =
        route
            .waypoints
            .iter()
            .zip(route.yaws)
            .zip(0..)
            .map(|((&waypoint, &yaw), position)| Node {
                waypoint,
                position,
                theta: theta(yaw),
                released: true,
            });
    Ok(exact(|w| message(w, &header, nodes.clone())))
}

/// Why `route` cannot be written as an order, if it cannot.
fn check_route(route: &Route<'_>) -> Result<(), ServiceError> {
    let refuse = |why: String| Err(ServiceError::Internal(format!("VDA 5050 order: {why}")));
    let n = route.waypoints.len();
    if n == 0 {
        return refuse("a plan without waypoints has no first node".into());
    }
    if route.yaws.len() != n {
        return refuse(format!("{} yaws for {n} waypoints", route.yaws.len()));
    }
    if 2 * (n as u64 - 1) > MAX_ID {
        return refuse(format!("{n} waypoints overflow the uint32 sequenceId"));
    }
    if let Some(d) = route.vicinity_diameter {
        if !(d.is_finite() && d >= 0.0) {
            return refuse(format!("vicinity diameter {d} is not a length"));
        }
    }
    let finite = route
        .waypoints
        .iter()
        .zip(route.yaws)
        .all(|(w, yaw)| w.x.is_finite() && w.y.is_finite() && yaw.is_finite());
    if !finite {
        return refuse("a waypoint or yaw is not finite".into());
    }
    Ok(())
}

/// An endless plan as a sequence of order updates (§6.6.2), written as the
/// waypoints arrive.
///
/// It holds at most `window + horizon + 2` waypoints (the stitching node,
/// the nodes of the next update and the one after them), however long the
/// stream.
///
/// # Examples
/// ```
/// use patrol::render::export::ExportOptions;
/// use patrol::render::vda5050::OrderUpdates;
/// use patrol_core::Waypoint;
///
/// let mut updates = OrderUpdates::new(ExportOptions::default(), 2, 1, Some(0.5));
/// let mut sent = Vec::new();
/// for index in 0..6 {
///     let waypoint = Waypoint { index, x: index as f64, y: 0.0 };
///     sent.extend(updates.push(waypoint));
/// }
/// sent.extend(updates.finish());
/// // Update 0 once wp-0 … wp-3 are known (wp-3 gives wp-2's heading),
/// // update 1 after two more, and the rest when the stream ends.
/// assert_eq!(sent.len(), 3);
/// let first: serde_json::Value = serde_json::from_slice(&sent[0]).unwrap();
/// let released: Vec<bool> = first["nodes"]
///     .as_array()
///     .unwrap()
///     .iter()
///     .map(|n| n["released"].as_bool().unwrap())
///     .collect();
/// assert_eq!(released, [true, true, false]);
/// let second: serde_json::Value = serde_json::from_slice(&sent[1]).unwrap();
/// assert_eq!(second["orderUpdateId"], 1);
/// // It begins at the first update's decision point, wp-1.
/// assert_eq!(second["nodes"][0]["nodeId"], "wp-1");
/// assert_eq!(second["nodes"][0]["sequenceId"], 2);
/// ```
#[derive(Debug)]
pub struct OrderUpdates {
    options: ExportOptions,
    /// Nodes each update releases besides the stitching node, ≥ 1.
    window: usize,
    /// Unreleased nodes each update shows after its base, ≥ 0.
    horizon: usize,
    /// `allowedDeviationXY` of every node, metres.
    allowed_deviation: Option<f64>,
    /// From the second update on, the stitching node first; then the
    /// waypoints no update has released yet, in order.
    buffer: VecDeque<Waypoint>,
    /// Whether `buffer[0]` is the stitching node (released already).
    stitched: bool,
    /// k of `buffer[0]`: the node's `sequenceId` is 2k.
    position: u64,
    /// Messages written so far: the next `headerId` and `orderUpdateId`.
    sent: u64,
}

impl OrderUpdates {
    /// Updates releasing `window` new nodes each, `horizon` more unreleased.
    ///
    /// * `options`: the header's members and `mapId`, as for [`order`].
    /// * `window`: nodes each update releases besides the stitching node;
    ///   at least 1 (an update that releases nothing moves nothing). An
    ///   update is written every `window` waypoints.
    /// * `horizon`: unreleased nodes shown after the base; 0 sends no
    ///   horizon, so the vehicle knows only its base.
    /// * `diameter`: the vicinity diameter d, metres, finite and ≥ 0; each
    ///   node's `allowedDeviationXY` is d/2. `None` leaves it out.
    ///
    /// # Panics
    /// If `window` is 0 or `diameter` is not a finite length, the cases
    /// [`OrderUpdates::try_new`] refuses.
    pub fn new(
        options: ExportOptions,
        window: usize,
        horizon: usize,
        diameter: Option<f64>,
    ) -> Self {
        match Self::try_new(options, window, horizon, diameter) {
            Ok(updates) => updates,
            Err(e) => panic!("{e}"),
        }
    }

    /// [`OrderUpdates::new`], refusing what it panics on.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] at `/window` for a window of 0, at
    /// `/horizon` when `window + horizon + 1` overflows;
    /// [`ServiceError::Internal`] for a diameter that is negative or not
    /// finite (a validated plan's never is).
    pub fn try_new(
        options: ExportOptions,
        window: usize,
        horizon: usize,
        diameter: Option<f64>,
    ) -> Result<Self, ServiceError> {
        if window == 0 {
            return Err(ServiceError::invalid(
                "/window",
                "window = 0 is not allowed: each order update must release at least one node",
            ));
        }
        if window
            .checked_add(horizon)
            .and_then(|n| n.checked_add(2))
            .is_none()
        {
            return Err(ServiceError::invalid(
                "/horizon",
                format!("horizon = {horizon} is out of range for a window of {window}"),
            ));
        }
        if let Some(d) = diameter {
            if !(d.is_finite() && d >= 0.0) {
                return Err(ServiceError::Internal(format!(
                    "VDA 5050 order updates: vicinity diameter {d} is not a length"
                )));
            }
        }
        Ok(Self {
            options,
            window,
            horizon,
            allowed_deviation: diameter.map(|d| d / 2.0),
            buffer: VecDeque::new(),
            stitched: false,
            position: 0,
            sent: 0,
        })
    }

    /// Updates continuing an order from `progress`, as [`OrderUpdates::new`]
    /// sets them up otherwise: the first waypoint pushed is the node at
    /// `progress.position`, the stitching node once an update has been sent.
    /// Pushed the same waypoints from there, they write the same bytes as
    /// the updates that reached `progress` would have.
    ///
    /// # Errors
    /// Those of [`OrderUpdates::try_new`].
    pub fn resumed(
        options: ExportOptions,
        window: usize,
        horizon: usize,
        diameter: Option<f64>,
        progress: OrderProgress,
    ) -> Result<Self, ServiceError> {
        let mut updates = Self::try_new(options, window, horizon, diameter)?;
        updates.sent = progress.sent;
        updates.position = progress.position;
        updates.stitched = progress.sent > 0;
        Ok(updates)
    }

    /// How far the order has gone: what [`OrderUpdates::resumed`] continues
    /// from, at the state before [`OrderUpdates::first_held`].
    pub fn progress(&self) -> OrderProgress {
        OrderProgress {
            sent: self.sent,
            position: self.position,
        }
    }

    /// The plan index of the first waypoint held: the stitching node once
    /// an update has been sent, else the first waypoint pushed. `None`
    /// before any is pushed.
    pub fn first_held(&self) -> Option<u64> {
        self.buffer.front().map(|w| w.index)
    }

    /// Takes the next waypoint; returns an update (one JSON line, without
    /// its newline) when one is complete: every `window` waypoints, once
    /// the first `window + horizon + 1` are in.
    pub fn push(&mut self, waypoint: Waypoint) -> Option<Vec<u8>> {
        self.buffer.push_back(waypoint);
        let fresh = self.buffer.len() - usize::from(self.stitched);
        (fresh == self.window + self.horizon + 1).then(|| self.update(false))
    }

    /// The last update of a finite stream, releasing what is left; `None`
    /// when no waypoint came after the last update's decision point.
    pub fn finish(mut self) -> Option<Vec<u8>> {
        let fresh = self.buffer.len() - usize::from(self.stitched);
        (fresh > 0).then(|| self.update(true))
    }

    /// Writes the next update from the buffer and moves on to the one
    /// after: its decision point becomes the stitching node. The last
    /// update shows and releases every buffered waypoint; the others show
    /// all but the last and release the stitching node and `window` more.
    fn update(&mut self, last: bool) -> Vec<u8> {
        let stitch = usize::from(self.stitched);
        let waypoints = self.buffer.make_contiguous();
        let (shown, released) = if last {
            (waypoints.len(), waypoints.len())
        } else {
            (waypoints.len() - 1, stitch + self.window)
        };
        // The stitching node's heading is recomputed from the same two
        // waypoints as when it was first sent, so it is the same bits.
        let yaws = headings(&waypoints[..shown], waypoints.get(shown));
        let position = self.position;
        let nodes =
            waypoints[..shown]
                .iter()
                .zip(yaws)
                .zip(0..)
                .map(move |((&waypoint, yaw), k)| Node {
                    waypoint,
                    position: position + k,
                    theta: theta(yaw),
                    released: (k as usize) < released,
                });
        let header = Header {
            options: &self.options,
            header_id: self.sent,
            order_update_id: self.sent,
            allowed_deviation: self.allowed_deviation,
        };
        let bytes = exact(|w| message(w, &header, nodes.clone()));
        // Keep the decision point, the next update's stitching node.
        let done = released - 1;
        self.buffer.drain(..done);
        self.position += done as u64;
        self.stitched = true;
        self.sent += 1;
        bytes
    }
}

/// `yaw` in (−π, π], as `theta` takes it; a yaw already there is unchanged,
/// −π becomes π.
fn theta(yaw: f64) -> f64 {
    if yaw > -PI && yaw <= PI {
        return yaw;
    }
    // rem_euclid is in [0, 2π); t − 2π is exact there (Sterbenz), so a t
    // above π lands strictly above −π.
    let t = yaw.rem_euclid(TAU);
    if t > PI { t - TAU } else { t }
}

/// A node as a message writes it.
#[derive(Debug, Clone, Copy)]
struct Node {
    /// Where it is; its plan index names it.
    waypoint: Waypoint,
    /// k for the order's k-th node, from 0: `sequenceId` 2k, and 2k + 1 for
    /// the edge leaving it.
    position: u64,
    /// `theta`, radians in (−π, π].
    theta: f64,
    /// In the base (true) or the horizon (false).
    released: bool,
}

/// What a message holds besides its nodes and edges.
struct Header<'a> {
    options: &'a ExportOptions,
    header_id: u64,
    order_update_id: u64,
    /// `allowedDeviationXY` of every node, metres.
    allowed_deviation: Option<f64>,
}

/// One order message: `nodes` in order, and an edge between each two
/// consecutive ones, released when both its nodes are.
fn message(w: &mut Writer<'_>, header: &Header<'_>, nodes: impl Iterator<Item = Node> + Clone) {
    let options = header.options;
    w.raw(b"{\"headerId\":");
    w.integer(header.header_id);
    w.raw(b",\"timestamp\":");
    w.string(&options.timestamp);
    w.raw(b",\"version\":");
    w.string(VERSION);
    w.raw(b",\"manufacturer\":");
    w.string(&options.manufacturer);
    w.raw(b",\"serialNumber\":");
    w.string(&options.serial_number);
    w.raw(b",\"orderId\":");
    w.string(&options.order_id);
    w.raw(b",\"orderUpdateId\":");
    w.integer(header.order_update_id);
    w.raw(b",\"nodes\":[");
    for (i, node) in nodes.clone().enumerate() {
        if i > 0 {
            w.raw(b",");
        }
        write_node(w, &node, header.allowed_deviation, &options.map_id);
    }
    w.raw(b"],\"edges\":[");
    let mut nodes = nodes;
    if let Some(mut start) = nodes.next() {
        for (i, end) in nodes.enumerate() {
            if i > 0 {
                w.raw(b",");
            }
            write_edge(w, &start, &end);
            start = end;
        }
    }
    w.raw(b"]}");
}

/// `"wp-<index>"`.
fn node_id(w: &mut Writer<'_>, waypoint: &Waypoint) {
    w.raw(b"\"wp-");
    w.integer(waypoint.index);
    w.raw(b"\"");
}

fn write_node(w: &mut Writer<'_>, node: &Node, allowed_deviation: Option<f64>, map_id: &str) {
    w.raw(b"{\"nodeId\":");
    node_id(w, &node.waypoint);
    w.raw(b",\"sequenceId\":");
    w.integer(2 * node.position);
    w.raw(b",\"released\":");
    w.raw(if node.released { b"true" } else { b"false" });
    w.raw(b",\"nodePosition\":{\"x\":");
    w.number(node.waypoint.x);
    w.raw(b",\"y\":");
    w.number(node.waypoint.y);
    w.raw(b",\"theta\":");
    w.number(node.theta);
    if let Some(deviation) = allowed_deviation {
        w.raw(b",\"allowedDeviationXY\":");
        w.number(deviation);
    }
    w.raw(b",\"mapId\":");
    w.string(map_id);
    w.raw(b"},\"actions\":[]}");
}

/// The edge from `start` to the node after it, `end`.
fn write_edge(w: &mut Writer<'_>, start: &Node, end: &Node) {
    w.raw(b"{\"edgeId\":\"e-");
    w.integer(start.waypoint.index);
    w.raw(b"-");
    w.integer(end.waypoint.index);
    w.raw(b"\",\"sequenceId\":");
    w.integer(2 * start.position + 1);
    w.raw(b",\"released\":");
    w.raw(if start.released && end.released {
        b"true"
    } else {
        b"false"
    });
    w.raw(b",\"startNodeId\":");
    node_id(w, &start.waypoint);
    w.raw(b",\"endNodeId\":");
    node_id(w, &end.waypoint);
    w.raw(b",\"actions\":[]}");
}

#[cfg(test)]
mod tests {
    use nalgebra::Point2;
    use patrol_core::contour::{Circle, Contour, Direction, SampledContour, Sampling};
    use serde_json::Value;

    use super::*;

    /// Waypoints around a circle of radius 10 m, each a golden angle
    /// (≈ 137.5°) on from the last, so that the headings between them take
    /// every direction; indices from `first`.
    pub(super) fn scattered(first: u64, n: usize) -> Vec<Waypoint> {
        let golden = PI * (3.0 - 5f64.sqrt());
        (0..n as u64)
            .map(|k| {
                let (s, c) = (k as f64 * golden).sin_cos();
                Waypoint {
                    index: first + k,
                    x: 10.0 * c,
                    y: 10.0 * s,
                }
            })
            .collect()
    }

    pub(super) fn contour() -> SampledContour {
        let circle = Circle::new(
            Point2::new(0.0, 0.0),
            10.0,
            0.0,
            Direction::CounterClockwise,
        )
        .expect("a valid circle");
        Contour::Circle(circle)
            .sample(Sampling::Count(16))
            .expect("16 samples are in range")
    }

    fn route<'a>(
        waypoints: &'a [Waypoint],
        yaws: &'a [f64],
        contour: &'a SampledContour,
        diameter: Option<f64>,
    ) -> Route<'a> {
        Route {
            waypoints,
            yaws,
            contour,
            vicinity_diameter: diameter,
            frame: None,
        }
    }

    fn parse(bytes: &[u8]) -> Value {
        serde_json::from_slice(bytes).expect("a message is JSON")
    }

    fn nodes_of(message: &Value) -> &[Value] {
        message["nodes"].as_array().expect("nodes is an array")
    }

    fn edges_of(message: &Value) -> &[Value] {
        message["edges"].as_array().expect("edges is an array")
    }

    fn sequence_id(v: &Value) -> u64 {
        v["sequenceId"].as_u64().expect("sequenceId is an integer")
    }

    fn released(v: &Value) -> bool {
        v["released"].as_bool().expect("released is a boolean")
    }

    #[test]
    fn an_order_has_a_node_per_waypoint_and_an_edge_per_consecutive_pair() {
        let waypoints = scattered(100, 50);
        let yaws = headings(&waypoints, None);
        let contour = contour();
        let options = ExportOptions {
            map_id: "floor-2".into(),
            order_id: "patrol-7".into(),
            manufacturer: "ACME \"robots\"".into(),
            serial_number: "agv-12".into(),
            timestamp: "2024-05-01T12:00:00.00Z".into(),
            ..ExportOptions::default()
        };
        let body = order(&route(&waypoints, &yaws, &contour, Some(0.8)), &options).unwrap();
        assert_eq!(body.last(), Some(&b'}'), "no trailing newline");
        let order = parse(&body);
        assert_eq!(order["headerId"], 0);
        assert_eq!(order["timestamp"], "2024-05-01T12:00:00.00Z");
        assert_eq!(order["version"], "2.1.0");
        assert_eq!(order["manufacturer"], "ACME \"robots\"");
        assert_eq!(order["serialNumber"], "agv-12");
        assert_eq!(order["orderId"], "patrol-7");
        assert_eq!(order["orderUpdateId"], 0);
        assert!(order.get("zoneSetId").is_none());

        let nodes = nodes_of(&order);
        assert_eq!(nodes.len(), 50);
        for (k, (node, w)) in nodes.iter().zip(&waypoints).enumerate() {
            assert_eq!(node["nodeId"], format!("wp-{}", 100 + k));
            assert_eq!(sequence_id(node), 2 * k as u64);
            assert!(released(node));
            assert_eq!(node["actions"], Value::Array(vec![]));
            let position = &node["nodePosition"];
            assert_eq!(position["x"].as_f64(), Some(w.x));
            assert_eq!(position["y"].as_f64(), Some(w.y));
            assert_eq!(position["theta"].as_f64(), Some(yaws[k]));
            assert_eq!(position["allowedDeviationXY"].as_f64(), Some(0.4));
            assert_eq!(position["mapId"], "floor-2");
        }
        // The golden angle turns the headings all the way round.
        assert!(yaws.iter().any(|&y| y > 3.0) && yaws.iter().any(|&y| y < -3.0));

        let edges = edges_of(&order);
        assert_eq!(edges.len(), 49);
        for (k, edge) in edges.iter().enumerate() {
            assert_eq!(edge["edgeId"], format!("e-{}-{}", 100 + k, 101 + k));
            assert_eq!(sequence_id(edge), 2 * k as u64 + 1);
            assert!(released(edge));
            assert_eq!(edge["startNodeId"], nodes[k]["nodeId"]);
            assert_eq!(edge["endNodeId"], nodes[k + 1]["nodeId"]);
            assert_eq!(edge["actions"], Value::Array(vec![]));
        }
    }

    #[test]
    fn an_order_is_these_bytes() {
        let waypoints = [
            Waypoint {
                index: 3,
                x: 1.5,
                y: -0.0,
            },
            Waypoint {
                index: 4,
                x: 0.25,
                y: 2.0,
            },
        ];
        // −π is the same heading as π, the end of the range theta takes.
        let yaws = [-PI, 0.1];
        let contour = contour();
        let body = order(
            &route(&waypoints, &yaws, &contour, None),
            &ExportOptions::default(),
        )
        .unwrap();
        assert_eq!(
            String::from_utf8(body).unwrap(),
            concat!(
                r#"{"headerId":0,"timestamp":"1970-01-01T00:00:00.000Z","version":"2.1.0","#,
                r#""manufacturer":"patrol","serialNumber":"anonymous","orderId":"patrol","#,
                r#""orderUpdateId":0,"nodes":["#,
                r#"{"nodeId":"wp-3","sequenceId":0,"released":true,"nodePosition":"#,
                r#"{"x":1.5,"y":-0.0,"theta":3.141592653589793,"mapId":"map"},"actions":[]},"#,
                r#"{"nodeId":"wp-4","sequenceId":2,"released":true,"nodePosition":"#,
                r#"{"x":0.25,"y":2.0,"theta":0.1,"mapId":"map"},"actions":[]}],"#,
                r#""edges":[{"edgeId":"e-3-4","sequenceId":1,"released":true,"#,
                r#""startNodeId":"wp-3","endNodeId":"wp-4","actions":[]}]}"#,
            )
        );
    }

    #[test]
    fn a_single_waypoint_is_an_order_without_edges() {
        let waypoints = [Waypoint {
            index: 0,
            x: 0.0,
            y: 0.0,
        }];
        let contour = contour();
        let order = parse(
            &order(
                &route(&waypoints, &[0.0], &contour, Some(0.0)),
                &ExportOptions::default(),
            )
            .unwrap(),
        );
        assert_eq!(nodes_of(&order).len(), 1);
        assert_eq!(
            nodes_of(&order)[0]["nodePosition"]["allowedDeviationXY"].as_f64(),
            Some(0.0)
        );
        assert!(edges_of(&order).is_empty());
    }

    #[test]
    fn theta_is_in_the_half_open_range() {
        assert_eq!(theta(-PI), PI);
        assert_eq!(theta(PI), PI);
        assert_eq!(theta(-1.0), -1.0);
        assert_eq!(theta(3.0 * PI), PI);
        assert!((theta(TAU + 0.5) - 0.5).abs() < 1e-15);
        assert!((theta(-PI - 0.5) - (PI - 0.5)).abs() < 1e-15);
    }

    #[test]
    fn an_order_refuses_what_it_cannot_write() {
        let contour = contour();
        let waypoints = scattered(0, 3);
        let options = ExportOptions::default();
        let internal =
            |r: Result<Vec<u8>, ServiceError>| matches!(r, Err(ServiceError::Internal(_)));
        assert!(internal(order(&route(&[], &[], &contour, None), &options)));
        assert!(internal(order(
            &route(&waypoints, &[0.0; 2], &contour, None),
            &options
        )));
        assert!(internal(order(
            &route(&waypoints, &[0.0, f64::NAN, 0.0], &contour, None),
            &options
        )));
        assert!(internal(order(
            &route(&waypoints, &[0.0; 3], &contour, Some(-1.0)),
            &options
        )));
        let mut far = waypoints.clone();
        far[1].x = f64::INFINITY;
        assert!(internal(order(
            &route(&far, &[0.0; 3], &contour, None),
            &options
        )));
    }

    #[test]
    fn updates_refuse_an_empty_window() {
        let options = ExportOptions::default;
        assert!(matches!(
            OrderUpdates::try_new(options(), 0, 3, None),
            Err(ServiceError::Invalid(e)) if e[0].pointer == "/window"
        ));
        assert!(matches!(
            OrderUpdates::try_new(options(), 2, usize::MAX, None),
            Err(ServiceError::Invalid(e)) if e[0].pointer == "/horizon"
        ));
        assert!(matches!(
            OrderUpdates::try_new(options(), 1, 0, Some(f64::NAN)),
            Err(ServiceError::Internal(_))
        ));
        assert!(OrderUpdates::try_new(options(), 1, 0, Some(0.0)).is_ok());
    }

    #[test]
    #[should_panic(expected = "window = 0")]
    fn new_panics_on_an_empty_window() {
        let _ = OrderUpdates::new(ExportOptions::default(), 0, 0, None);
    }

    /// Pushes `waypoints` through updates of `window` and `horizon`, holds
    /// the buffer to its bound after every push, and returns every update
    /// parsed, the last one from `finish`.
    fn stream(waypoints: &[Waypoint], window: usize, horizon: usize) -> Vec<Value> {
        let mut updates = OrderUpdates::new(ExportOptions::default(), window, horizon, Some(1.5));
        let mut out = Vec::new();
        for &w in waypoints {
            if let Some(bytes) = updates.push(w) {
                assert_eq!(bytes.last(), Some(&b'}'), "no trailing newline");
                out.push(parse(&bytes));
            }
            assert!(updates.buffer.len() <= window + horizon + 2);
        }
        out.extend(updates.finish().map(|b| parse(&b)));
        out
    }

    /// Every rule of §6.6.1 and §6.6.2 over a stream of updates, and that
    /// the released nodes are `waypoints`, in order, once each, facing the
    /// next one.
    fn check_stream(updates: &[Value], waypoints: &[Waypoint], window: usize, horizon: usize) {
        let yaws = headings(waypoints, None);
        let mut released_nodes: Vec<&Value> = Vec::new();
        // Each horizon node as first shown, by sequenceId.
        let mut shown: std::collections::HashMap<u64, &Value> = Default::default();
        for (u, update) in updates.iter().enumerate() {
            let last = u + 1 == updates.len();
            assert_eq!(update["headerId"], u as u64);
            assert_eq!(update["orderUpdateId"], u as u64);
            assert_eq!(update["orderId"], "patrol");
            let nodes = nodes_of(update);
            let edges = edges_of(update);
            assert_eq!(edges.len() + 1, nodes.len());

            let base = nodes.iter().take_while(|n| released(n)).count();
            assert!(
                nodes[base..].iter().all(|n| !released(n)),
                "horizon after base"
            );
            let stitch = usize::from(u > 0);
            if !last {
                assert_eq!(base, stitch + window);
                assert_eq!(nodes.len(), stitch + window + horizon);
            } else {
                assert_eq!(base, nodes.len(), "the last update releases everything");
            }

            let first = sequence_id(&nodes[0]);
            if u == 0 {
                assert_eq!(first, 0);
            } else {
                // The stitching node: the previous decision point, unchanged.
                let previous = nodes_of(&updates[u - 1]);
                let decision = previous.iter().rev().find(|n| released(n)).unwrap();
                assert_eq!(&nodes[0], decision);
            }
            for (k, node) in nodes.iter().enumerate() {
                assert_eq!(sequence_id(node), first + 2 * k as u64);
            }
            for (k, edge) in edges.iter().enumerate() {
                assert_eq!(sequence_id(edge), first + 2 * k as u64 + 1);
                assert_eq!(edge["startNodeId"], nodes[k]["nodeId"]);
                assert_eq!(edge["endNodeId"], nodes[k + 1]["nodeId"]);
                assert_eq!(released(edge), released(&nodes[k + 1]));
            }

            for node in &nodes[stitch..] {
                let seq = sequence_id(node);
                match shown.get(&seq) {
                    // A horizon node keeps its contents once released.
                    Some(before) => assert_eq!(before["nodePosition"], node["nodePosition"]),
                    None => {
                        shown.insert(seq, node);
                    }
                }
            }
            released_nodes.extend(&nodes[stitch..base]);
        }

        assert_eq!(released_nodes.len(), waypoints.len());
        for (k, (node, w)) in released_nodes.iter().zip(waypoints).enumerate() {
            assert_eq!(node["nodeId"], format!("wp-{}", w.index));
            assert_eq!(sequence_id(node), 2 * k as u64);
            let position = &node["nodePosition"];
            assert_eq!(position["x"].as_f64(), Some(w.x));
            assert_eq!(position["y"].as_f64(), Some(w.y));
            assert_eq!(position["theta"].as_f64(), Some(theta(yaws[k])));
            assert_eq!(position["allowedDeviationXY"].as_f64(), Some(0.75));
        }
    }

    #[test]
    fn ten_thousand_waypoints_become_stitched_updates() {
        let waypoints = scattered(40, 10_000);
        // (window, horizon, updates): the first update after window +
        // horizon + 1 waypoints, one every window after it, and the rest.
        for (window, horizon, count) in
            [(1, 0, 10_000), (3, 2, 3_333), (7, 20, 1_426), (25, 1, 400)]
        {
            let updates = stream(&waypoints, window, horizon);
            assert_eq!(updates.len(), count, "window {window}, horizon {horizon}");
            check_stream(&updates, &waypoints, window, horizon);
        }
    }

    #[test]
    fn a_short_stream_is_one_update() {
        let waypoints = scattered(0, 4);
        let updates = stream(&waypoints, 3, 5);
        assert_eq!(updates.len(), 1);
        check_stream(&updates, &waypoints, 3, 5);
        assert!(
            OrderUpdates::new(ExportOptions::default(), 3, 5, None)
                .finish()
                .is_none()
        );

        let one = stream(&waypoints[..1], 1, 0);
        assert_eq!(one.len(), 1);
        assert_eq!(
            nodes_of(&one[0])[0]["nodePosition"]["theta"].as_f64(),
            Some(0.0)
        );
        assert!(edges_of(&one[0]).is_empty());
    }
}
