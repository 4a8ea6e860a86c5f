//! Replicas are interchangeable: three replicas of the real binary behind
//! nginx (HTTP round-robin, `grpc_pass`), patrol sessions through it, the
//! replica serving one of them killed mid-stream (SIGKILL) or stopped
//! (SIGTERM: it ends its sessions itself), and every broken session
//! resumed through the balancer from its last cursor. Each session's
//! waypoints must equal, bit for bit, the core's uninterrupted plan: none
//! lost, none repeated. A chain of HTTP continuation pages, spread over the
//! replicas by round-robin and crossing the failure, must equal it too.
//!
//! Needs nginx with the HTTP/2 and gRPC modules (Debian's `nginx` package):
//! `FAILOVER_NGINX`, else `nginx` on `PATH` or in `/usr/sbin`. Ignored by
//! default; `.ci/failover` installs nginx and runs it.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io::{Read as _, Write as _};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use nalgebra::Point2;
use patrol::grpc::pb;
use patrol_core::contour::{
    Boundary, Circle, Contour, Direction, Parametrization, Polygon, Sampling, Spline, SplineSpacing,
};
use patrol_core::{
    Adaptation, ChaosSpec, HenonParams, HenonState, Orientation, Plan, Vicinity, seed_from_key,
};
use pb::patrol_planner_client::PatrolPlannerClient;
use serde_json::{Value, json};
use tokio::sync::{mpsc, watch};
use tokio_stream::wrappers::ReceiverStream;
use tonic::transport::{Channel, Endpoint};

/// The key every replica shares: a session sealed by one opens on another.
const KEYS: &str = "7:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=";
const REPLICAS: usize = 3;
/// Waypoints per session.
const TOTAL: u64 = 2_000;
/// A session's window. The robot reports reaching the waypoint `LAG` behind
/// the last one received, so after the first batch of `WINDOW` the service
/// sends batches of `LAG`, and one is always on its way when the replica dies.
const WINDOW: u32 = 40;
const LAG: u64 = 20;
/// Batches each session receives on its first connection before the kill.
const BATCHES_BEFORE_KILL: usize = 10;
/// Connections a session may open, the first included.
const MAX_CONNECTIONS: usize = 6;
/// HTTP continuation pages before the kill, and after it.
const HTTP_PAGES: usize = 20;
const PAGE: u64 = 50;
/// Bounds on waiting for processes and messages; none is asserted on.
const POLLS: usize = 400;
const POLL: Duration = Duration::from_millis(25);
const MESSAGE_BOUND: Duration = Duration::from_secs(30);

/// `(index, x bits, y bits)`.
type Bits = (u64, u64, u64);

// ---------------------------------------------------------------------------
// Routes: one plan in the test's own terms, as protobuf, as JSON, and as the
// core computes it (the reference).

#[derive(Clone)]
enum Shape {
    Circle {
        center: [f64; 2],
        radius: f64,
        theta0: f64,
    },
    Polygon(Vec<[f64; 2]>),
    Spline(Vec<[f64; 2]>, Parametrization),
}

#[derive(Clone, Copy)]
enum Lap {
    Samples(u64),
    Spacing(f64),
}

#[derive(Clone, Copy)]
enum Seed {
    State(f64, f64),
    Key(&'static str),
}

#[derive(Clone)]
struct Route {
    robot_id: String,
    shape: Shape,
    lap: Lap,
    diameter: f64,
    orientation: Orientation,
    seed: Seed,
}

fn pb_points(points: &[[f64; 2]]) -> Vec<pb::Point> {
    points.iter().map(|&[x, y]| pb::Point { x, y }).collect()
}

fn core_points(points: &[[f64; 2]]) -> Vec<Point2<f64>> {
    points.iter().map(|&[x, y]| Point2::new(x, y)).collect()
}

impl Route {
    fn proto(&self, count: u64) -> pb::PlanRequest {
        use pb::contour::Shape as S;
        let shape = match &self.shape {
            Shape::Circle {
                center,
                radius,
                theta0,
            } => S::Circle(pb::Circle {
                center: Some(pb::Point {
                    x: center[0],
                    y: center[1],
                }),
                radius: *radius,
                theta0: *theta0,
                direction: pb::Direction::CounterClockwise as i32,
                ..Default::default()
            }),
            Shape::Polygon(vertices) => S::Polygon(pb::Polygon {
                vertices: pb_points(vertices),
                ..Default::default()
            }),
            Shape::Spline(points, parametrization) => S::Spline(pb::Spline {
                points: pb_points(points),
                boundary: pb::SplineBoundary::Periodic as i32,
                parametrization: match parametrization {
                    Parametrization::Chordal => pb::SplineParametrization::Chordal,
                    Parametrization::Uniform => pb::SplineParametrization::Uniform,
                    Parametrization::Centripetal => pb::SplineParametrization::Centripetal,
                } as i32,
                spacing: pb::SplineSpacing::ArcLength as i32,
                ..Default::default()
            }),
        };
        pb::PlanRequest {
            contour: Some(pb::Contour { shape: Some(shape) }),
            sampling: Some(match self.lap {
                Lap::Samples(n) => pb::plan_request::Sampling::Samples(n),
                Lap::Spacing(s) => pb::plan_request::Sampling::Spacing(s),
            }),
            vicinity: Some(pb::Vicinity {
                diameter: Some(self.diameter),
                adaptation: pb::Adaptation::Fit as i32,
                orientation: match self.orientation {
                    Orientation::Fixed => pb::Orientation::Fixed,
                    Orientation::Tangent => pb::Orientation::Tangent,
                } as i32,
            }),
            chaos: Some(pb::Chaos {
                a: Some(1.4),
                b: Some(0.3),
                seed: Some(pb::Seed {
                    source: Some(match self.seed {
                        Seed::State(x, y) => pb::seed::Source::State(pb::HenonState { x, y }),
                        Seed::Key(key) => pb::seed::Source::Key(key.into()),
                    }),
                }),
                reseed_every: None,
            }),
            extent: Some(pb::plan_request::Extent::Count(count)),
            resume: None,
            robot_id: self.robot_id.clone(),
            ..Default::default()
        }
    }

    fn json(&self, count: u64) -> Value {
        let contour = match &self.shape {
            Shape::Circle {
                center,
                radius,
                theta0,
            } => json!({"type": "circle", "center": center, "radius": radius, "theta0": theta0}),
            Shape::Polygon(vertices) => json!({"type": "polygon", "vertices": vertices}),
            Shape::Spline(points, parametrization) => json!({
                "type": "spline",
                "points": points,
                "boundary": "periodic",
                "parametrization": match parametrization {
                    Parametrization::Chordal => "chordal",
                    Parametrization::Uniform => "uniform",
                    Parametrization::Centripetal => "centripetal",
                },
            }),
        };
        let seed = match self.seed {
            Seed::State(x, y) => json!({"x": x, "y": y}),
            Seed::Key(key) => json!({"key": key}),
        };
        let mut body = json!({
            "contour": contour,
            "vicinity": {
                "diameter": self.diameter,
                "adaptation": "fit",
                "orientation": match self.orientation {
                    Orientation::Fixed => "fixed",
                    Orientation::Tangent => "tangent",
                },
            },
            "chaos": {"a": 1.4, "b": 0.3, "seed": seed},
            "count": count,
            "robot_id": self.robot_id,
        });
        match self.lap {
            Lap::Samples(n) => body["samples"] = json!(n),
            Lap::Spacing(s) => body["spacing"] = json!(s),
        }
        body
    }

    /// The first `count` waypoints, computed by the core in this process.
    fn reference(&self, count: u64) -> Vec<Bits> {
        let contour = match &self.shape {
            Shape::Circle {
                center,
                radius,
                theta0,
            } => Contour::Circle(
                Circle::new(
                    Point2::new(center[0], center[1]),
                    *radius,
                    *theta0,
                    Direction::CounterClockwise,
                )
                .unwrap(),
            ),
            Shape::Polygon(vertices) => {
                Contour::Polygon(Polygon::new(core_points(vertices)).unwrap())
            }
            Shape::Spline(points, parametrization) => Contour::Spline(
                Spline::new(
                    core_points(points),
                    Boundary::Periodic,
                    *parametrization,
                    SplineSpacing::ArcLength,
                )
                .unwrap(),
            ),
        };
        let sampling = match self.lap {
            Lap::Samples(n) => Sampling::Count(n),
            Lap::Spacing(s) => Sampling::Spacing(s),
        };
        let seed = match self.seed {
            Seed::State(x, y) => HenonState::new(x, y),
            Seed::Key(key) => seed_from_key(key).unwrap(),
        };
        let plan = Plan::new(
            contour.sample(sampling).unwrap(),
            Vicinity::new(
                Adaptation::Fit {
                    diameter: self.diameter,
                },
                self.orientation,
            )
            .unwrap(),
            ChaosSpec::new(HenonParams::CLASSICAL, seed).unwrap(),
        );
        plan.waypoints()
            .take(count as usize)
            .map(|w| {
                let w = w.unwrap();
                (w.index, w.x.to_bits(), w.y.to_bits())
            })
            .collect()
    }
}

/// Circles, polygons and splines, with explicit and key-derived seeds.
fn routes() -> Vec<Route> {
    let triangle = vec![[-4.0, -4.0], [-2.0, 4.0], [4.0, 4.0]];
    let yard = vec![[0.0, 0.0], [30.0, 0.0], [30.0, 12.0], [0.0, 12.0]];
    let lake = vec![
        [1.0, 1.0],
        [2.0, 1.0],
        [5.0, 2.0],
        [3.0, 5.0],
        [1.0, 5.0],
        [2.0, 3.0],
    ];
    let pond = vec![
        [0.0, 0.0],
        [8.0, -1.0],
        [10.0, 6.0],
        [4.0, 9.0],
        [-1.0, 5.0],
    ];
    let route = |id: &str, shape, lap, diameter, orientation, seed| Route {
        robot_id: id.into(),
        shape,
        lap,
        diameter,
        orientation,
        seed,
    };
    vec![
        route(
            "robot-0",
            Shape::Circle {
                center: [0.0, 0.0],
                radius: 5.0,
                theta0: 0.0,
            },
            Lap::Samples(40),
            1.6,
            Orientation::Fixed,
            Seed::State(0.1, 0.1),
        ),
        route(
            "robot-1",
            Shape::Polygon(triangle),
            Lap::Spacing(0.5),
            1.6,
            Orientation::Fixed,
            Seed::Key("north-fence"),
        ),
        route(
            "robot-2",
            Shape::Spline(lake, Parametrization::Centripetal),
            Lap::Samples(120),
            1.0,
            Orientation::Tangent,
            Seed::Key("east-gate"),
        ),
        route(
            "robot-3",
            Shape::Circle {
                center: [3.0, -4.0],
                radius: 12.0,
                theta0: 0.75,
            },
            Lap::Samples(64),
            2.0,
            Orientation::Tangent,
            Seed::Key("robot-3/night"),
        ),
        route(
            "robot-4",
            Shape::Polygon(yard),
            Lap::Samples(90),
            2.0,
            Orientation::Tangent,
            Seed::State(0.3, -0.2),
        ),
        route(
            "robot-5",
            Shape::Spline(pond, Parametrization::Chordal),
            Lap::Spacing(0.4),
            0.8,
            Orientation::Fixed,
            Seed::Key("west-wall"),
        ),
    ]
}

fn http_route() -> Route {
    Route {
        robot_id: "fleet-http".into(),
        shape: Shape::Polygon(vec![[0.0, 0.0], [30.0, 0.0], [30.0, 12.0], [0.0, 12.0]]),
        lap: Lap::Spacing(0.75),
        diameter: 1.2,
        orientation: Orientation::Tangent,
        seed: Seed::Key("perimeter/http"),
    }
}

// ---------------------------------------------------------------------------
// Processes: a scratch folder, the replicas and nginx, killed on drop.

/// A scratch folder under the target directory, kept when the test fails so
/// that the logs can be read.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Self {
        let dir =
            Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("failover-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("creating the scratch folder");
        Self(dir)
    }
}

/// A child process, killed (SIGKILL) and reaped on drop.
struct Process {
    name: String,
    child: Child,
    log: PathBuf,
}

impl Process {
    fn spawn(name: &str, command: &mut Command, log: PathBuf) -> Self {
        let out = fs::File::create(&log).expect("creating a log file");
        let err = out.try_clone().expect("sharing the log file");
        let child = command
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name} ({command:?}): {e}"));
        Self {
            name: name.into(),
            child,
            log,
        }
    }

    fn log_text(&self) -> String {
        let mut text = String::new();
        if let Ok(mut f) = fs::File::open(&self.log) {
            let _ = f.read_to_string(&mut text);
        }
        text
    }

    /// Panics with the log if the process has exited.
    fn check_alive(&mut self) {
        if let Ok(Some(status)) = self.child.try_wait() {
            panic!(
                "{} exited ({status}); its log:\n{}",
                self.name,
                self.log_text()
            );
        }
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Sends SIGTERM (through `kill(1)`: this workspace has no `unsafe` for
    /// a direct call) and waits, bounded, for the process to exit.
    fn terminate(&mut self) -> std::process::ExitStatus {
        let sent = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .expect("running kill(1)");
        assert!(sent.success(), "kill -TERM {} failed", self.child.id());
        for _ in 0..POLLS {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status;
            }
            std::thread::sleep(POLL);
        }
        panic!(
            "{} still running {:?} after SIGTERM; its log:\n{}",
            self.name,
            POLL * POLLS as u32,
            self.log_text()
        );
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Polls `ready` (bounded), checking that `process` is still running.
fn wait_for<T>(process: &mut Process, what: &str, mut ready: impl FnMut() -> Option<T>) -> T {
    for _ in 0..POLLS {
        if let Some(value) = ready() {
            return value;
        }
        process.check_alive();
        std::thread::sleep(POLL);
    }
    panic!(
        "{}: {what} not seen in {} polls; its log:\n{}",
        process.name,
        POLLS,
        process.log_text()
    );
}

struct Replica {
    process: Process,
    http: SocketAddr,
    grpc: SocketAddr,
}

/// The address a JSON log line of `target` reports listening on.
fn listening_addr(log: &str, target: &str) -> Option<SocketAddr> {
    log.lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .find(|l| l["target"] == target && l["local_addr"].is_string())
        .and_then(|l| l["local_addr"].as_str()?.parse().ok())
}

/// Whether `GET /readyz` answers 200, over a plain socket.
fn is_ready(addr: SocketAddr) -> bool {
    use std::io::Write as _;
    let Ok(mut s) = TcpStream::connect_timeout(&addr, Duration::from_secs(1)) else {
        return false;
    };
    let _ = s.set_read_timeout(Some(Duration::from_secs(2)));
    let request = format!("GET /readyz HTTP/1.1\r\nhost: {addr}\r\nconnection: close\r\n\r\n");
    let mut answer = String::new();
    s.write_all(request.as_bytes()).is_ok()
        && s.read_to_string(&mut answer).is_ok()
        && answer.starts_with("HTTP/1.1 200")
}

/// A replica of the real binary on ports the kernel picks, read back from its
/// log, then ready.
fn start_replica(scratch: &Scratch, i: usize) -> Replica {
    let mut command = Command::new(env!("CARGO_BIN_EXE_patrol"));
    command
        .args([
            "serve",
            "--http-addr",
            "127.0.0.1:0",
            "--grpc-addr",
            "127.0.0.1:0",
        ])
        .args(["--log-format", "json", "--drain-delay-ms", "0"]);
    // The replica's settings are these flags and the shared key only.
    for (name, _) in std::env::vars_os() {
        if name.to_string_lossy().starts_with("PATROL_") {
            command.env_remove(name);
        }
    }
    command.env("PATROL_CURSOR_KEYS", KEYS);
    let mut process = Process::spawn(
        &format!("replica {i}"),
        &mut command,
        scratch.0.join(format!("replica-{i}.log")),
    );
    let (http, grpc) = wait_for(&mut process, "its addresses", || {
        let log = fs::read_to_string(scratch.0.join(format!("replica-{i}.log"))).ok()?;
        Some((
            listening_addr(&log, "patrol::startup")?,
            listening_addr(&log, "patrol::grpc")?,
        ))
    });
    wait_for(&mut process, "GET /readyz = 200", || {
        is_ready(http).then_some(())
    });
    Replica {
        process,
        http,
        grpc,
    }
}

/// nginx: `FAILOVER_NGINX`, else the first `nginx` on `PATH` or in `/usr/sbin`.
fn nginx_binary() -> PathBuf {
    if let Some(path) = std::env::var_os("FAILOVER_NGINX") {
        return PathBuf::from(path);
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain([PathBuf::from("/usr/sbin")])
        .map(|dir| dir.join("nginx"))
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "nginx not found (set FAILOVER_NGINX, or put nginx on PATH: \
                 `apt-get install nginx`, which .ci/failover does)"
            )
        })
}

/// Two distinct loopback ports that were free a moment ago (both are bound
/// at once, so they differ).
fn free_ports() -> (u16, u16) {
    let bind = || TcpListener::bind("127.0.0.1:0").expect("binding a loopback port");
    let (first, second) = (bind(), bind());
    let port = |l: &TcpListener| l.local_addr().expect("a bound address").port();
    (port(&first), port(&second))
}

/// Whether `addr` answers `GET /healthz` through nginx: the answer carries
/// the `X-Upstream` header nginx adds, so another program that took the port
/// does not pass for it. nginx binds every listener before serving any, so
/// one answer means both of its ports are up.
fn answers_through_nginx(addr: SocketAddr) -> bool {
    let Ok(mut stream) = TcpStream::connect_timeout(&addr, Duration::from_secs(1)) else {
        return false;
    };
    let _ = stream.set_read_timeout(Some(Duration::from_secs(5)));
    if stream
        .write_all(b"GET /healthz HTTP/1.0\r\nHost: nginx\r\n\r\n")
        .is_err()
    {
        return false;
    }
    let mut answer = Vec::new();
    let _ = stream.read_to_end(&mut answer);
    String::from_utf8_lossy(&answer)
        .to_ascii_lowercase()
        .contains("\r\nx-upstream:")
}

fn nginx_conf(
    dir: &Path,
    error_log: &Path,
    http_port: u16,
    grpc_port: u16,
    replicas: &[Replica],
) -> String {
    let servers = |addr: fn(&Replica) -> SocketAddr| {
        replicas
            .iter()
            .map(|r| format!("        server {};\n", addr(r)))
            .collect::<String>()
    };
    let dir = dir.display();
    let error_log = error_log.display();
    format!(
        r#"# Written by tests/failover.rs. One process in the foreground, every file
# in this folder, loopback only.
daemon off;
master_process off;
worker_processes 1;
pid {dir}/nginx.pid;
error_log {error_log} info;
events {{
    worker_connections 256;
}}
http {{
    log_format upstream '$request_method $request_uri $status upstream=[$upstream_addr] upstream_status=[$upstream_status]';
    access_log {dir}/nginx-access.log upstream;
    client_body_temp_path {dir}/client_body;
    proxy_temp_path {dir}/proxy;
    fastcgi_temp_path {dir}/fastcgi;
    uwsgi_temp_path {dir}/uwsgi;
    scgi_temp_path {dir}/scgi;

    upstream patrol_http {{
{http_servers}    }}
    upstream patrol_grpc {{
{grpc_servers}    }}

    server {{
        listen 127.0.0.1:{http_port};
        location / {{
            proxy_pass http://patrol_http;
            proxy_http_version 1.1;
            # A page is a pure function of its body: resending a POST whose
            # replica failed is safe.
            proxy_next_upstream error timeout non_idempotent;
            proxy_connect_timeout 2s;
            add_header X-Upstream $upstream_addr always;
        }}
    }}

    server {{
        listen 127.0.0.1:{grpc_port} http2;
        location / {{
            grpc_pass grpc://patrol_grpc;
            # A refused connection goes to the next replica; a stream cut
            # after its headers reaches the client, which resumes from its
            # last cursor.
            grpc_next_upstream error timeout;
            grpc_connect_timeout 2s;
            grpc_read_timeout 60s;
            grpc_send_timeout 60s;
            # A session streams progress reports for as long as it lasts.
            client_max_body_size 0;
            add_header X-Upstream $upstream_addr always;
        }}
    }}
}}
"#,
        http_servers = servers(|r| r.http),
        grpc_servers = servers(|r| r.grpc),
    )
}

struct Nginx {
    process: Process,
    http: SocketAddr,
    grpc: SocketAddr,
}

/// nginx in front of the replicas, accepting on both ports. The ports are
/// picked free just before it starts; should one be taken meanwhile, it
/// starts again on others (bounded).
fn start_nginx(scratch: &Scratch, replicas: &[Replica]) -> Nginx {
    let binary = nginx_binary();
    for attempt in 0.. {
        let (http_port, grpc_port) = free_ports();
        let conf = scratch.0.join("nginx.conf");
        let error_log = scratch.0.join(format!("nginx-error-{attempt}.log"));
        fs::write(
            &conf,
            nginx_conf(&scratch.0, &error_log, http_port, grpc_port, replicas),
        )
        .expect("writing nginx.conf");
        let mut command = Command::new(&binary);
        command
            .arg("-p")
            .arg(&scratch.0)
            .arg("-e")
            .arg(&error_log)
            .arg("-c")
            .arg(&conf);
        let mut process = Process::spawn(
            "nginx",
            &mut command,
            scratch.0.join(format!("nginx-{attempt}.out")),
        );
        let http = SocketAddr::from(([127, 0, 0, 1], http_port));
        let grpc = SocketAddr::from(([127, 0, 0, 1], grpc_port));
        for _ in 0..POLLS {
            if let Ok(Some(_)) = process.child.try_wait() {
                break;
            }
            if answers_through_nginx(http) {
                return Nginx {
                    process,
                    http,
                    grpc,
                };
            }
            std::thread::sleep(POLL);
        }
        process.kill();
        let log = fs::read_to_string(&error_log).unwrap_or_default();
        if attempt == 2 || !log.contains("Address already in use") {
            panic!(
                "nginx ({}) did not start:\n{}{log}",
                binary.display(),
                process.log_text()
            );
        }
    }
    unreachable!("the loop returns or panics")
}

/// The replica that finally served a call: the last of `$upstream_addr`'s
/// list (earlier ones are replicas nginx tried and passed over).
fn served_by(header: &str) -> String {
    header
        .rsplit(',')
        .next()
        .unwrap_or(header)
        .trim()
        .to_owned()
}

// ---------------------------------------------------------------------------
// Patrol sessions through nginx.

fn batch_bits(batch: &pb::WaypointBatch) -> Vec<Bits> {
    assert_eq!(batch.x.len(), batch.y.len());
    (0..batch.x.len())
        .map(|k| {
            (
                batch.first_index + k as u64,
                batch.x[k].to_bits(),
                batch.y[k].to_bits(),
            )
        })
        .collect()
}

fn progress(reached_index: u64) -> pb::PatrolRequest {
    pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Progress(pb::PatrolProgress {
            reached_index,
            pose: None,
        })),
    }
}

/// What a session saw.
struct Outcome {
    received: Vec<Bits>,
    /// The replica (gRPC address) of each connection that was answered.
    served_by: Vec<String>,
    /// Why each connection that ended early ended, as the client saw it.
    breaks: Vec<String>,
    /// Connections nginx passed to another replica after one failed.
    retried: usize,
    finished: bool,
}

/// Where a session stops before the kill, and what tells it to go on.
struct Rendezvous {
    paused: mpsc::Sender<(usize, String)>,
    killed: watch::Receiver<bool>,
}

/// One robot: starts its session, receives and acknowledges batches, and
/// after `BATCHES_BEFORE_KILL` batches waits for the kill; whenever a
/// connection ends before the last waypoint it resumes through nginx from the
/// cursor of the last batch received.
async fn patrol(
    mut client: PatrolPlannerClient<Channel>,
    n: usize,
    route: Route,
    mut rendezvous: Rendezvous,
) -> Outcome {
    use pb::patrol_request::Message;
    let mut outcome = Outcome {
        received: Vec::new(),
        served_by: Vec::new(),
        breaks: Vec::new(),
        retried: 0,
        finished: false,
    };
    let mut cursor: Option<String> = None;
    let mut paused = false;
    for _ in 0..MAX_CONNECTIONS {
        let first = match &cursor {
            None => Message::Start(pb::PatrolStart {
                robot_id: route.robot_id.clone(),
                plan: Some(route.proto(TOTAL)),
                window: WINDOW,
                ..Default::default()
            }),
            Some(cursor) => Message::Resume(pb::PatrolResume {
                robot_id: route.robot_id.clone(),
                cursor: cursor.clone(),
                window: WINDOW,
            }),
        };
        let (tx, outbound) = mpsc::channel(16);
        tx.send(pb::PatrolRequest {
            message: Some(first),
        })
        .await
        .expect("the outbound queue is open");
        let response = match client.patrol(ReceiverStream::new(outbound)).await {
            Ok(response) => response,
            Err(status) => {
                outcome
                    .breaks
                    .push(format!("refused: {:?} {}", status.code(), status.message()));
                tokio::time::sleep(POLL).await;
                continue;
            }
        };
        let header = response
            .metadata()
            .get("x-upstream")
            .and_then(|v| v.to_str().ok())
            .expect("nginx adds X-Upstream to every response");
        outcome.retried += usize::from(header.contains(','));
        let upstream = served_by(header);
        outcome.served_by.push(upstream.clone());
        let mut inbound = response.into_inner();
        let mut batches = 0;
        loop {
            let message = match tokio::time::timeout(MESSAGE_BOUND, inbound.message()).await {
                Ok(Ok(Some(message))) => message,
                Ok(Ok(None)) => {
                    if outcome.received.len() as u64 == TOTAL {
                        outcome.finished = true;
                        return outcome;
                    }
                    outcome.breaks.push("ended early without an error".into());
                    break;
                }
                Ok(Err(status)) => {
                    outcome
                        .breaks
                        .push(format!("{:?} {}", status.code(), status.message()));
                    break;
                }
                Err(_) => {
                    outcome
                        .breaks
                        .push(format!("no message within {MESSAGE_BOUND:?}"));
                    break;
                }
            };
            let batch = batch_bits(&message.batch.expect("every message carries a batch"));
            let last = batch.last().expect("batches are not empty").0;
            outcome.received.extend(batch);
            cursor = Some(message.cursor);
            batches += 1;
            // The stream may already be cut; the read after says so.
            let _ = tx.send(progress(last.saturating_sub(LAG))).await;
            if !paused && batches == BATCHES_BEFORE_KILL {
                paused = true;
                rendezvous
                    .paused
                    .send((n, upstream.clone()))
                    .await
                    .expect("the test is waiting");
                rendezvous
                    .killed
                    .wait_for(|k| *k)
                    .await
                    .expect("the test goes on");
            }
        }
        tokio::time::sleep(POLL).await;
    }
    outcome
}

/// Lost (indices never received), duplicated (received more than once) and
/// mismatched (received with other bits) waypoints against `want`.
fn compare(got: &[Bits], want: &[Bits]) -> (usize, usize, usize) {
    let mut seen: BTreeMap<u64, usize> = BTreeMap::new();
    let mut mismatched = 0;
    for &(index, x, y) in got {
        *seen.entry(index).or_default() += 1;
        match want.get(index as usize) {
            Some(&w) if w == (index, x, y) => {}
            _ => mismatched += 1,
        }
    }
    let lost = want.iter().filter(|w| !seen.contains_key(&w.0)).count();
    let duplicated = seen.values().map(|&k| k - 1).sum();
    (lost, duplicated, mismatched)
}

// ---------------------------------------------------------------------------
// HTTP continuation pages through nginx.

struct Pages {
    waypoints: Vec<Bits>,
    cursor: Option<String>,
    served_by: Vec<String>,
    /// Pages nginx passed to another replica after one failed.
    retried: usize,
}

/// `n` pages of `PAGE` waypoints, each continuing from the previous page's
/// `next.cursor` (the first from `pages.cursor`, or from the plan).
async fn http_pages(
    client: &reqwest::Client,
    nginx: SocketAddr,
    route: &Route,
    pages: &mut Pages,
    n: usize,
) {
    for _ in 0..n {
        let body = match &pages.cursor {
            None => route.json(PAGE),
            Some(cursor) => json!({"cursor": cursor, "robot_id": route.robot_id, "count": PAGE}),
        };
        let response = client
            .post(format!("http://{nginx}/v1/plans"))
            .json(&body)
            .send()
            .await
            .expect("a page through nginx");
        let status = response.status();
        let upstream = response
            .headers()
            .get("x-upstream")
            .and_then(|v| v.to_str().ok())
            .map(str::to_owned);
        let text = response.text().await.expect("a page's body");
        assert_eq!(status, 200, "a page through nginx: {text}");
        let upstream = upstream.expect("nginx adds X-Upstream to every response");
        pages.retried += usize::from(upstream.contains(','));
        pages.served_by.push(served_by(&upstream));
        let page: Value = serde_json::from_str(&text).expect("a JSON page");
        pages.waypoints.extend(
            page["waypoints"]
                .as_array()
                .expect("waypoints")
                .iter()
                .map(|w| {
                    (
                        w["index"].as_u64().unwrap(),
                        w["x"].as_f64().unwrap().to_bits(),
                        w["y"].as_f64().unwrap().to_bits(),
                    )
                }),
        );
        pages.cursor = Some(
            page["next"]["cursor"]
                .as_str()
                .expect("next.cursor")
                .to_owned(),
        );
    }
}

// ---------------------------------------------------------------------------

/// How the replica serving session 0 goes away.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Failure {
    /// SIGKILL: its connections are cut without a word.
    Killed,
    /// SIGTERM: it drains and ends its sessions itself, with UNAVAILABLE
    /// and a resume point, then exits.
    Terminated,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Failure::Killed => "killed",
            Failure::Terminated => "terminated",
        })
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs nginx; .ci/run runs it (.ci/failover)"]
async fn a_killed_replica_loses_no_waypoint() {
    a_failed_replica_loses_no_waypoint(Failure::Killed).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs nginx; .ci/run runs it (.ci/failover)"]
async fn a_terminated_replica_loses_no_waypoint() {
    a_failed_replica_loses_no_waypoint(Failure::Terminated).await;
}

async fn a_failed_replica_loses_no_waypoint(failure: Failure) {
    let scratch = Scratch::new();
    let mut replicas: Vec<Replica> = (0..REPLICAS).map(|i| start_replica(&scratch, i)).collect();
    let mut nginx = start_nginx(&scratch, &replicas);
    let grpc_names: Vec<String> = replicas.iter().map(|r| r.grpc.to_string()).collect();
    let http_names: Vec<String> = replicas.iter().map(|r| r.http.to_string()).collect();

    let channel = Endpoint::from_shared(format!("http://{}", nginx.grpc))
        .unwrap()
        .connect()
        .await
        .expect("connecting to nginx's gRPC port");
    let routes = routes();
    let (paused_tx, mut paused_rx) = mpsc::channel(routes.len());
    let (killed_tx, killed_rx) = watch::channel(false);
    let sessions: Vec<_> = routes
        .iter()
        .enumerate()
        .map(|(n, route)| {
            tokio::spawn(patrol(
                PatrolPlannerClient::new(channel.clone()),
                n,
                route.clone(),
                Rendezvous {
                    paused: paused_tx.clone(),
                    killed: killed_rx.clone(),
                },
            ))
        })
        .collect();
    drop(paused_tx);

    let http = reqwest::Client::new();
    let http_route = http_route();
    let mut pages = Pages {
        waypoints: Vec::new(),
        cursor: None,
        served_by: Vec::new(),
        retried: 0,
    };
    http_pages(&http, nginx.http, &http_route, &mut pages, HTTP_PAGES).await;

    // Every session has its first batches and waits: kill the replica that
    // serves session 0.
    let mut first_served_by = vec![String::new(); routes.len()];
    for _ in 0..routes.len() {
        let (n, upstream) = tokio::time::timeout(MESSAGE_BOUND, paused_rx.recv())
            .await
            .expect("every session reaches the kill point")
            .expect("sessions report before they end");
        first_served_by[n] = upstream;
    }
    let victim = grpc_names
        .iter()
        .position(|g| *g == first_served_by[0])
        .unwrap_or_else(|| {
            panic!(
                "session 0 was served by {} of {grpc_names:?}",
                first_served_by[0]
            )
        });
    match failure {
        Failure::Killed => replicas[victim].process.kill(),
        Failure::Terminated => {
            // Released only once the replica has exited, so that no resume
            // can reach it while it closes.
            let status = replicas[victim].process.terminate();
            assert!(
                status.success(),
                "replica {victim} exited with {status} on SIGTERM; its log:\n{}",
                replicas[victim].process.log_text()
            );
        }
    }
    nginx.process.check_alive();
    killed_tx.send(true).unwrap();

    let pages_before_kill = pages.served_by.len();
    http_pages(&http, nginx.http, &http_route, &mut pages, HTTP_PAGES).await;

    let mut outcomes = Vec::new();
    for session in sessions {
        outcomes.push(session.await.expect("a session task"));
    }

    // The report.
    let references: Vec<Vec<Bits>> = routes.iter().map(|r| r.reference(TOTAL)).collect();
    let mut interrupted = 0;
    let mut resumed = 0;
    let (mut lost, mut duplicated, mut mismatched) = (0, 0, 0);
    let mut breaks = BTreeSet::new();
    for (outcome, want) in outcomes.iter().zip(&references) {
        let (l, d, m) = compare(&outcome.received, want);
        lost += l;
        duplicated += d;
        mismatched += m;
        if outcome.served_by.len() > 1 || !outcome.breaks.is_empty() {
            interrupted += 1;
            resumed += usize::from(outcome.finished);
        }
        breaks.extend(outcome.breaks.iter().cloned());
    }
    let http_replicas: BTreeSet<&String> = pages.served_by.iter().collect();
    println!(
        "failover ({failure}): sessions {}, interrupted {interrupted}, resumed {resumed}, \
         waypoints lost {lost}, duplicated {duplicated}, mismatched {mismatched}; \
         http pages {} over {} replicas",
        routes.len(),
        pages.served_by.len(),
        http_replicas.len(),
    );
    println!(
        "failover ({failure}): replica {victim} of {REPLICAS}, which served {} sessions; \
         the cut sessions saw {breaks:?}; nginx passed over the dead replica for \
         {} resumes and {} http pages",
        first_served_by
            .iter()
            .filter(|s| **s == grpc_names[victim])
            .count(),
        outcomes.iter().map(|o| o.retried).sum::<usize>(),
        pages.retried,
    );

    // Exactly the sessions on the killed replica broke, and each resumed
    // elsewhere; the others ran on one connection.
    for (n, outcome) in outcomes.iter().enumerate() {
        let on_victim = outcome.served_by[0] == grpc_names[victim];
        assert!(
            outcome.finished,
            "session {n} did not finish: {:?}",
            outcome.breaks
        );
        if on_victim {
            // One cut, then one resume that the first survivor accepted:
            // nginx passes over the dead replica itself, and a refused
            // resume would mean the replicas are not interchangeable.
            assert_eq!(outcome.breaks.len(), 1, "session {n}: {:?}", outcome.breaks);
            assert_eq!(
                outcome.served_by.len(),
                2,
                "session {n}: {:?}",
                outcome.served_by
            );
            assert_ne!(outcome.served_by[1], grpc_names[victim], "session {n}");
            if failure == Failure::Terminated {
                // The replica's own word, passed on by nginx.
                assert!(
                    outcome.breaks[0].starts_with("Unavailable"),
                    "session {n}: {:?}",
                    outcome.breaks
                );
            }
        } else {
            assert_eq!(
                outcome.served_by.len(),
                1,
                "session {n}: {:?}",
                outcome.breaks
            );
        }
    }
    assert!(interrupted >= 1);
    assert_eq!(resumed, interrupted);
    assert_eq!((lost, duplicated, mismatched), (0, 0, 0));
    for ((outcome, want), route) in outcomes.iter().zip(&references).zip(&routes) {
        assert!(outcome.received == *want, "{} out of order", route.robot_id);
    }

    // HTTP: round-robin over all three before the kill, only the survivors
    // after it, and the pages joined are the plan.
    let before: BTreeSet<&String> = pages.served_by[..pages_before_kill].iter().collect();
    assert_eq!(before.len(), REPLICAS, "{:?}", pages.served_by);
    let after: BTreeSet<&String> = pages.served_by[pages_before_kill..].iter().collect();
    assert!(
        !after.contains(&http_names[victim]),
        "{:?}",
        pages.served_by
    );
    assert_eq!(after.len(), REPLICAS - 1, "{:?}", pages.served_by);
    let want = http_route.reference(PAGE * pages.served_by.len() as u64);
    assert_eq!(compare(&pages.waypoints, &want), (0, 0, 0));
    assert!(pages.waypoints == want, "http pages out of order");

    // The survivors and nginx are still running; passed: drop the logs.
    for (i, replica) in replicas.iter_mut().enumerate() {
        if i != victim {
            replica.process.check_alive();
        }
    }
    nginx.process.check_alive();
    drop(nginx);
    drop(replicas);
    let _ = fs::remove_dir_all(&scratch.0);
}

/// The counts the report rests on.
#[test]
fn compare_counts_lost_duplicated_and_mismatched_waypoints() {
    let want: Vec<Bits> = (0..6).map(|i| (i, 10 + i, 20 + i)).collect();
    assert_eq!(compare(&want, &want), (0, 0, 0));
    let mut got = want.clone();
    got.remove(4);
    got.insert(2, want[1]);
    got[0].1 ^= 1;
    got.push((9, 0, 0));
    assert_eq!(compare(&got, &want), (1, 1, 2));
}
