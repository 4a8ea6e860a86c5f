//! The console (`/`, `/console/`): its files over HTTP, and the page itself
//! in a real headless Chromium (Debian's chromium and chromium-driver,
//! driven by WebDriver): drawing a boundary, the live plan, a simulation
//! played back, a problem shown at its field, exports, a phone's screen,
//! the keyboard and API keys. Screenshots of every step go to
//! `target/console/screenshots/`.
//!
//! The browser tests run where chromium and chromedriver are installed;
//! elsewhere they say so and pass, unless `CONSOLE_BROWSER_TESTS=required`
//! (set by `.ci/run`, which installs both).

mod common;
#[path = "console/webdriver.rs"]
mod webdriver;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::TestApp;
use serde_json::{Value, json};
use webdriver::{Browser, Session};

const SECRET: &str = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

fn target() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
        .join("console")
}

fn screenshot(test: &str, step: &str) -> PathBuf {
    target()
        .join("screenshots")
        .join(format!("{test}-{step}.png"))
}

/// Where the browser of `test` saves downloads.
fn downloads_dir(test: &str) -> PathBuf {
    target().join("downloads").join(test)
}

/// A fresh, empty downloads directory for `test`.
fn downloads(test: &str) -> PathBuf {
    let dir = downloads_dir(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Waits (bounded) for `name` to be complete in `dir`, and reads it.
async fn downloaded(dir: &Path, name: &str) -> Vec<u8> {
    let path = dir.join(name);
    for _ in 0..600 {
        let partial = std::fs::read_dir(dir).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".crdownload")
        });
        if path.is_file() && !partial {
            return std::fs::read(&path).unwrap();
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    let seen: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    panic!("{name} was not downloaded into {}: {seen:?}", dir.display());
}

#[tokio::test]
async fn the_page_answers_without_an_api_key_and_holds_no_secret() {
    let app = TestApp::spawn_with(|c| {
        c.api_keys = "console-key-1".parse().unwrap();
        c.chaos_secrets = format!("night:{SECRET}").parse().unwrap();
    })
    .await;
    for (path, content_type) in [
        ("/", "text/html; charset=utf-8"),
        ("/console", "text/html; charset=utf-8"),
        ("/console/", "text/html; charset=utf-8"),
        ("/console/index.html", "text/html; charset=utf-8"),
        ("/console/app.js", "text/javascript; charset=utf-8"),
        ("/console/console.css", "text/css; charset=utf-8"),
        ("/console/favicon.svg", "image/svg+xml"),
    ] {
        let response = app.get(path).await;
        assert_eq!(response.status(), 200, "{path}");
        let headers = response.headers().clone();
        assert_eq!(headers["content-type"], content_type, "{path}");
        let csp = headers["content-security-policy"].to_str().unwrap();
        assert!(csp.contains("default-src 'none'"), "{path}: {csp}");
        assert!(csp.contains("connect-src 'self'"), "{path}: {csp}");
        assert_eq!(headers["x-content-type-options"], "nosniff");
        let body = response.text().await.unwrap();
        assert!(!body.contains("console-key-1"), "{path} holds the API key");
        assert!(!body.contains(SECRET), "{path} holds a chaos secret");
        // Nothing is fetched from another origin (an SVG's namespace is
        // a name, not a fetch).
        let body = body.replace("xmlns=\"http://www.w3.org/2000/svg\"", "");
        assert!(
            !body.contains("http://") && !body.contains("https://") && !body.contains("//cdn"),
            "{path} names another origin"
        );
    }
    // The page's calls still need the key.
    let plan = json!({"contour": {"type": "circle", "radius": 5}, "samples": 40, "count": 10});
    let unkeyed = app.post("/v1/plans", &plan).await;
    assert_eq!(unkeyed.status(), 401);
    let keyed = app
        .client
        .post(app.url("/v1/plans"))
        .bearer_auth("console-key-1")
        .json(&plan)
        .send()
        .await
        .unwrap();
    assert_eq!(keyed.status(), 200);
    // Only the page's own files are exempt.
    let missing = app.get("/console/missing.js").await;
    assert_eq!(missing.status(), 401);

    let off = TestApp::spawn_with(|c| c.console = false).await;
    for path in ["/", "/console/", "/console/app.js"] {
        let response = off.get(path).await;
        assert_eq!(response.status(), 404, "{path} with the console off");
    }
}

/// The size of the map's canvas, CSS pixels.
async fn map_size(session: &Session) -> (f64, f64) {
    let size = session
        .run(
            "const r = document.getElementById('map-overlay').getBoundingClientRect(); return [r.width, r.height];",
            json!([]),
        )
        .await;
    (size[0].as_f64().unwrap(), size[1].as_f64().unwrap())
}

/// The console's figures about itself (`window.patrolConsole.stats`).
async fn stats(session: &Session) -> Value {
    session
        .run("return window.patrolConsole.stats;", json!([]))
        .await
}

/// The error entries of the console, but for the failed loads of requests
/// the test made invalid on purpose (`allowed` statuses).
fn errors(entries: &[(String, String)], allowed: &[u16]) -> Vec<String> {
    entries
        .iter()
        .filter(|(level, _)| level == "SEVERE")
        .filter(|(_, message)| {
            !allowed
                .iter()
                .any(|s| message.contains(&format!("the server responded with a status of {s}")))
        })
        .map(|(level, message)| format!("{level}: {message}"))
        .collect()
}

/// The text of the element with id `id`.
async fn text(session: &Session, id: &str) -> String {
    let text = session
        .run(
            "return document.getElementById(arguments[0]).textContent;",
            json!([id]),
        )
        .await;
    text.as_str().expect("a text").to_owned()
}

/// Presses "Copy as curl" and returns the command shown.
async fn copied_curl(session: &Session) -> String {
    session.click(&session.find("#copy-curl").await).await;
    session
        .wait_for(
            "the curl command",
            "return document.getElementById('curl').textContent.includes('curl ');",
        )
        .await;
    text(session, "curl").await
}

/// The request body of a curl command (its `-d '…'`).
fn curl_data(command: &str) -> &str {
    command
        .split_once("-d '")
        .and_then(|(_, rest)| rest.strip_suffix('\''))
        .unwrap_or_else(|| panic!("no body in {command}"))
}

/// The paths of the page's calls to the service, each checked to be a
/// documented route (or one of the page's own files).
async fn documented_calls(session: &Session, app: &TestApp) -> BTreeSet<String> {
    let spec = app.openapi().await;
    let documented: BTreeSet<&str> = spec["paths"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let requested = session
        .run(
            "return performance.getEntriesByType('resource').map((e) => e.name);",
            json!([]),
        )
        .await;
    let mut calls = BTreeSet::new();
    for url in requested.as_array().unwrap() {
        let url = url.as_str().unwrap();
        let path = url
            .strip_prefix(&format!("http://{}", app.addr))
            .unwrap_or_else(|| panic!("a request to another origin: {url}"));
        if path.starts_with("/console/") {
            continue;
        }
        assert!(
            documented.contains(path),
            "{path} is not a documented route"
        );
        calls.insert(path.to_owned());
    }
    calls
}

/// A headless browser of `width` × `height` for `test` (downloads into
/// [`downloads`]), or `None` where this machine has none.
async fn browser(test: &str, width: u32, height: u32) -> Option<Session> {
    let browser = Browser::for_test(test)?;
    Some(Session::start(&browser, width, height, &downloads(test)).await)
}

/// Opens the console of `app` and waits for its example plan.
async fn open_example(session: &Session, app: &TestApp) {
    session.goto(&app.url("/")).await;
    session
        .wait_for(
            "the example plan",
            "return window.patrolConsole?.stats.planWaypoints === 400;",
        )
        .await;
}

/// Asserts the console logged no error but the failed loads of `allowed`
/// statuses.
async fn assert_quiet_console(session: &Session, allowed: &[u16], when: &str) {
    let entries = session.console().await;
    assert_eq!(
        errors(&entries, allowed),
        Vec::<String>::new(),
        "console {when}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_boundary_drawn_planned_simulated_and_exported_in_chromium() {
    const TEST: &str = "walkthrough";
    let Some(session) = browser(TEST, 1280, 800).await else {
        return;
    };
    let dir = downloads_dir(TEST);
    let app = TestApp::spawn().await;

    // 1. The page loads, plans its example and logs nothing wrong.
    open_example(&session, &app).await;
    assert_quiet_console(&session, &[], "on load").await;
    session.screenshot(&screenshot(TEST, "1-loaded")).await;

    // 2. Five clicks on an empty map draw a polygon, planned with the
    // requested number of waypoints: the service's, bit for bit.
    session.click(&session.find("#clear").await).await;
    session
        .wait_for(
            "the cleared map",
            "return document.getElementById('plan-summary').textContent.startsWith('Click on the map');",
        )
        .await;
    session
        .type_into(&session.find("#count").await, "250")
        .await;
    let canvas = session.find("#map-overlay").await;
    let size = map_size(&session).await;
    for (fx, fy) in [
        (0.3, 0.75),
        (0.35, 0.25),
        (0.7, 0.2),
        (0.6, 0.5),
        (0.75, 0.8),
    ] {
        session
            .click_at(&canvas, fx * size.0, fy * size.1, size)
            .await;
    }
    session
        .wait_for(
            "a plan of the five vertices",
            "const s = window.patrolConsole.stats; \
             return s.planBody?.contour?.vertices?.length === 5 && s.planBody.count === 250 \
                 && s.planWaypoints === 250 && !document.querySelector('.status.busy');",
        )
        .await;
    let drawn = stats(&session).await;
    let body = drawn["planBody"].clone();
    assert_eq!(body["contour"]["type"], "polygon");
    let xs = session
        .run(
            "return Array.from(window.patrolConsole.map.plan.xs);",
            json!([]),
        )
        .await;
    let served: Value = app.post("/v1/plans", &body).await.json().await.unwrap();
    let served_xs: Vec<u64> = served["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["x"].as_f64().unwrap().to_bits())
        .collect();
    let drawn_xs: Vec<u64> = xs
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().to_bits())
        .collect();
    assert_eq!(drawn_xs.len(), 250);
    assert_eq!(drawn_xs, served_xs, "the waypoints drawn are the service's");
    let vertices = session
        .run(
            "return document.getElementById('vertices').value;",
            json!([]),
        )
        .await;
    assert_eq!(vertices.as_str().unwrap().lines().count(), 5);
    session.screenshot(&screenshot(TEST, "2-five-clicks")).await;

    // Dragging the first vertex moves it, and the plan follows.
    let handle = session
        .run(
            "const m = window.patrolConsole.map; const [x, y] = m.edit.vertices[0]; return m.toScreen(x, y);",
            json!([]),
        )
        .await;
    let from = (handle[0].as_f64().unwrap(), handle[1].as_f64().unwrap());
    let before = vertices
        .as_str()
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_owned();
    session
        .drag(&canvas, from, (from.0 - 40.0, from.1 + 30.0), size)
        .await;
    session
        .wait_for(
            "the plan of the moved vertex",
            &format!(
                "const s = window.patrolConsole.stats; const first = document.getElementById('vertices').value.split('\\n')[0]; \
                 return first !== {} && s.planBody?.contour?.vertices?.length === 5 \
                     && JSON.stringify(s.planBody.contour.vertices[0]) === JSON.stringify(window.patrolConsole.map.edit.vertices[0]) \
                     && !document.querySelector('.status.busy');",
                json!(before)
            ),
        )
        .await;
    let body = stats(&session).await["planBody"].clone();

    // 3. A new diameter redraws the plan within the new vicinity.
    let draws = session
        .run(
            "return Number(document.getElementById('map-base').dataset.draws);",
            json!([]),
        )
        .await;
    session
        .type_into(&session.find("#diameter").await, "0.6")
        .await;
    session
        .wait_for(
            "the plan redrawn for d = 0.6",
            "const s = window.patrolConsole.stats; \
             return s.planBody?.vicinity?.diameter === 0.6 && s.planWaypoints === 250 \
                 && Number(document.getElementById('plan-summary').dataset.maxDistance) <= 0.3;",
        )
        .await;
    let redraws = session
        .run(
            "return Number(document.getElementById('map-base').dataset.draws);",
            json!([]),
        )
        .await;
    assert!(
        redraws.as_f64() > draws.as_f64(),
        "{redraws} draws after {draws}"
    );
    session.screenshot(&screenshot(TEST, "3-diameter")).await;

    // 4. A simulation plays, and the robot marker moves.
    session.click(&session.find("#run-simulation").await).await;
    session
        .wait_for(
            "the simulation",
            "return !document.getElementById('play').disabled \
                 && document.querySelectorAll('#laps-table tbody tr').length > 0;",
        )
        .await;
    let before = json!(text(&session, "robot-pose").await);
    assert!(
        before.as_str().unwrap().starts_with("robot at ("),
        "{before}"
    );
    session.click(&session.find("#play").await).await;
    session
        .wait_for(
            "the robot to move",
            &format!(
                "return window.patrolConsole.playback.t > 2 \
                    && document.getElementById('robot-pose').textContent !== {before};"
            ),
        )
        .await;
    session.screenshot(&screenshot(TEST, "4-playing")).await;
    session.click(&session.find("#play").await).await;

    // 5. An invalid value: the service's own message, at that field.
    session
        .type_into(&session.find("#diameter").await, "-1")
        .await;
    session
        .wait_for(
            "the problem at the diameter",
            "const el = document.getElementById('diameter'); \
             const note = el.closest('.field').querySelector('.field-error'); \
             return el.getAttribute('aria-invalid') === 'true' && !note.hidden \
                 && !document.querySelector('.status.busy');",
        )
        .await;
    let shown = session
        .run(
            "return document.getElementById('diameter').closest('.field').querySelector('.field-error').textContent;",
            json!([]),
        )
        .await;
    let mut invalid = body.clone();
    invalid["vicinity"]["diameter"] = json!(-1);
    let (status, problem) = common::problem(app.post("/v1/plans", &invalid).await).await;
    assert_eq!(status, 422);
    let expected = problem["errors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["pointer"] == "/vicinity/diameter")
        .and_then(|e| e["detail"].as_str())
        .unwrap_or_else(|| panic!("no /vicinity/diameter error in {problem}"))
        .to_owned();
    assert_eq!(shown.as_str().unwrap(), expected);
    session.screenshot(&screenshot(TEST, "5-invalid")).await;

    // 6. Exports download files that parse: a Nav2 path, and GeoJSON once
    // an origin places the plan on the Earth.
    session
        .type_into(&session.find("#diameter").await, "1.6")
        .await;
    session
        .wait_for(
            "the plan for d = 1.6",
            "const s = window.patrolConsole.stats; \
             return s.planBody?.vicinity?.diameter === 1.6 && !document.querySelector('[aria-invalid]') \
                 && !document.querySelector('.status.busy');",
        )
        .await;
    session.click(&session.find("#tab-export").await).await;
    let choose = "const select = document.getElementById('export-format'); select.value = arguments[0]; \
                  select.dispatchEvent(new Event('input')); return select.value;";
    let chosen = session
        .run(choose, json!(["application/vnd.nav2.path+json"]))
        .await;
    assert_eq!(chosen, "application/vnd.nav2.path+json");
    session.click(&session.find("#download").await).await;
    let path: Value = serde_json::from_slice(&downloaded(&dir, "patrol-plan.path.json").await)
        .expect("the Nav2 path parses");
    assert_eq!(path["poses"].as_array().unwrap().len(), 250);
    assert_eq!(path["header"]["frame_id"], "map");

    session
        .type_into(&session.find("#origin").await, "2.2945, 48.8584")
        .await;
    session
        .wait_for(
            "the plan placed on the Earth",
            "return Boolean(window.patrolConsole.stats.planBody?.origin) \
                 && !document.querySelector('#export-format option[value=\"application/geo+json\"]').disabled;",
        )
        .await;
    let chosen = session.run(choose, json!(["application/geo+json"])).await;
    assert_eq!(chosen, "application/geo+json");
    session.click(&session.find("#download").await).await;
    let geojson: Value = serde_json::from_slice(&downloaded(&dir, "patrol-plan.geojson").await)
        .expect("the GeoJSON parses");
    assert_eq!(geojson["type"], "FeatureCollection");
    let mut first = &geojson["features"][0]["geometry"]["coordinates"];
    while let Some(inner) = first.get(0) {
        first = inner;
    }
    let lon = first.as_f64().unwrap();
    assert!((lon - 2.2945).abs() < 0.01, "{lon}");

    // "Copy as curl" gives the request the page made.
    let command = copied_curl(&session).await;
    assert!(command.starts_with("curl "), "{command}");
    assert!(command.contains(&app.url("/v1/plans")), "{command}");
    assert!(
        command.contains("accept: application/geo+json"),
        "{command}"
    );
    let sent: Value = serde_json::from_str(curl_data(&command)).unwrap();
    assert_eq!(sent, stats(&session).await["planBody"]);
    session.screenshot(&screenshot(TEST, "6-exported")).await;

    // The page's requests are the documented API's.
    let calls = documented_calls(&session, &app).await;
    assert!(
        calls.contains("/v1/plans") && calls.contains("/v1/simulations"),
        "{calls:?}"
    );

    assert_quiet_console(&session, &[422], "after the steps").await;
    session.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_console_fits_a_phone_works_from_the_keyboard_and_sends_the_api_key() {
    const TEST: &str = "phone";
    let Some(session) = browser(TEST, 390, 844).await else {
        return;
    };
    let app = TestApp::spawn_with(|c| c.api_keys = "console-key-1".parse().unwrap()).await;

    // Without the key the page loads, and says the service wants one.
    session.goto(&app.url("/console/")).await;
    session
        .wait_for(
            "the problem of the missing key",
            "const p = document.getElementById('problem'); return !p.hidden && p.textContent.length > 0;",
        )
        .await;
    session.screenshot(&screenshot(TEST, "1-no-key")).await;
    let key = session.find("#api-key").await;
    session.type_into(&key, "console-key-1\u{E004}").await; // then Tab: `change`
    session
        .wait_for(
            "the plan with the key",
            "return window.patrolConsole.stats.planWaypoints === 400 && document.getElementById('problem').hidden;",
        )
        .await;

    // Nothing is wider than the phone's screen.
    let widths = session
        .run(
            "return [document.documentElement.scrollWidth, window.innerWidth, \
                     document.getElementById('map').getBoundingClientRect().width];",
            json!([]),
        )
        .await;
    let (scroll, inner, map) = (
        widths[0].as_f64().unwrap(),
        widths[1].as_f64().unwrap(),
        widths[2].as_f64().unwrap(),
    );
    assert_eq!(inner, 390.0);
    assert!(
        scroll <= inner,
        "the page scrolls sideways: {scroll} > {inner}"
    );
    assert!(map > 300.0 && map <= inner, "map {map} px wide");
    session.screenshot(&screenshot(TEST, "2-planned")).await;

    // The boundary from the keyboard: Enter adds a vertex at the view's
    // centre, an arrow moves it, Delete removes it, Ctrl+Z brings it back.
    let vertices = "return document.getElementById('vertices').value.split('\\n').filter(Boolean);";
    let canvas = session.find("#map-overlay").await;
    session
        .run("document.getElementById('map-overlay').focus();", json!([]))
        .await;
    session.keys(&canvas, "\u{E007}").await; // Enter
    let added = session.run(vertices, json!([])).await;
    assert_eq!(added.as_array().unwrap().len(), 6, "{added}");
    session.keys(&canvas, "\u{E014}").await; // ArrowRight
    let moved = session.run(vertices, json!([])).await;
    assert_eq!(moved.as_array().unwrap().len(), 6);
    assert_ne!(moved[5], added[5], "the arrow moved the new vertex");
    session
        .wait_for(
            "the plan of six vertices",
            "return window.patrolConsole.stats.planBody?.contour?.vertices?.length === 6;",
        )
        .await;
    session.keys(&canvas, "\u{E017}").await; // Delete
    let removed = session.run(vertices, json!([])).await;
    assert_eq!(removed.as_array().unwrap().len(), 5);
    session.keys(&canvas, "\u{E009}z\u{E009}").await; // Ctrl+Z
    session
        .wait_for(
            "the undone deletion",
            "return document.getElementById('vertices').value.split('\\n').filter(Boolean).length === 6;",
        )
        .await;
    let restored = session.run(vertices, json!([])).await;
    assert_eq!(restored, moved);

    // The tabs answer the arrow keys.
    let tab = session.find("#tab-simulation").await;
    session.keys(&tab, "\u{E014}").await;
    let selected = session
        .run(
            "return [document.activeElement.id, document.getElementById('panel-analyses').hidden];",
            json!([]),
        )
        .await;
    assert_eq!(selected, json!(["tab-analyses", false]));
    session.screenshot(&screenshot(TEST, "3-keyboard")).await;

    assert_quiet_console(&session, &[401], "at the end").await;
    session.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_watch_of_the_boundary_the_analyses_and_a_fleet_are_charted() {
    const TEST: &str = "charts";
    let Some(session) = browser(TEST, 1280, 800).await else {
        return;
    };
    let app = TestApp::spawn().await;
    open_example(&session, &app).await;

    // One robot's idleness along the boundary: a strip on the map, a chart.
    session.click(&session.find("#run-watch").await).await;
    session
        .wait_for(
            "the idleness profile",
            "return window.patrolConsole.map.strip?.points.length > 0 \
                 && !document.getElementById('watch-chart').hidden;",
        )
        .await;
    let watched = text(&session, "watch-summary").await;
    assert!(watched.starts_with("Worst idleness "), "{watched}");
    session
        .run(
            "document.getElementById('watch-chart').scrollIntoView({block: 'end'});",
            json!([]),
        )
        .await;
    session.screenshot(&screenshot(TEST, "1-idleness")).await;

    // The analyses, each a chart and its figures.
    session.click(&session.find("#tab-analyses").await).await;
    for (button, starts) in [
        ("#run-lyapunov", "λ1 = 0.4"),
        ("#run-vicinity", "Lap lengths from "),
        ("#run-predictability", "The paper's mode"),
    ] {
        session
            .run(
                "document.getElementById('analysis-summary').textContent = '';",
                json!([]),
            )
            .await;
        session.click(&session.find(button).await).await;
        session
            .wait_for(
                button,
                &format!(
                    "return document.getElementById('analysis-summary').textContent.startsWith({});",
                    json!(starts)
                ),
            )
            .await;
        session
            .run(
                "document.getElementById('analysis-chart').scrollIntoView({block: 'center'});",
                json!([]),
            )
            .await;
        let name = button.trim_start_matches("#run-");
        session
            .screenshot(&screenshot(TEST, &format!("2-{name}")))
            .await;
    }

    // A fleet of three: three robots played back, and their detection
    // probability along the boundary.
    session.click(&session.find("#tab-simulation").await).await;
    session.type_into(&session.find("#robots").await, "3").await;
    session.click(&session.find("#run-simulation").await).await;
    session
        .wait_for(
            "the fleet's run",
            "return window.patrolConsole.playback.runs.length === 3 \
                 && !document.getElementById('play').disabled;",
        )
        .await;
    session.click(&session.find("#run-watch").await).await;
    session
        .wait_for(
            "the fleet's detection probability",
            "return document.getElementById('watch-summary').textContent.startsWith('Weakest point at ');",
        )
        .await;
    session.click(&session.find("#play").await).await;
    session
        .wait_for(
            "the fleet to move",
            "return window.patrolConsole.playback.t > 2;",
        )
        .await;
    session.screenshot(&screenshot(TEST, "3-fleet")).await;
    let calls = documented_calls(&session, &app).await;
    for path in [
        "/v1/analysis/surveillance",
        "/v1/analysis/lyapunov",
        "/v1/analysis/vicinity",
        "/v1/analysis/predictability",
        "/v1/fleet/simulations",
        "/v1/fleet/analysis/detection",
    ] {
        assert!(calls.contains(path), "{path} not called: {calls:?}");
    }
    assert_quiet_console(&session, &[], "at the end").await;
    session.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn circles_splines_geojson_and_keyed_mode_plan_from_the_page() {
    const TEST: &str = "contours";
    let Some(session) = browser(TEST, 1280, 800).await else {
        return;
    };
    let app = TestApp::spawn().await;
    open_example(&session, &app).await;
    let choose = "const [id, value] = arguments; const el = document.getElementById(id); el.value = value; \
                  el.dispatchEvent(new Event('input')); el.dispatchEvent(new Event('change')); return el.value;";
    let planned = |condition: &str| {
        format!(
            "const b = window.patrolConsole.stats.planBody; return Boolean(b) && ({condition}) \
                 && !document.querySelector('.status.busy') && !document.querySelector('[aria-invalid]');"
        )
    };

    // A circle, its radius typed in.
    session.run(choose, json!(["contour-type", "circle"])).await;
    session
        .type_into(&session.find("#circle-radius").await, "7.5")
        .await;
    session
        .wait_for(
            "the circle's plan",
            &planned("b.contour.type === 'circle' && b.contour.radius === 7.5"),
        )
        .await;
    session.screenshot(&screenshot(TEST, "1-circle")).await;
    // Undo steps back through the typed radius, then to the polygon.
    session.click(&session.find("#undo").await).await;
    session.click(&session.find("#undo").await).await;
    session
        .wait_for(
            "the polygon again",
            &planned("b.contour.type === 'polygon' && b.contour.vertices.length === 5"),
        )
        .await;

    // A closed spline through the polygon's vertices, natural ends.
    session.run(choose, json!(["contour-type", "spline"])).await;
    session
        .run(choose, json!(["spline-boundary", "natural"]))
        .await;
    session
        .wait_for(
            "the spline's plan",
            &planned("b.contour.type === 'spline' && b.contour.boundary === 'natural' && b.contour.points.length === 5"),
        )
        .await;
    session.screenshot(&screenshot(TEST, "2-spline")).await;

    // GeoJSON pasted: first not JSON (said at the field), then a polygon
    // in lon/lat, planned in metres about its centroid.
    session
        .run(choose, json!(["contour-type", "geojson"]))
        .await;
    let geojson = session.find("#geojson").await;
    session.type_into(&geojson, "{\"type\": \"Polygon\"").await;
    session
        .wait_for(
            "the local error at the GeoJSON",
            "return document.getElementById('geojson').getAttribute('aria-invalid') === 'true';",
        )
        .await;
    let polygon = json!({"type": "Polygon", "coordinates": [[
        [2.2935, 48.8579], [2.2955, 48.8579], [2.2955, 48.8589], [2.2935, 48.8589], [2.2935, 48.8579]
    ]]});
    session.type_into(&geojson, &polygon.to_string()).await;
    session
        .wait_for(
            "the GeoJSON's plan",
            &planned("b.contour.type === 'geojson'"),
        )
        .await;
    let perimeter = session
        .run(
            "return window.patrolConsole.map.plan.contour.length;",
            json!([]),
        )
        .await;
    assert!(perimeter.as_u64().unwrap() >= 2, "{perimeter}");
    let summary = text(&session, "plan-summary").await;
    assert!(summary.contains("origin 2.29"), "{summary}");
    session.screenshot(&screenshot(TEST, "3-geojson")).await;

    // Keyed mode: "New secret" draws 32 random bytes in the browser; the
    // plan is the service's for that secret.
    session
        .run(choose, json!(["contour-type", "polygon"]))
        .await;
    session.run(choose, json!(["seed-mode", "secret"])).await;
    let secret = "return document.getElementById('secret').value;";
    let drawn = |before: &Value| {
        planned(&format!(
            "window.patrolConsole.stats.plansDrawn > {before} && b.chaos.seed.secret === '(hidden)' \
             && b.chaos.reseed_every === 16"
        ))
    };
    let before = stats(&session).await["plansDrawn"].clone();
    session.click(&session.find("#new-secret").await).await;
    session.wait_for("the keyed plan", &drawn(&before)).await;
    let first = session.run(secret, json!([])).await;
    let first = first.as_str().unwrap().to_owned();
    assert!(
        first.len() == 64 && first.bytes().all(|b| b.is_ascii_hexdigit()),
        "{first}"
    );
    let mut body = stats(&session).await["planBody"].clone();
    body["chaos"]["seed"]["secret"] = json!(first);
    let served: Value = app.post("/v1/plans", &body).await.json().await.unwrap();
    let xs = session
        .run(
            "return Array.from(window.patrolConsole.map.plan.xs);",
            json!([]),
        )
        .await;
    let served_xs: Vec<Value> = served["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["x"].clone())
        .collect();
    assert_eq!(xs.as_array().unwrap(), &served_xs);

    // "Copy as curl" leaves the secret a shell variable.
    session.click(&session.find("#tab-export").await).await;
    let command = copied_curl(&session).await;
    assert!(!command.contains(&first), "the secret is in {command}");
    let sent: Value =
        serde_json::from_str(&curl_data(&command).replace("'\"$CHAOS_SECRET\"'", &first)).unwrap();
    assert_eq!(sent, body);

    // A second secret is another patrol.
    let before = stats(&session).await["plansDrawn"].clone();
    session.click(&session.find("#new-secret").await).await;
    session
        .wait_for("the second keyed plan", &drawn(&before))
        .await;
    let second = session.run(secret, json!([])).await;
    assert_ne!(second.as_str().unwrap(), first);
    session.screenshot(&screenshot(TEST, "4-keyed")).await;
    // The one failed load: keyed mode chosen before a secret was drawn,
    // which the service refused at /chaos/seed/secret.
    assert_quiet_console(&session, &[422], "at the end").await;
    session.close().await;
}

/// The console's benchmark (`bench/console.sh`; ignored by the test
/// command): first paint, the time to a drawn plan of 1,000 waypoints, and
/// the frame rate while a 10-minute simulation plays over 100,000
/// waypoints on the map. It reports what it measures and checks only that
/// the page did what was asked.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "a benchmark: bench/console.sh"]
async fn console_benchmark() {
    const TEST: &str = "benchmark";
    let browser = Browser::find().expect("chromium and chromedriver");
    let app = TestApp::spawn().await;
    let session = Session::start(&browser, 1280, 800, &downloads(TEST)).await;
    let mut loads = Vec::new();
    for _ in 0..5 {
        session.goto(&app.url("/")).await;
        session
            .wait_for(
                "the example plan",
                "return window.patrolConsole?.stats.planWaypoints === 400;",
            )
            .await;
        let timings = session
            .run(
                "const paint = Object.fromEntries(performance.getEntriesByType('paint').map((e) => [e.name, e.startTime])); \
                 return [paint['first-paint'], paint['first-contentful-paint'], window.patrolConsole.stats.planDrawnAt];",
                json!([]),
            )
            .await;
        loads.push([
            timings[0].as_f64().unwrap(),
            timings[1].as_f64().unwrap(),
            timings[2].as_f64().unwrap(),
        ]);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "load (median of 5, ms from navigation): first paint {:.0}, first contentful paint {:.0}, first plan (400 waypoints) drawn {:.0}",
        median(loads.iter().map(|l| l[0]).collect()),
        median(loads.iter().map(|l| l[1]).collect()),
        median(loads.iter().map(|l| l[2]).collect()),
    );

    // A plan of 1,000 waypoints, from the input's change to its frame: a
    // new seed each time, so every plan is a new one.
    let replan = "const [id, value] = arguments; const before = window.patrolConsole.stats.plansDrawn; \
                  const el = document.getElementById(id); el.value = value; \
                  window.patrolConsole.benchStart = performance.now(); \
                  el.dispatchEvent(new Event('input')); return before;";
    let drawn_after = |before: &Value, waypoints: u64| {
        format!(
            "const s = window.patrolConsole.stats; return s.plansDrawn > {before} && s.planWaypoints === {waypoints};"
        )
    };
    let elapsed =
        "return window.patrolConsole.stats.planDrawnAt - window.patrolConsole.benchStart;";
    let before = session.run(replan, json!(["count", "1000"])).await;
    session
        .wait_for("1,000 waypoints", &drawn_after(&before, 1000))
        .await;
    let mut thousand = Vec::new();
    for i in 0..10 {
        let seed = format!("0.{}", 11 + i);
        let before = session.run(replan, json!(["seed-x", seed])).await;
        session
            .wait_for("1,000 waypoints", &drawn_after(&before, 1000))
            .await;
        thousand.push(session.run(elapsed, json!([])).await.as_f64().unwrap());
    }
    println!(
        "plan of 1,000 waypoints, input to drawn frame (median of 10, ms): {:.0}, of which 250 the input's debounce",
        median(thousand)
    );

    // 100,000 waypoints on the map, then a 10-minute simulation played at
    // 60 times real time.
    let before = session.run(replan, json!(["count", "100000"])).await;
    session
        .wait_for("100,000 waypoints", &drawn_after(&before, 100_000))
        .await;
    let big = session.run(elapsed, json!([])).await.as_f64().unwrap();
    println!("plan of 100,000 waypoints, input to drawn frame (ms): {big:.0}");
    session
        .run(
            "const set = (id, v) => { const el = document.getElementById(id); el.value = v; el.dispatchEvent(new Event('input')); }; \
             set('end-mode', 'duration'); set('end-duration', '600'); set('output-interval', '0.1'); set('speed', '60');",
            json!([]),
        )
        .await;
    session.click(&session.find("#run-simulation").await).await;
    session
        .wait_for(
            "the 10-minute simulation",
            "return !document.getElementById('play').disabled && window.patrolConsole.playback.end >= 599;",
        )
        .await;
    session.click(&session.find("#play").await).await;
    session
        .run(
            "const times = []; window.patrolConsole.frameTimes = times; \
             const start = performance.now() + 1000; \
             const tick = (now) => { if (now >= start) times.push(now); if (now < start + 5000) requestAnimationFrame(tick); }; \
             requestAnimationFrame(tick);",
            json!([]),
        )
        .await;
    tokio::time::sleep(std::time::Duration::from_millis(6500)).await;
    let frames = session
        .run(
            "const t = window.patrolConsole.frameTimes; const gaps = t.slice(1).map((v, i) => v - t[i]).sort((a, b) => a - b); \
             return [t.length, t[t.length - 1] - t[0], gaps[Math.floor(gaps.length * 0.95)], gaps[gaps.length - 1], \
                     window.patrolConsole.playback.t, window.patrolConsole.map.plan.xs.length];",
            json!([]),
        )
        .await;
    let count = frames[0].as_f64().unwrap();
    let span = frames[1].as_f64().unwrap();
    assert_eq!(frames[5], 100_000, "the waypoints on the map");
    assert!(
        frames[4].as_f64().unwrap() > 60.0,
        "the playback ran: {frames}"
    );
    println!(
        "playing a 600 s simulation (6,001 states) over 100,000 waypoints at 60x: {:.1} frames/s over {:.1} s, \
         95th percentile frame interval {:.1} ms, longest {:.1} ms",
        (count - 1.0) / span * 1000.0,
        span / 1000.0,
        frames[2].as_f64().unwrap(),
        frames[3].as_f64().unwrap(),
    );
    session.screenshot(&screenshot(TEST, "playing-100k")).await;
    session.close().await;
}
