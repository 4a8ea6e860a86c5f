//! A small W3C WebDriver client for Debian's chromium and chromium-driver:
//! starts `chromedriver` on a free loopback port, opens a headless session
//! and drives it. Every wait is a bounded number of polls.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use base64::Engine as _;
use serde_json::{Value, json};

/// The key of a web element reference in WebDriver answers.
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

/// Polls of a wait, 50 ms apart: at most 30 s.
const POLLS: usize = 600;
const POLL: Duration = Duration::from_millis(50);

/// Where the browser and its driver are, if this machine has them.
pub struct Browser {
    pub chromium: PathBuf,
    pub chromedriver: PathBuf,
}

impl Browser {
    /// Debian's `chromium` and `chromedriver` (or `CONSOLE_CHROMIUM` and
    /// `CONSOLE_CHROMEDRIVER`), when both are there.
    pub fn find() -> Option<Self> {
        let find = |var: &str, name: &str| {
            std::env::var_os(var).map(PathBuf::from).or_else(|| {
                std::env::var_os("PATH").and_then(|paths| {
                    std::env::split_paths(&paths)
                        .map(|dir| dir.join(name))
                        .find(|p| p.is_file())
                })
            })
        };
        Some(Self {
            chromium: find("CONSOLE_CHROMIUM", "chromium")?,
            chromedriver: find("CONSOLE_CHROMEDRIVER", "chromedriver")?,
        })
    }

    /// This machine's browser, or `None` with a note when it has none and
    /// `CONSOLE_BROWSER_TESTS` is not `required` (which `.ci/run` sets, after
    /// installing both).
    pub fn for_test(test: &str) -> Option<Self> {
        let found = Self::find();
        if found.is_none() {
            assert_ne!(
                std::env::var("CONSOLE_BROWSER_TESTS").as_deref(),
                Ok("required"),
                "{test}: CONSOLE_BROWSER_TESTS=required, but chromium or chromedriver is missing \
                 (apt-get install chromium chromium-driver)"
            );
            eprintln!(
                "{test}: skipped: no chromium and chromedriver on this machine \
                 (apt-get install chromium chromium-driver; .ci/run installs them)"
            );
        }
        found
    }
}

/// A running chromedriver and one headless browser session.
pub struct Session {
    driver: Child,
    base: String,
    client: reqwest::Client,
    _profile: TempDir,
}

/// A directory removed on drop.
pub struct TempDir(pub PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A reference to an element of the page.
#[derive(Clone)]
pub struct Element(String);

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

impl Session {
    /// Starts chromedriver and a headless chromium of `width` × `height`
    /// CSS pixels that saves downloads into `downloads`.
    pub async fn start(browser: &Browser, width: u32, height: u32, downloads: &Path) -> Self {
        let port = free_port();
        let driver = Command::new(&browser.chromedriver)
            .arg(format!("--port={port}"))
            .arg("--allowed-ips=127.0.0.1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting chromedriver");
        let base = format!("http://127.0.0.1:{port}");
        let client = reqwest::Client::new();
        let mut ready = false;
        for _ in 0..POLLS {
            if let Ok(r) = client.get(format!("{base}/status")).send().await
                && let Ok(status) = r.json::<Value>().await
                && status["value"]["ready"] == true
            {
                ready = true;
                break;
            }
            tokio::time::sleep(POLL).await;
        }
        assert!(ready, "chromedriver did not become ready on port {port}");
        let profile = TempDir(std::env::temp_dir().join(format!(
            "patrol-console-profile-{}-{port}",
            std::process::id()
        )));
        let mut session = Self {
            driver,
            base,
            client,
            _profile: profile,
        };
        let capabilities = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": browser.chromium,
                "args": [
                    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                    "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
                    format!("--user-data-dir={}", session._profile.0.display()),
                    format!("--window-size={width},{height}"),
                ],
                "prefs": {
                    "download.default_directory": downloads,
                    "download.prompt_for_download": false,
                },
            },
            "goog:loggingPrefs": {"browser": "ALL"},
        }}});
        let created = session.raw("POST", "/session", Some(capabilities)).await;
        let id = created["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no session: {created}"))
            .to_owned();
        session.base = format!("{}/session/{id}", session.base);
        session
            .call(
                "POST",
                "/goog/cdp/execute",
                json!({"cmd": "Browser.setDownloadBehavior",
                       "params": {"behavior": "allow", "downloadPath": downloads}}),
            )
            .await;
        // Make the viewport itself the size asked for, whatever the
        // window's decorations.
        session
            .call(
                "POST",
                "/goog/cdp/execute",
                json!({"cmd": "Emulation.setDeviceMetricsOverride",
                       "params": {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": width < 600}}),
            )
            .await;
        session
    }

    async fn raw(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let url = format!("{}{path}", self.base);
        let request = match method {
            "GET" => self.client.get(url),
            "DELETE" => self.client.delete(url),
            _ => self
                .client
                .post(url)
                .json(&body.unwrap_or_else(|| json!({}))),
        };
        let response = request.send().await.expect("a chromedriver answer");
        let value: Value = response.json().await.expect("a JSON chromedriver answer");
        let value = value.get("value").cloned().unwrap_or(value);
        if let Some(error) = value.get("error").and_then(Value::as_str) {
            panic!("WebDriver {method} {path}: {error}: {}", value["message"]);
        }
        value
    }

    async fn call(&self, method: &str, path: &str, body: Value) -> Value {
        self.raw(method, path, Some(body)).await
    }

    /// Opens `url`.
    pub async fn goto(&self, url: &str) {
        self.call("POST", "/url", json!({"url": url})).await;
    }

    /// The first element matching the CSS `selector`.
    pub async fn find(&self, selector: &str) -> Element {
        let found = self
            .call(
                "POST",
                "/element",
                json!({"using": "css selector", "value": selector}),
            )
            .await;
        Element(
            found[ELEMENT]
                .as_str()
                .unwrap_or_else(|| panic!("no element {selector}: {found}"))
                .to_owned(),
        )
    }

    /// Clicks an element.
    pub async fn click(&self, element: &Element) {
        self.call("POST", &format!("/element/{}/click", element.0), json!({}))
            .await;
    }

    /// Replaces an input's value by typing `text` into it.
    pub async fn type_into(&self, element: &Element, text: &str) {
        self.call("POST", &format!("/element/{}/clear", element.0), json!({}))
            .await;
        self.call(
            "POST",
            &format!("/element/{}/value", element.0),
            json!({"text": text}),
        )
        .await;
    }

    /// Sends keys to the focused element (WebDriver key codes allowed).
    pub async fn keys(&self, element: &Element, keys: &str) {
        self.call(
            "POST",
            &format!("/element/{}/value", element.0),
            json!({"text": keys}),
        )
        .await;
    }

    /// Clicks at (x, y) CSS pixels from the element's top left corner.
    pub async fn click_at(&self, element: &Element, x: f64, y: f64, size: (f64, f64)) {
        let origin = json!({ELEMENT: element.0});
        // WebDriver offsets count from the element's centre.
        let (dx, dy) = ((x - size.0 / 2.0).round(), (y - size.1 / 2.0).round());
        self.call(
            "POST",
            "/actions",
            json!({"actions": [{"type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
                "actions": [
                    {"type": "pointerMove", "duration": 0, "origin": origin, "x": dx, "y": dy},
                    {"type": "pointerDown", "button": 0},
                    {"type": "pointerUp", "button": 0},
                    {"type": "pause", "duration": 350},
                ]}]}),
        )
        .await;
    }

    /// Drags with the mouse from `from` to `to`, CSS pixels from the
    /// element's top left corner, in `steps` moves.
    pub async fn drag(
        &self,
        element: &Element,
        from: (f64, f64),
        to: (f64, f64),
        size: (f64, f64),
    ) {
        let origin = json!({ELEMENT: element.0});
        let at = |(x, y): (f64, f64)| ((x - size.0 / 2.0).round(), (y - size.1 / 2.0).round());
        let (fx, fy) = at(from);
        let mut actions = vec![
            json!({"type": "pointerMove", "duration": 0, "origin": origin, "x": fx, "y": fy}),
            json!({"type": "pointerDown", "button": 0}),
        ];
        let steps = 8;
        for k in 1..=steps {
            let f = f64::from(k) / f64::from(steps);
            let (x, y) = at((from.0 + f * (to.0 - from.0), from.1 + f * (to.1 - from.1)));
            actions.push(
                json!({"type": "pointerMove", "duration": 20, "origin": origin, "x": x, "y": y}),
            );
        }
        actions.push(json!({"type": "pointerUp", "button": 0}));
        self.call(
            "POST",
            "/actions",
            json!({"actions": [{"type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
                "actions": actions}]}),
        )
        .await;
    }

    /// Runs `script` (a function body) with `args` and returns its value.
    pub async fn run(&self, script: &str, args: Value) -> Value {
        self.call(
            "POST",
            "/execute/sync",
            json!({"script": script, "args": args}),
        )
        .await
    }

    /// Waits until `script` returns true; panics with `what` after 30 s.
    pub async fn wait_for(&self, what: &str, script: &str) {
        for _ in 0..POLLS {
            if self.run(script, json!([])).await == true {
                return;
            }
            tokio::time::sleep(POLL).await;
        }
        panic!("waited 30 s for {what}");
    }

    /// Saves a screenshot of the window as PNG.
    pub async fn screenshot(&self, path: &Path) {
        let png = self.raw("GET", "/screenshot", None).await;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(png.as_str().expect("base64"))
            .expect("a PNG");
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).expect("the screenshots' directory");
        }
        std::fs::write(path, bytes).expect("writing a screenshot");
    }

    /// The browser's console entries since the last call: `(level, message)`.
    pub async fn console(&self) -> Vec<(String, String)> {
        let entries = self
            .call("POST", "/se/log", json!({"type": "browser"}))
            .await;
        entries
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|e| {
                        (
                            e["level"].as_str().unwrap_or("").to_owned(),
                            e["message"].as_str().unwrap_or("").to_owned(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Closes the browser and its driver.
    pub async fn close(mut self) {
        let _ = self
            .client
            .delete(self.base.clone())
            .timeout(Duration::from_secs(10))
            .send()
            .await;
        // Nothing is left for the drop to quit.
        self.base.clear();
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

impl Drop for Session {
    /// A session dropped without [`Session::close`] (a test that failed):
    /// the driver is asked to quit the browser, so that none outlives the
    /// test, then stopped.
    fn drop(&mut self) {
        use std::io::{Read as _, Write as _};
        if let Some((host, path)) = self
            .base
            .strip_prefix("http://")
            .and_then(|rest| rest.split_once('/'))
            && let Ok(mut stream) = std::net::TcpStream::connect(host)
        {
            let _ = stream.set_read_timeout(Some(Duration::from_secs(10)));
            let request = format!(
                "DELETE /{path} HTTP/1.1\r\nHost: {host}\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
            );
            if stream.write_all(request.as_bytes()).is_ok() {
                let _ = stream.read_to_end(&mut Vec::new());
            }
        }
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}
