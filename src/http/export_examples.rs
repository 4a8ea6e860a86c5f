//! The export representations in the OpenAPI document, each with an
//! example the renderers themselves wrote from one small geographic plan,
//! so that no example can drift from what the service sends.
//!
//! The handlers' annotations state the core representations (JSON,
//! GeoJSON, CSV, SVG, NDJSON); this adds the robot stacks' formats to the
//! same responses.

use serde_json::{Value, json};
use utoipa::openapi::content::{Content, ContentBuilder};
use utoipa::openapi::schema::{ObjectBuilder, Schema, Type};
use utoipa::openapi::{OpenApi, RefOr};

use crate::domain::Limits;
use crate::domain::plan::{Finiteness, PlanOutput, PlanSpec};
use crate::render::vda5050::OrderUpdates;
use crate::render::{self, FLEET_FORMATS, Format, Nav2Message, PLAN_FORMATS, SIMULATION_FORMATS};
use crate::wire::plan::PlanRequest;

/// The plan every example is rendered from: four waypoints around a yard,
/// in WGS 84.
fn example_request() -> Value {
    json!({
        "contour": {"type": "polygon", "crs": "wgs84",
                    "vertices": [[21.2257, 45.7466], [21.2261, 45.7474], [21.2273, 45.7474], [21.2269, 45.7472], [21.2273, 45.7470]]},
        "samples": 20,
        "vicinity": {"diameter": 10.0},
        "chaos": {"seed": {"x": 0.1, "y": 0.1}},
        "count": 4,
        "export": {"map_id": "yard", "order_id": "yard-night", "manufacturer": "acme", "serial_number": "rover-7",
                   "window": 2, "horizon": 1}
    })
}

/// What each export is, for its entry in the document.
fn description(format: Format) -> &'static str {
    match format {
        Format::Nav2(Nav2Message::Path, _) => {
            "A ROS 2 `nav_msgs/Path`: PoseStamped poses in `frame_id` with REP 103 headings as quaternions"
        }
        Format::Nav2(Nav2Message::FollowWaypoints, _) => {
            "A Nav2 `FollowWaypoints` goal: the poses, `number_of_loops: 0`"
        }
        Format::Nav2(Nav2Message::FollowGpsWaypoints, _) => {
            "A Nav2 `FollowGPSWaypoints` goal: `latitude`, `longitude`, `yaw` per waypoint (plans on the Earth)"
        }
        Format::Vda5050Order => {
            "A VDA 5050 2.1 `order`: nodes and edges with even and odd `sequenceId`, `nodePosition` with `mapId`, `theta` and `allowedDeviationXY` half the vicinity diameter"
        }
        Format::Vda5050OrderUpdates => {
            "VDA 5050 2.1 order updates, one per line: the same `orderId`, `orderUpdateId` + 1, the stitching node first, `window` released nodes and a `horizon` of unreleased ones"
        }
        Format::QgcPlan => {
            "A QGroundControl `.plan` for a rover: mission version 2, `NAV_WAYPOINT` items in frame 3, the vicinity's outer edge as an inclusion geofence (plans on the Earth)"
        }
        Format::Mcap => {
            "An MCAP recording for Foxglove: the boundary and the waypoints as `foxglove.GeoJSON` on `/boundary` and `/waypoints` (placed on the Earth), the contour and the path as a `foxglove.SceneUpdate` on `/scene`, and for a simulation the robot as `foxglove.PoseInFrame` on `/robot/pose` and `foxglove.LocationFix` on `/robot/fix`, in simulation time"
        }
        _ => "",
    }
}

/// `format`'s entry in a response's `content`: a schema, and the example
/// `body` as JSON, as YAML text, or none (MCAP is binary). A stream's
/// example is its first line, one message.
fn content(format: Format, body: Option<&[u8]>) -> Content {
    let text = body.map(|b| {
        let text = String::from_utf8_lossy(b);
        match format {
            Format::Vda5050OrderUpdates => text.lines().next().unwrap_or_default().to_owned(),
            _ => text.into_owned(),
        }
    });
    let parsed = text
        .as_deref()
        .and_then(|t| serde_json::from_str::<Value>(t).ok());
    let kind = if parsed.is_some() {
        Type::Object
    } else {
        Type::String
    };
    let mut schema = ObjectBuilder::new()
        .schema_type(kind)
        .description(Some(description(format)));
    if format == Format::Mcap {
        schema = schema.content_media_type(format.media_type());
    }
    let example = parsed.or_else(|| text.map(Value::String));
    ContentBuilder::new()
        .schema(Some(Schema::Object(schema.build())))
        .example(example)
        .build()
}

/// Media types the handlers' annotations already state.
fn annotated(format: Format) -> bool {
    matches!(
        format,
        Format::Json | Format::GeoJson | Format::Csv | Format::Svg | Format::Ndjson
    )
}

/// The example plan as order updates of two released nodes and one more
/// unreleased, as its NDJSON stream sends them.
fn order_update_lines(spec: &PlanSpec, out: &PlanOutput) -> Result<Vec<u8>, String> {
    let mut updates = OrderUpdates::try_new(
        spec.export.clone(),
        spec.export.window,
        spec.export.horizon,
        spec.plan.vicinity().diameter(),
    )
    .map_err(|e| e.to_string())?;
    let messages = out
        .waypoints
        .iter()
        .filter_map(|&waypoint| updates.push(waypoint))
        .collect::<Vec<_>>();
    let mut lines = Vec::new();
    for message in messages.into_iter().chain(updates.finish()) {
        lines.extend(message);
        lines.push(b'\n');
    }
    Ok(lines)
}

/// Sets `entry` as `media` in the 200 response of `POST path`.
///
/// # Errors
/// When the document has no such response.
fn insert(doc: &mut OpenApi, path: &str, media: &str, entry: Content) -> Result<(), String> {
    let response = doc
        .paths
        .paths
        .get_mut(path)
        .and_then(|item| item.post.as_mut())
        .and_then(|post| post.responses.responses.get_mut("200"));
    match response {
        Some(RefOr::T(response)) => {
            response.content.insert(media.to_owned(), entry);
            Ok(())
        }
        _ => Err(format!("no 200 response of POST {path}")),
    }
}

/// `doc` with the exports of plans, simulations and the plan stream; `doc`
/// as it was, the reason logged, if they cannot be added.
pub(crate) fn with_exports(doc: OpenApi) -> OpenApi {
    let mut documented = doc.clone();
    match add_exports(&mut documented) {
        Ok(()) => documented,
        Err(e) => {
            tracing::error!(error = %e, "the OpenAPI document's export examples");
            doc
        }
    }
}

fn add_exports(doc: &mut OpenApi) -> Result<(), String> {
    let request = serde_json::from_value::<PlanRequest>(example_request())
        .map_err(|e| format!("the example request: {e}"))?;
    let spec = PlanSpec::parse(&request, &Limits::default(), Finiteness::Finite)
        .map_err(|e| format!("the example plan: {e}"))?;
    let out = spec
        .compute()
        .map_err(|e| format!("the example plan: {e}"))?;
    for &format in PLAN_FORMATS.iter().filter(|&&f| !annotated(f)) {
        let body = match format {
            Format::Mcap => None,
            _ => Some(
                render::plan::render(format, &spec, &out)
                    .map_err(|e| e.to_string())?
                    .body,
            ),
        };
        insert(
            doc,
            "/v1/plans",
            format.media_type(),
            content(format, body.as_deref()),
        )?;
        // A fleet's robot exports its plan as a single plan does.
        if FLEET_FORMATS.contains(&format) {
            insert(
                doc,
                "/v1/fleet/plans",
                format.media_type(),
                content(format, body.as_deref()),
            )?;
        }
    }
    for &format in SIMULATION_FORMATS.iter().filter(|&&f| !annotated(f)) {
        insert(
            doc,
            "/v1/simulations",
            format.media_type(),
            content(format, None),
        )?;
    }
    let stream = Format::Vda5050OrderUpdates;
    let lines = order_update_lines(&spec, &out)?;
    insert(
        doc,
        "/v1/plans/stream",
        stream.media_type(),
        content(stream, Some(&lines)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{PLAN_STREAM_FORMATS, Syntax};

    fn document() -> Value {
        // Adding the exports must not fail (adding them again sets the
        // same entries).
        let mut documented = crate::http::openapi_document();
        add_exports(&mut documented).unwrap();
        serde_json::to_value(documented).unwrap()
    }

    fn content_of(doc: &Value, path: &str) -> serde_json::Map<String, Value> {
        doc.pointer(&format!(
            "/paths/{}/post/responses/200/content",
            path.replace('/', "~1")
        ))
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_else(|| panic!("no 200 content for {path}"))
    }

    #[test]
    fn every_offered_representation_is_documented() {
        let doc = document();
        for (path, offered) in [
            ("/v1/plans", PLAN_FORMATS),
            ("/v1/simulations", SIMULATION_FORMATS),
            ("/v1/plans/stream", PLAN_STREAM_FORMATS),
        ] {
            let content = content_of(&doc, path);
            for format in offered {
                assert!(
                    content.contains_key(format.media_type()),
                    "{path} offers {} but does not document it",
                    format.media_type()
                );
            }
        }
    }

    #[test]
    fn every_text_export_has_an_example_the_renderer_wrote() {
        let doc = document();
        let plans = content_of(&doc, "/v1/plans");
        for format in PLAN_FORMATS
            .iter()
            .filter(|&&f| !annotated(f) && f != Format::Mcap)
        {
            let entry = &plans[format.media_type()];
            let example = &entry["example"];
            assert!(!example.is_null(), "{}: no example", format.media_type());
            assert!(
                !entry["schema"]["description"].as_str().unwrap().is_empty(),
                "{}",
                format.media_type()
            );
        }
        let path = &plans[Format::Nav2(Nav2Message::Path, Syntax::Json).media_type()]["example"];
        assert_eq!(path["poses"].as_array().unwrap().len(), 4);
        assert_eq!(path["header"]["frame_id"], "map");
        let yaml = &plans[Format::Nav2(Nav2Message::Path, Syntax::Yaml).media_type()]["example"];
        assert!(yaml.as_str().unwrap().contains("poses:"));
        let order = &plans[Format::Vda5050Order.media_type()]["example"];
        assert_eq!(order["orderId"], "yard-night");
        assert_eq!(order["nodes"].as_array().unwrap().len(), 4);
        let qgc = &plans[Format::QgcPlan.media_type()]["example"];
        assert_eq!(qgc["fileType"], "Plan");
        let update = &content_of(&doc, "/v1/plans/stream")
            [Format::Vda5050OrderUpdates.media_type()]["example"];
        assert_eq!(update["orderUpdateId"], 0);
        assert_eq!(update["serialNumber"], "rover-7");
    }
}
