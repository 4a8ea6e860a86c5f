//! No input makes the service fail with a 500 or panic, and every plan it
//! accepts keeps to its vicinity. Runs the handlers' code path (parse,
//! validate, compute, render) without a socket, so it can try many inputs.

use patrol::domain::Limits;
use patrol::render::{Format, Nav2Message, Syntax};
use patrol::{ServiceError, cli};
use patrol_core::Progress;
use proptest::prelude::*;
use serde_json::{Value, json};

/// Small limits keep each case cheap; the code paths are the same.
fn limits() -> Limits {
    Limits {
        max_count: 5_000,
        max_samples: 5_000,
        max_points: 200,
        max_iterations: 200_000,
        max_samples_out: 5_000,
        max_steps: 200_000,
        max_attack_cost: 10_000_000,
        secrets: Default::default(),
        seeds: Default::default(),
    }
}

fn status(e: &ServiceError) -> u16 {
    e.problem().status
}

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1e308),
            Just(-1e308),
            Just(5e-324),
            Just(0.1),
            Just(1.4),
            Just(1e7),
            Just(1e-9),
            any::<f64>().prop_filter("finite", |f| f.is_finite()),
        ]
        .prop_map(Value::from),
        "[a-z_]{0,12}".prop_map(Value::String),
        Just(json!("circle")),
        Just(json!("polygon")),
        Just(json!("spline")),
        Just(json!([0, 0])),
        Just(json!([[0, 0], [1, 0], [1, 1]])),
    ]
}

fn arbitrary_json() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(4, 32, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(
                prop_oneof![
                    "[a-z_]{1,10}".boxed(),
                    Just("contour".to_owned()).boxed(),
                    Just("type".to_owned()).boxed(),
                    Just("samples".to_owned()).boxed(),
                    Just("count".to_owned()).boxed(),
                    Just("chaos".to_owned()).boxed(),
                    Just("seed".to_owned()).boxed(),
                ],
                inner,
                0..6
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

fn valid_plan() -> Value {
    json!({
        "contour": {"type": "polygon", "vertices": [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]]},
        "samples": 60,
        "vicinity": {"diameter": 1.6, "adaptation": "fit", "orientation": "tangent"},
        "chaos": {"a": 1.4, "b": 0.3, "seed": {"x": 0.1, "y": 0.1}},
        "count": 300,
        "resume": {"index": 5, "state": {"x": 0.2, "y": 0.05}},
        "origin": [21.2265, 45.747]
    })
}

fn valid_bifurcation() -> Value {
    json!({"a_min": 1.0, "a_max": 1.4, "b": 0.3, "columns": 20, "transient": 100, "points": 20,
           "seed": {"x": 0.1, "y": 0.1}, "contour": {"type": "circle", "radius": 5}, "samples": 40})
}

fn valid_lyapunov() -> Value {
    json!({"chaos": {"seed": {"key": "k"}}, "contour": {"type": "spline", "points": [[1, 1], [2, 1], [5, 2], [3, 5]]},
           "spacing": 0.5, "vicinity": {"diameter": 0.6}, "iterations": 5000, "checkpoints": 5})
}

fn valid_simulation() -> Value {
    json!({"contour": {"type": "circle", "radius": 2}, "samples": 12, "vicinity": {"diameter": 0.5},
           "chaos": {"seed": {"key": "k"}},
           "robot": {"k1": 1.5, "k2": 4, "dt": 0.02, "output_interval": 0.5, "v_max": 2, "wheel_radius": 0.05, "track_width": 0.3,
                     "initial_pose": {"x": 2, "y": 0, "theta": 1.5}},
           "end": {"waypoints": 15}, "surveillance": {"sensor_range": 0.5},
           "origin": [21.2265, 45.747]})
}

fn valid_sweep() -> Value {
    json!({"contour": {"type": "circle", "radius": 2}, "samples": 12, "vicinity": {"adaptation": "paper"},
           "robot": {"k2": 2.5}, "diameter_min": 0.2, "diameter_max": 0.8, "steps": 2, "laps": 1,
           "mean_speed": 0.5, "target_lap_time": 25, "tolerance": 0.05})
}

/// Every leaf's JSON pointer.
fn leaves(value: &Value, at: String, out: &mut Vec<String>) {
    match value {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, v)| leaves(v, format!("{at}/{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| leaves(v, format!("{at}/{i}"), out)),
        _ => out.push(at),
    }
}

fn mutate(mut value: Value, pick: usize, replacement: Value) -> Value {
    let mut all = Vec::new();
    leaves(&value, String::new(), &mut all);
    let pointer = &all[pick % all.len()];
    if let Some(slot) = value.pointer_mut(pointer) {
        *slot = replacement;
    }
    value
}

type Outcome = Result<patrol::render::Rendered, ServiceError>;

/// Progress reports checked as they come: within a stage, one total, and
/// `done` never above it or falling.
#[derive(Default)]
struct CheckedProgress {
    last: Option<(u64, u64)>,
}

impl Progress for CheckedProgress {
    fn stage(&mut self, _name: &str) {
        self.last = None;
    }

    fn report(&mut self, done: u64, total: u64) {
        assert!(done <= total, "reported {done} of {total}");
        if let Some((d, t)) = self.last {
            assert_eq!(t, total, "the total changed within a stage");
            assert!(done >= d, "went back from {d} to {done} of {total}");
        }
        self.last = Some((done, total));
    }
}

/// An offline command that reports progress, with its reports checked: as
/// they come, and at the end of a run that succeeds, complete.
fn reporting(
    run: fn(&[u8], &Limits, Format, &mut dyn Progress) -> Outcome,
) -> impl Fn(&[u8], &Limits, Format) -> Outcome {
    move |body, limits, format| {
        let mut progress = CheckedProgress::default();
        let outcome = run(body, limits, format, &mut progress);
        if outcome.is_ok() {
            let (done, total) = progress.last.expect("a run that succeeds reports");
            assert_eq!(done, total, "a run that succeeded ended short of its total");
        }
        outcome
    }
}

fn never_fails_badly(
    run: impl Fn(&[u8], &Limits, Format) -> Outcome,
    body: &[u8],
    format: Format,
) -> Result<(), TestCaseError> {
    match run(body, &limits(), format) {
        Ok(rendered) => {
            prop_assert!(!rendered.body.is_empty());
            if format == Format::Json {
                let v: Value = serde_json::from_slice(&rendered.body).unwrap();
                prop_assert!(v.is_object());
            }
        }
        Err(e) => {
            let s = status(&e);
            // Only a representation on the Earth may be refused as such:
            // a plan in local metres without an origin has no GeoJSON.
            let unplaced = matches!(e, ServiceError::NeedsOrigin { .. }) && format != Format::Json;
            prop_assert!(
                s == 400 || s == 422 || unplaced,
                "status {} for {}: {e}",
                s,
                String::from_utf8_lossy(body)
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_json_gets_a_4xx_or_a_result(value in arbitrary_json()) {
        let body = value.to_string();
        never_fails_badly(cli::plan, body.as_bytes(), Format::Json)?;
        never_fails_badly(reporting(cli::lyapunov), body.as_bytes(), Format::Json)?;
        never_fails_badly(reporting(cli::bifurcation), body.as_bytes(), Format::Json)?;
        never_fails_badly(reporting(cli::simulate), body.as_bytes(), Format::Json)?;
        never_fails_badly(reporting(cli::vicinity), body.as_bytes(), Format::Json)?;
        never_fails_badly(reporting(cli::surveillance), body.as_bytes(), Format::Json)?;
    }

    #[test]
    fn arbitrary_bytes_get_a_4xx(bytes in prop::collection::vec(any::<u8>(), 0..64)) {
        never_fails_badly(cli::plan, &bytes, Format::Json)?;
    }

    #[test]
    fn mutated_requests_get_a_4xx_or_a_result(pick in any::<usize>(), replacement in leaf(), format in 0..8usize) {
        let format = [
            Format::Json,
            Format::GeoJson,
            Format::Csv,
            Format::Svg,
            Format::Nav2(Nav2Message::Path, Syntax::Yaml),
            Format::Vda5050Order,
            Format::QgcPlan,
            Format::Mcap,
        ][format];
        let body = mutate(valid_plan(), pick, replacement.clone()).to_string();
        never_fails_badly(cli::plan, body.as_bytes(), format)?;
        let simulation_format = match format {
            Format::Json | Format::GeoJson | Format::Csv | Format::Svg | Format::Mcap => format,
            _ => Format::Json,
        };
        let analysis_format = match format {
            Format::Csv | Format::Svg => format,
            _ => Format::Json,
        };
        let body = mutate(valid_bifurcation(), pick, replacement.clone()).to_string();
        never_fails_badly(reporting(cli::bifurcation), body.as_bytes(), analysis_format)?;
        let body = mutate(valid_lyapunov(), pick, replacement.clone()).to_string();
        never_fails_badly(reporting(cli::lyapunov), body.as_bytes(), analysis_format)?;
        let body = mutate(valid_simulation(), pick, replacement.clone()).to_string();
        never_fails_badly(reporting(cli::simulate), body.as_bytes(), simulation_format)?;
        let body = mutate(valid_sweep(), pick, replacement).to_string();
        never_fails_badly(reporting(cli::vicinity), body.as_bytes(), analysis_format)?;
    }

    #[test]
    fn accepted_fit_plans_keep_within_half_the_diameter(
        vertices in prop::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 2..12),
        diameter in 1e-3f64..50.0,
        key in "[a-z0-9]{1,16}",
        samples in 2u64..400,
        tangent in any::<bool>(),
    ) {
        let body = json!({
            "contour": {"type": "polygon", "vertices": vertices.iter().map(|&(x, y)| [x, y]).collect::<Vec<_>>()},
            "samples": samples,
            "vicinity": {"diameter": diameter, "orientation": if tangent { "tangent" } else { "fixed" }},
            "chaos": {"seed": {"key": key}},
            "count": 1000
        });
        match cli::plan(body.to_string().as_bytes(), &limits(), Format::Json) {
            Ok(rendered) => {
                let v: Value = serde_json::from_slice(&rendered.body).unwrap();
                let points = v["contour"]["points"].as_array().unwrap();
                let p = points.len();
                prop_assert_eq!(p as u64, samples);
                for w in v["waypoints"].as_array().unwrap() {
                    let n = w["index"].as_u64().unwrap() as usize;
                    let c = &points[n % p];
                    let dx = w["x"].as_f64().unwrap() - c[0].as_f64().unwrap();
                    let dy = w["y"].as_f64().unwrap() - c[1].as_f64().unwrap();
                    prop_assert!(dx.hypot(dy) <= diameter / 2.0 * (1.0 + 1e-12), "waypoint {} off by {}", n, dx.hypot(dy));
                }
                prop_assert!(v["containment"]["max_offset_from_sample"].as_f64().unwrap() <= diameter / 2.0 * (1.0 + 1e-12));
            }
            // Only a polygon whose vertices all coincide may be refused.
            Err(e) => {
                let p = e.problem();
                prop_assert_eq!(p.status, 422);
                prop_assert_eq!(&p.errors[0].pointer, "/contour/vertices");
            }
        }
    }
}
