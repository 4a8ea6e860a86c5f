//! What every robot-stack export reads: a route of waypoints with their
//! headings, the contour they patrol, its vicinity, and, for a plan placed
//! on the Earth, its local frame.
//!
//! Headings follow REP 103: radians, 0 pointing east (local +x), growing
//! counter-clockwise. Waypoint n faces waypoint n + 1; the last one faces
//! the waypoint that would follow it, so a plan cut in two has the same
//! headings as the whole.

use patrol_core::Waypoint;
use patrol_core::contour::SampledContour;
use patrol_core::robot::RobotSample;

use crate::error::ServiceError;
use crate::geo::LocalFrame;

/// The frame every local pose is expressed in.
pub const MAP_FRAME: &str = "map";

/// A route to export.
#[derive(Debug, Clone, Copy)]
pub struct Route<'a> {
    /// The waypoints, in the local frame (metres east and north of the
    /// origin when `frame` is set).
    pub waypoints: &'a [Waypoint],
    /// Heading of each waypoint (REP 103), one per waypoint.
    pub yaws: &'a [f64],
    /// The sampled contour.
    pub contour: &'a SampledContour,
    /// The vicinity's diameter d, metres, when the plan has one.
    pub vicinity_diameter: Option<f64>,
    /// Where the local frame lies on the Earth, when it is known.
    pub frame: Option<&'a LocalFrame>,
}

impl Route<'_> {
    /// `[lon, lat]` of a local point, or the 406 that says why a
    /// geographic export needs an origin.
    ///
    /// # Errors
    /// [`ServiceError::NeedsOrigin`] for a plan in local metres without an
    /// `origin`.
    pub fn geographic(
        &self,
        local: [f64; 2],
        format: &'static str,
    ) -> Result<[f64; 2], ServiceError> {
        self.frame
            .map(|f| f.to_geographic(local))
            .ok_or(ServiceError::NeedsOrigin { format })
    }
}

/// How exports name things: frames, maps, the order and the vehicle.
/// Every member has a default, so a plain plan request exports as it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportOptions {
    /// The ROS frame of every pose (`header.frame_id`). Default `map`.
    pub frame_id: String,
    /// VDA 5050 `mapId` of every node position. Default `map`.
    pub map_id: String,
    /// VDA 5050 `orderId`. Default `patrol`.
    pub order_id: String,
    /// VDA 5050 `manufacturer`. Default `patrol`.
    pub manufacturer: String,
    /// VDA 5050 `serialNumber`. Default: the request's `robot_id`, or
    /// `anonymous`.
    pub serial_number: String,
    /// VDA 5050 `timestamp` (ISO 8601, UTC). Default
    /// `1970-01-01T00:00:00.000Z`, so that the same request gives the same
    /// bytes; a master sets it to when it issues the order.
    pub timestamp: String,
    /// Order updates on a stream: nodes each releases. Default 16.
    pub window: usize,
    /// Order updates on a stream: unreleased nodes after them. Default 16.
    pub horizon: usize,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            frame_id: MAP_FRAME.to_owned(),
            map_id: MAP_FRAME.to_owned(),
            order_id: "patrol".to_owned(),
            manufacturer: "patrol".to_owned(),
            serial_number: "anonymous".to_owned(),
            timestamp: "1970-01-01T00:00:00.000Z".to_owned(),
            window: 16,
            horizon: 16,
        }
    }
}

/// A simulated run to export: its route and the robot's sampled states.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// The plan the robot followed (its waypoints: those reached).
    pub route: Route<'a>,
    /// The robot's states, in time order.
    pub samples: &'a [RobotSample],
}

/// The heading of each waypoint toward the next; the last one toward
/// `following`, the waypoint after the plan, or, without it, the heading
/// before it (0 for a single waypoint).
pub fn headings(waypoints: &[Waypoint], following: Option<&Waypoint>) -> Vec<f64> {
    let mut yaws = Vec::with_capacity(waypoints.len());
    for (i, w) in waypoints.iter().enumerate() {
        let next = waypoints.get(i + 1).or(following);
        let yaw = match next {
            Some(n) => (n.y - w.y).atan2(n.x - w.x),
            None => yaws.last().copied().unwrap_or(0.0),
        };
        yaws.push(yaw);
    }
    yaws
}

/// The unit quaternion `[x, y, z, w]` of a rotation by `yaw` about the up
/// axis.
pub fn quaternion(yaw: f64) -> [f64; 4] {
    let (s, c) = (yaw / 2.0).sin_cos();
    [0.0, 0.0, s, c]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(index: u64, x: f64, y: f64) -> Waypoint {
        Waypoint { index, x, y }
    }

    #[test]
    fn headings_face_the_next_waypoint() {
        let ws = [w(0, 0.0, 0.0), w(1, 1.0, 0.0), w(2, 1.0, 1.0)];
        let yaws = headings(&ws, Some(&w(3, 0.0, 1.0)));
        assert_eq!(
            yaws,
            vec![0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI]
        );
        assert_eq!(headings(&ws, None)[2], std::f64::consts::FRAC_PI_2);
        assert_eq!(headings(&ws[..1], None), vec![0.0]);
    }

    #[test]
    fn quaternions_are_unit_rotations_about_up() {
        let q = quaternion(std::f64::consts::FRAC_PI_2);
        let norm: f64 = q.iter().map(|c| c * c).sum();
        assert!((norm - 1.0).abs() < 1e-15);
        assert!((q[2] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
    }
}
