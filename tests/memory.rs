//! Memory per request at the limits: rendering the largest response of
//! every format, the robot stacks' exports included, costs at most about
//! twice its size (plots, whose size the pixels bound, a stated cap), and
//! `concurrency_limit` of the largest GeoJSON plans at once cost that many
//! single requests, no more.
//!
//! Each measurement runs in a process of its own (this test binary again,
//! running only [`probe`]), which reads its peak resident set size from
//! `/proc/self/status` (`VmHWM`) after resetting it through
//! `/proc/self/clear_refs`. The allocator is told to hand freed memory back
//! at once (glibc's `MALLOC_MMAP_THRESHOLD_` and `MALLOC_TRIM_THRESHOLD_`),
//! so that memory freed while computing is not reused, unseen, while
//! rendering: the peak is the render's own.

#![cfg(target_os = "linux")]

use std::io::Read as _;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use patrol::Config;
use patrol::domain::Limits;
use patrol::domain::analysis::{BifurcationDiagramSpec, LyapunovSpec};
use patrol::domain::plan::{Finiteness, PlanSpec};
use patrol::domain::simulation::{Output, SimulationSpec, SurveillanceSpec};
use patrol::render::{self, Format};
use serde_json::{Value, json};

/// Names the case a [`probe`] process measures.
const PROBE: &str = "PATROL_MEMORY_PROBE";

/// The line a probe prints its figures on.
const MARKER: &str = "patrol-memory-probe";

/// Longest a probe may run before it is killed and the test fails.
const PROBE_DEADLINE: Duration = Duration::from_secs(300);

/// Resident memory a render may add besides twice its body, in bytes:
/// the allocator's bookkeeping, small buffers, and the page granularity of
/// the resident set.
const SLACK: u64 = 4 << 20;

/// Most resident memory a plot at the limits may add while it is drawn, in
/// bytes. A plot's size is bounded by its pixels, not by its points, so its
/// bound is not a multiple of it: its points (16 bytes each) and their path
/// text are its intermediates. The largest, the idleness of 200,000
/// boundary points, measures about 17.5 MB.
const PLOT_BOUND: u64 = 32 << 20;

/// What one probe measured, in bytes.
#[derive(Debug, Clone, Copy)]
struct Measured {
    /// The response bodies' total size.
    body: u64,
    /// The peak resident memory rendering added, over what the computed
    /// results already held.
    render: u64,
    /// The peak resident memory the whole request added: parsing,
    /// computing and rendering.
    request: u64,
}

/// Runs [`probe`] for `case` in a process of its own.
fn measure(case: &str) -> Measured {
    let mut child = Command::new(std::env::current_exe().expect("the test binary's path"))
        .args([
            "--exact",
            "probe",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(PROBE, case)
        // Fixed thresholds: freed blocks go back to the system at once, and
        // glibc does not raise the thresholds as large blocks are freed.
        .env("MALLOC_MMAP_THRESHOLD_", "65536")
        .env("MALLOC_TRIM_THRESHOLD_", "65536")
        .env("MALLOC_TOP_PAD_", "0")
        .env("MALLOC_ARENA_MAX", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("starting the probe");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("waiting for the probe") {
            break status;
        }
        if start.elapsed() > PROBE_DEADLINE {
            let _ = child.kill();
            panic!("the {case} probe ran past {PROBE_DEADLINE:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stdout = String::new();
    child
        .stdout
        .take()
        .expect("the probe's stdout")
        .read_to_string(&mut stdout)
        .expect("reading the probe's output");
    assert!(status.success(), "the {case} probe failed: {stdout}");
    let line = stdout
        .lines()
        .find_map(|l| Some(l.split_once(MARKER)?.1))
        .unwrap_or_else(|| panic!("the {case} probe printed no figures: {stdout}"));
    let field = |name: &str| -> u64 {
        line.split_whitespace()
            .find_map(|f| f.strip_prefix(name)?.strip_prefix('='))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {name} in {line:?}"))
    };
    let measured = Measured {
        body: field("body"),
        render: field("render"),
        request: field("request"),
    };
    eprintln!("{case}: {measured:?}");
    measured
}

/// `VmRSS` and `VmHWM` of this process, in bytes.
fn resident() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let kib = |name: &str| -> u64 {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .unwrap_or_else(|| panic!("no {name} in /proc/self/status"))
            * 1024
    };
    (kib("VmRSS:"), kib("VmHWM:"))
}

/// Sets `VmHWM` back to the current resident set size.
fn reset_peak() {
    std::fs::write("/proc/self/clear_refs", "5").expect("resetting the peak through clear_refs");
}

/// Measures `prepare` (parsing and computing), then `render` (the bodies,
/// held until the peak is read), and prints the figures for [`measure`].
fn run<T>(prepare: impl FnOnce() -> T, render: impl FnOnce(&T) -> Vec<Vec<u8>>) {
    let (before, _) = resident();
    reset_peak();
    let computed = prepare();
    let (holding, computing_peak) = resident();
    reset_peak();
    let bodies = render(&computed);
    let (_, rendering_peak) = resident();
    let body: usize = bodies.iter().map(Vec::len).sum();
    println!(
        "{MARKER} body={body} render={} request={}",
        rendering_peak.saturating_sub(holding),
        computing_peak.max(rendering_peak).saturating_sub(before)
    );
    drop(bodies);
    drop(computed);
}

/// The largest plan the default limits allow: `max_count` waypoints, and
/// `samples` contour samples per lap.
fn largest_plan(samples: u64) -> Value {
    json!({
        "contour": {"type": "circle", "center": [0, 0], "radius": 5},
        "samples": samples,
        "vicinity": {"diameter": 1.6},
        "count": Limits::default().max_count,
        // On the Earth, for the GeoJSON and the geographic exports.
        "origin": [21.2265, 45.747],
    })
}

fn compute_plan(request: &Value) -> (PlanSpec, patrol::domain::plan::PlanOutput) {
    let request = serde_json::from_value(request.clone()).expect("a plan request");
    let spec =
        PlanSpec::parse(&request, &Limits::default(), Finiteness::Finite).expect("a valid plan");
    let out = spec.compute().expect("the plan");
    (spec, out)
}

fn plan_case(request: &Value, format: Format) {
    run(
        || compute_plan(request),
        |(spec, out)| {
            vec![
                render::plan::render(format, spec, out)
                    .expect("rendering")
                    .body,
            ]
        },
    );
}

/// `concurrency_limit` of the largest plans at once: all computed and
/// held, then all rendered together, each body held until every one is
/// done, the worst way their peaks can meet.
fn plans_at_once_case(format: Format) {
    let request = largest_plan(40);
    run(
        || {
            (0..Config::default().concurrency_limit)
                .map(|_| compute_plan(&request))
                .collect::<Vec<_>>()
        },
        |plans| {
            std::thread::scope(|scope| {
                let renders: Vec<_> = plans
                    .iter()
                    .map(|(spec, out)| {
                        scope.spawn(move || {
                            render::plan::render(format, spec, out)
                                .expect("rendering")
                                .body
                        })
                    })
                    .collect();
                renders
                    .into_iter()
                    .map(|r| r.join().expect("a render"))
                    .collect()
            })
        },
    );
}

/// The largest simulation response the default limits allow:
/// `max_samples_out` states with wheel speeds, `max_count` waypoints
/// reached, `max_samples` contour samples.
fn largest_simulation() -> Value {
    let limits = Limits::default();
    json!({
        "contour": {"type": "circle", "radius": 5},
        "samples": limits.max_samples,
        // Waypoints closer together than the switch radius: one reached
        // every step, one state sampled every step.
        "vicinity": {"diameter": 0.001},
        "robot": {"output_interval": 0.01, "wheel_radius": 0.05, "track_width": 0.3},
        "end": {"waypoints": limits.max_count.min(limits.max_samples_out)},
        "origin": [21.2265, 45.747],
    })
}

fn simulation_case(format: Format) {
    run(
        || {
            let request = serde_json::from_value(largest_simulation()).expect("a request");
            let spec = SimulationSpec::parse(&request, &Limits::default(), Output::Response)
                .expect("a valid simulation");
            let out = spec.compute().expect("the simulation");
            assert_eq!(out.samples.len() as u64, Limits::default().max_samples_out);
            assert_eq!(out.waypoints.len() as u64, Limits::default().max_count);
            (spec, out)
        },
        |(spec, out)| {
            vec![
                render::simulation::simulation(format, spec, out)
                    .expect("rendering")
                    .body,
            ]
        },
    );
}

/// A bifurcation diagram of `max_count` points, of the composite system.
fn bifurcation_case(format: Format) {
    run(
        || {
            let columns = 1000;
            let request = serde_json::from_value(json!({
                "a_min": 0, "a_max": 1.4, "columns": columns,
                "points": Limits::default().max_count / columns,
                "contour": {"type": "circle", "radius": 5}, "samples": 40,
            }))
            .expect("a request");
            let spec = BifurcationDiagramSpec::parse(&request, &Limits::default())
                .expect("a valid diagram");
            let columns = spec.compute().expect("the diagram");
            (spec, columns)
        },
        |(spec, columns)| {
            let composite = spec.composite.is_some();
            vec![
                render::analysis::bifurcation(format, spec.spec.b, composite, columns)
                    .expect("rendering")
                    .body,
            ]
        },
    );
}

/// Lyapunov exponents over `max_iterations`, with the most checkpoints.
fn lyapunov_case(format: Format) {
    run(
        || {
            let transient = 1000;
            let request = serde_json::from_value(json!({
                "contour": {"type": "circle", "radius": 5}, "samples": 40,
                "transient": transient,
                "iterations": Limits::default().max_iterations - transient,
                "checkpoints": 1000,
            }))
            .expect("a request");
            LyapunovSpec::parse(&request, &Limits::default())
                .expect("a valid analysis")
                .compute()
                .expect("the exponents")
        },
        |out| {
            vec![
                render::analysis::lyapunov(format, out)
                    .expect("rendering")
                    .body,
            ]
        },
    );
}

/// Surveillance of nearly the most boundary points (200,000).
fn surveillance_case(format: Format) {
    run(
        || {
            let request = serde_json::from_value(json!({
                "contour": {"type": "circle", "radius": 5}, "samples": 40,
                "vicinity": {"diameter": 1.6}, "end": {"laps": 2},
                "surveillance": {"sensor_range": 0.3, "spacing": 0.000158},
            }))
            .expect("a request");
            SurveillanceSpec::parse(&request, &Limits::default())
                .expect("a valid analysis")
                .compute()
                .expect("the analysis")
        },
        |out| {
            vec![
                render::simulation::surveillance(format, out)
                    .expect("rendering")
                    .body,
            ]
        },
    );
}

/// Measures the case named in [`PROBE`], `WHAT-FORMAT`; run by [`measure`]
/// only.
#[test]
#[ignore = "a probe: the memory tests run it in a process of its own"]
fn probe() {
    let case = std::env::var(PROBE).expect("a probe case");
    let (what, format) = case.split_once('-').expect("a case is WHAT-FORMAT");
    let format = Format::from_name(format).unwrap_or_else(|| panic!("no format {format}"));
    match what {
        "plan" => plan_case(&largest_plan(40), format),
        "plan_max_samples" => plan_case(&largest_plan(Limits::default().max_samples), format),
        "plans_at_once" => plans_at_once_case(format),
        "simulation" => simulation_case(format),
        "bifurcation" => bifurcation_case(format),
        "lyapunov" => lyapunov_case(format),
        "surveillance" => surveillance_case(format),
        other => panic!("no probe case {other}"),
    }
}

#[test]
fn the_geojson_of_the_largest_plan_costs_at_most_twice_its_size() {
    // `max_count` waypoints with 40 contour samples, then with
    // `max_samples`.
    for (case, at_least) in [
        ("plan-geojson", 20_000_000),
        ("plan_max_samples-geojson", 27_000_000),
    ] {
        let m = measure(case);
        assert!(m.body >= at_least, "{case}: {m:?}");
        assert!(m.render <= 2 * m.body + SLACK, "{case}: {m:?}");
        // Parsing and computing add the plan itself, a fraction of it.
        assert!(m.request <= 2 * m.body + SLACK, "{case}: {m:?}");
    }
}

#[test]
fn every_body_at_the_limits_costs_at_most_twice_its_size() {
    for (case, at_least) in [
        ("plan-json", 10_000_000),
        ("plan-csv", 4_000_000),
        ("plan_max_samples-json", 14_000_000),
        ("plan-nav2-path", 20_000_000),
        ("plan-nav2-path-yaml", 20_000_000),
        ("plan-nav2-waypoints", 20_000_000),
        ("plan-nav2-gps-yaml", 16_000_000),
        ("plan-vda5050", 30_000_000),
        ("plan-qgc", 13_000_000),
        ("plan-mcap", 27_000_000),
        ("simulation-json", 32_000_000),
        ("simulation-geojson", 28_000_000),
        ("simulation-csv", 15_000_000),
        ("simulation-mcap", 85_000_000),
        ("bifurcation-json", 1_900_000),
        ("bifurcation-csv", 3_800_000),
        ("lyapunov-json", 50_000),
        ("lyapunov-csv", 30_000),
    ] {
        let m = measure(case);
        assert!(m.body >= at_least, "{case}: {m:?}");
        assert!(m.render <= 2 * m.body + SLACK, "{case}: {m:?}");
    }
}

#[test]
fn plots_at_the_limits_stay_within_their_bound() {
    for case in [
        "plan-svg",
        "plan_max_samples-svg",
        "simulation-svg",
        "bifurcation-svg",
        "surveillance-svg",
    ] {
        let m = measure(case);
        assert!(m.body > 100_000, "{case}: {m:?}");
        assert!(m.render <= PLOT_BOUND, "{case}: {m:?}");
    }
}

#[test]
fn the_concurrency_limit_of_the_largest_geojson_plans_costs_that_many_requests() {
    let n = Config::default().concurrency_limit as u64;
    let one = measure("plan-geojson");
    let all = measure("plans_at_once-geojson");
    assert_eq!(all.body, n * one.body);
    assert!(
        all.render <= n * 2 * one.body + SLACK,
        "{all:?} against {one:?}"
    );
    // What the README states: the requests' peaks add up, nothing more.
    assert!(
        all.request <= n * one.request + SLACK,
        "{all:?} against {one:?}"
    );
}
