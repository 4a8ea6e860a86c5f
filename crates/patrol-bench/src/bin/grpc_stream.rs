//! `StreamWaypoints` throughput on one stream over loopback, beside the
//! framework's ceiling, in one process and one run.
//!
//! Starts the real service ([`Application::build`] on 127.0.0.1:0, a fixed
//! cursor key) and a minimal tonic server implementing the same
//! `PatrolPlanner` trait whose `StreamWaypoints` sends, as fast as tonic
//! takes them, clones of pre-built responses: the service's own first
//! batch of the requested size, and its first batch with a cursor, where
//! the service sends one (on every batch by default, or every
//! `cursor_every` waypoints), so the same number of waypoints and cursors
//! of the same length (the framework's ceiling). A second such server sends
//! the same clones the way the service sends its batches, from a producer on
//! the blocking pool through a channel of `stream_buffer` messages, which
//! separates what the hand-off between threads costs from what producing a
//! batch costs. For each batch size it streams a fixed number of waypoints
//! from each server in turn, `--rounds` times, and prints the median
//! waypoints/s of each and the ratio of the service to the ceiling. It also
//! times the producer's parts without any transport, in CPU time: planning,
//! building the batch message, and sealing the cursor.
//!
//! ```sh
//! cargo run --release --example grpc_stream -- --rounds 3
//! ```

use std::collections::BTreeMap;
use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use anyhow::{Context as _, bail};
use clap::Parser;
use patrol::domain::Limits;
use patrol::domain::plan::{Finiteness, PlanSpec};
use patrol::grpc::pb::patrol_planner_client::PatrolPlannerClient;
use patrol::grpc::pb::patrol_planner_server::{PatrolPlanner, PatrolPlannerServer};
use patrol::grpc::service::BoxStream;
use patrol::grpc::{convert, pb};
use patrol::service::stream::{BatchSource as _, PlanSource};
use patrol::{Application, Config, session};
use tokio::net::TcpListener;
use tokio::sync::mpsc;
use tokio_stream::wrappers::{ReceiverStream, TcpListenerStream};
use tonic::transport::{Channel, Server};
use tonic::{Request, Response, Status, Streaming};

/// A fixed cursor key, so every run seals the same cursors. Not a secret:
/// it exists only in this benchmark.
const KEYS: &str = "1:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=";
const ROBOT: &str = "bench-robot";

#[derive(Debug, Parser)]
struct Args {
    /// Measurements of each server per batch size; the median is reported.
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// Batch sizes.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 64, 1024])]
    sizes: Vec<u32>,
    /// Waypoints streamed per measurement at each batch size, in order.
    #[arg(long, value_delimiter = ',', default_values_t = [2_000_000, 10_000_000, 10_000_000])]
    waypoints: Vec<u64>,
    /// The requests' `cursor_every`s, each measured at every batch size: 1
    /// (the default, a cursor on every batch) and a gateway's sparser one.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 4096])]
    cursor_every: Vec<u32>,
}

/// The plan every stream follows: the integration tests' circle, `fit`,
/// endless.
fn plan() -> pb::PlanRequest {
    pb::PlanRequest {
        contour: Some(pb::Contour {
            shape: Some(pb::contour::Shape::Circle(pb::Circle {
                center: Some(pb::Point { x: 1.0, y: -2.0 }),
                radius: 5.0,
                theta0: 0.25,
                direction: pb::Direction::Unspecified as i32,
                ..Default::default()
            })),
        }),
        sampling: Some(pb::plan_request::Sampling::Samples(40)),
        vicinity: Some(pb::Vicinity {
            diameter: Some(1.6),
            adaptation: pb::Adaptation::Fit as i32,
            orientation: pb::Orientation::Fixed as i32,
        }),
        chaos: Some(pb::Chaos {
            a: Some(1.4),
            b: Some(0.3),
            seed: Some(pb::Seed {
                source: Some(pb::seed::Source::State(pb::HenonState { x: 0.1, y: 0.1 })),
            }),
            reseed_every: None,
        }),
        extent: None,
        resume: None,
        robot_id: ROBOT.into(),
        ..Default::default()
    }
}

fn request(batch_size: u32, cursor_every: u32) -> pb::StreamWaypointsRequest {
    pb::StreamWaypointsRequest {
        plan: Some(plan()),
        batch_size: Some(batch_size),
        cursor_every: Some(cursor_every),
    }
}

/// The service's first batch of a size, and its first batch with a cursor.
#[derive(Clone)]
struct Template {
    plain: pb::StreamWaypointsResponse,
    sealed: pb::StreamWaypointsResponse,
}

impl Template {
    /// Endless clones, with a cursor where the service puts one: once
    /// `cursor_every` waypoints have gone out since the last.
    fn messages(self, cursor_every: u64) -> impl Iterator<Item = pb::StreamWaypointsResponse> {
        let size = self.plain.batch.as_ref().map_or(0, |b| b.x.len() as u64);
        let mut uncovered = 0;
        std::iter::from_fn(move || {
            uncovered += size;
            Some(if uncovered >= cursor_every {
                uncovered = 0;
                self.sealed.clone()
            } else {
                self.plain.clone()
            })
        })
    }
}

/// The framework's ceiling: `StreamWaypoints` answers with clones of
/// pre-built responses per batch size, endlessly; with `stream_buffer`, from
/// a producer on the blocking pool through a channel of that many messages,
/// as the service does. Nothing else is served.
struct Ceiling {
    templates: Arc<BTreeMap<(u32, u32), Template>>,
    stream_buffer: Option<usize>,
}

type Unimplemented<T> = tokio_stream::Empty<Result<T, Status>>;

#[tonic::async_trait]
impl PatrolPlanner for Ceiling {
    async fn plan(
        &self,
        _: Request<pb::PlanRequest>,
    ) -> Result<Response<pb::PlanResponse>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    async fn plan_fleet(
        &self,
        _: Request<pb::PlanFleetRequest>,
    ) -> Result<Response<pb::PlanFleetResponse>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    type StreamWaypointsStream = BoxStream<pb::StreamWaypointsResponse>;

    async fn stream_waypoints(
        &self,
        request: Request<pb::StreamWaypointsRequest>,
    ) -> Result<Response<Self::StreamWaypointsStream>, Status> {
        let size = request.get_ref().batch_size.unwrap_or(1024);
        let cursor_every = request.get_ref().cursor_every.unwrap_or(1);
        let template = self
            .templates
            .get(&(size, cursor_every))
            .ok_or_else(|| Status::invalid_argument("no template of this batch size"))?
            .clone();
        let Some(buffer) = self.stream_buffer else {
            return Ok(Response::new(Box::pin(tokio_stream::iter(
                template.messages(cursor_every.into()).map(Ok),
            ))));
        };
        let (tx, rx) = mpsc::channel(buffer);
        tokio::task::spawn_blocking(move || {
            // Until the client goes away.
            for message in template.messages(cursor_every.into()) {
                if tx.blocking_send(Ok(message)).is_err() {
                    return;
                }
            }
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }

    type SimulateStream = Unimplemented<pb::SimulateResponse>;

    async fn simulate(
        &self,
        _: Request<pb::SimulateRequest>,
    ) -> Result<Response<Self::SimulateStream>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    type PatrolStream = Unimplemented<pb::PatrolResponse>;

    async fn patrol(
        &self,
        _: Request<Streaming<pb::PatrolRequest>>,
    ) -> Result<Response<Self::PatrolStream>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    async fn lyapunov(
        &self,
        _: Request<pb::LyapunovRequest>,
    ) -> Result<Response<pb::LyapunovResponse>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    async fn bifurcation(
        &self,
        _: Request<pb::BifurcationRequest>,
    ) -> Result<Response<pb::BifurcationResponse>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    async fn predictability(
        &self,
        _: Request<pb::PredictabilityRequest>,
    ) -> Result<Response<pb::PredictabilityResponse>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    async fn vicinity_sweep(
        &self,
        _: Request<pb::VicinitySweepRequest>,
    ) -> Result<Response<pb::VicinitySweepResponse>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    async fn surveillance(
        &self,
        _: Request<pb::SurveillanceRequest>,
    ) -> Result<Response<pb::SurveillanceResponse>, Status> {
        Err(Status::unimplemented("baseline server"))
    }
}

/// Serves [`Ceiling`] with the service's own transport settings.
async fn start_ceiling(
    config: &Config,
    templates: Arc<BTreeMap<(u32, u32), Template>>,
    stream_buffer: Option<usize>,
) -> anyhow::Result<std::net::SocketAddr> {
    let listener = TcpListener::bind("127.0.0.1:0").await?;
    let addr = listener.local_addr()?;
    let service = PatrolPlannerServer::new(Ceiling {
        templates,
        stream_buffer,
    })
    .max_decoding_message_size(config.grpc_max_message_bytes)
    .max_encoding_message_size(config.grpc_max_message_bytes);
    let server = Server::builder()
        .http2_keepalive_interval(Some(Duration::from_millis(
            config.grpc_keepalive_interval_ms,
        )))
        .http2_keepalive_timeout(Some(Duration::from_millis(
            config.grpc_keepalive_timeout_ms,
        )))
        .max_concurrent_streams(Some(config.grpc_max_concurrent_streams))
        .concurrency_limit_per_connection(config.grpc_concurrency_per_connection)
        .tcp_nodelay(true)
        .add_service(service)
        .serve_with_incoming(TcpListenerStream::new(listener));
    tokio::spawn(server);
    Ok(addr)
}

/// Streams `waypoints` waypoints in batches of `batch_size` and returns the
/// rate, in waypoints per second, from the call to the last batch. Every
/// batch must be full, with a cursor where `cursor_every` puts one;
/// with `check_indices`, the batches must follow each other without a gap.
async fn measure(
    client: &mut PatrolPlannerClient<Channel>,
    batch_size: u32,
    cursor_every: u32,
    waypoints: u64,
    check_indices: bool,
) -> anyhow::Result<f64> {
    let started = Instant::now();
    let mut stream = client
        .stream_waypoints(request(batch_size, cursor_every))
        .await?
        .into_inner();
    let (mut received, mut uncovered) = (0u64, 0u64);
    while received < waypoints {
        let message = stream.message().await?.context("the stream ended early")?;
        let batch = message.batch.context("a response without a batch")?;
        if check_indices && batch.first_index != received {
            bail!(
                "batch at index {} where {received} was expected",
                batch.first_index
            );
        }
        if batch.x.len() != batch_size as usize {
            bail!("a batch of {} waypoints", batch.x.len());
        }
        received += batch.x.len() as u64;
        uncovered += batch.x.len() as u64;
        if message.cursor.is_empty() == (uncovered >= u64::from(cursor_every)) {
            bail!("a cursor where none was due, or none where one was, at {received}");
        }
        if !message.cursor.is_empty() {
            uncovered = 0;
        }
    }
    let elapsed = started.elapsed();
    drop(stream);
    Ok(received as f64 / elapsed.as_secs_f64())
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

/// CPU time this thread has run, from `/proc/thread-self/schedstat`
/// (nanoseconds), so that the other processes on the machine do not count.
fn thread_cpu() -> Duration {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    let ns = stat
        .split_whitespace()
        .next()
        .and_then(|t| t.parse().ok())
        .unwrap_or(0);
    Duration::from_nanos(ns)
}

/// Mean CPU time of `f` over enough calls to take about 0.3 s of CPU.
fn time_per_call(mut f: impl FnMut()) -> Duration {
    let mut calls = 1u32;
    loop {
        let started = thread_cpu();
        for _ in 0..calls {
            f();
        }
        let elapsed = thread_cpu().saturating_sub(started);
        if elapsed > Duration::from_millis(300) || calls >= 1 << 24 {
            return elapsed / calls;
        }
        calls *= 4;
    }
}

/// The producer's parts, without transport: per batch of `batch_size`, the
/// planner's waypoints (as the stream's source fills a batch), the batch message, and the sealed cursor.
fn producer_parts(config: &Config, batch_size: usize) -> anyhow::Result<[Duration; 3]> {
    let keys = config.cursor_key_ring()?.context("a cursor key")?;
    let (wire, _) = convert::plan_request(&plan())?;
    let spec = PlanSpec::parse(
        &wire,
        &Limits::from_config(config).map_err(anyhow::Error::msg)?,
        Finiteness::MayBeEndless,
    )?;
    let plan_bytes = session::plan_bytes(&wire);
    let mut source = PlanSource::new(&spec);
    let mut waypoints = Vec::with_capacity(batch_size);
    let plan = time_per_call(|| {
        waypoints.clear();
        assert!(
            source.fill(&mut waypoints, batch_size).is_none(),
            "an endless plan"
        );
        black_box(&waypoints);
    });
    let message = time_per_call(|| {
        black_box(convert::batch(black_box(&waypoints)));
    });
    let state = source.planner().state();
    let now = SystemTime::now();
    let seal = time_per_call(|| {
        black_box(session::seal_plan_cursor(&keys, ROBOT, &plan_bytes, state, None, now).unwrap());
    });
    Ok([plan, message, seal])
}

/// The three steps of sealing one cursor of `payload` bytes for a robot id
/// of `robot_len` bytes, as `KeyRing::seal_parts` takes them: the synthetic
/// nonce (HMAC-SHA-256 over the associated data and the payload), the
/// XChaCha20-Poly1305 encryption, and the base64url text.
fn sealing_steps(payload: usize, robot_len: usize) -> [Duration; 3] {
    use base64::Engine as _;
    use chacha20poly1305::aead::{AeadInPlace as _, KeyInit as _};
    use hmac::Mac as _;
    let aad = vec![3u8; 16 + 13 + robot_len];
    let mut bytes = vec![7u8; payload];
    let keyed =
        <hmac::Hmac<sha2::Sha256> as hmac::Mac>::new_from_slice(&[1; 32]).expect("any key length");
    let hmac = time_per_call(|| {
        let mut mac = keyed.clone();
        mac.update(&aad);
        mac.update(black_box(&bytes));
        black_box(mac.finalize());
    });
    let aead = chacha20poly1305::XChaCha20Poly1305::new(&[2; 32].into());
    let nonce = chacha20poly1305::XNonce::from([5; 24]);
    let encrypt = time_per_call(|| {
        black_box(
            aead.encrypt_in_place_detached(&nonce, &aad, black_box(&mut bytes))
                .expect("a short payload"),
        );
    });
    let sealed = vec![9u8; 13 + 24 + payload + 16];
    let text = time_per_call(|| {
        black_box(base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(black_box(&sealed)));
    });
    [hmac, encrypt, text]
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.sizes.len() != args.waypoints.len() || args.rounds == 0 {
        bail!("give one waypoint count per batch size, and at least one round");
    }
    let config = Config {
        http_addr: "127.0.0.1:0".parse()?,
        grpc_addr: "127.0.0.1:0".parse()?,
        cursor_keys: KEYS.parse()?,
        ..Config::default()
    };
    config.validate()?;
    let app = Application::build(config.clone()).await?;
    let service_addr = app.grpc_addr();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(app.run_until(async move {
        let _ = stopped.await;
    }));
    let mut service = PatrolPlannerClient::connect(format!("http://{service_addr}")).await?;

    // The ceiling sends the service's own first batch of each size, and
    // its first with a cursor.
    let mut templates = BTreeMap::new();
    for &size in &args.sizes {
        for &every in &args.cursor_every {
            let mut stream = service
                .stream_waypoints(request(size, every))
                .await?
                .into_inner();
            let plain = stream.message().await?.context("a first batch")?;
            let mut sealed = plain.clone();
            while sealed.cursor.is_empty() {
                sealed = stream.message().await?.context("a batch with a cursor")?;
            }
            templates.insert((size, every), Template { plain, sealed });
        }
    }
    let templates = Arc::new(templates);
    let ceiling_addr = start_ceiling(&config, Arc::clone(&templates), None).await?;
    let mut ceiling = PatrolPlannerClient::connect(format!("http://{ceiling_addr}")).await?;
    let channel_addr =
        start_ceiling(&config, Arc::clone(&templates), Some(config.stream_buffer)).await?;
    let mut channel = PatrolPlannerClient::connect(format!("http://{channel_addr}")).await?;

    println!("load average before: {}", loadavg());
    println!();
    println!(
        "| batch size | cursor_every | cursor bytes | waypoints per run | service (M waypoints/s) | ceiling (M waypoints/s) | ceiling through a thread and channel (M waypoints/s) | service / ceiling | per round |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for (&size, &waypoints) in args.sizes.iter().zip(&args.waypoints) {
        let waypoints = waypoints.div_ceil(u64::from(size)) * u64::from(size);
        for &every in &args.cursor_every {
            let (mut ours, mut theirs, mut handed, mut ratios) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for _ in 0..args.rounds {
                let a = measure(&mut service, size, every, waypoints, true).await?;
                let b = measure(&mut ceiling, size, every, waypoints, false).await?;
                let c = measure(&mut channel, size, every, waypoints, false).await?;
                ours.push(a);
                theirs.push(b);
                handed.push(c);
                ratios.push(format!("{:.2}", a / b));
            }
            let (a, b, c) = (median(&mut ours), median(&mut theirs), median(&mut handed));
            println!(
                "| {size} | {every} | {} | {waypoints} | {:.3} | {:.3} | {:.3} | {:.2} | {} |",
                templates[&(size, every)].sealed.cursor.len(),
                a / 1e6,
                b / 1e6,
                c / 1e6,
                a / b,
                ratios.join(", ")
            );
        }
    }
    println!();
    println!("load average after the streams: {}", loadavg());
    println!();
    println!("Producer per batch, without transport (CPU time of one thread):");
    println!();
    println!(
        "| batch size | planning | batch message | sealing the cursor | producer alone (M waypoints/s) |"
    );
    println!("|---:|---:|---:|---:|---:|");
    for &size in &args.sizes {
        let [plan, message, seal] = producer_parts(&config, size as usize)?;
        let total = plan + message + seal;
        println!(
            "| {size} | {:.2} µs | {:.2} µs | {:.2} µs | {:.2} |",
            plan.as_secs_f64() * 1e6,
            message.as_secs_f64() * 1e6,
            seal.as_secs_f64() * 1e6,
            f64::from(size) / total.as_secs_f64() / 1e6
        );
    }
    let (wire, _) = convert::plan_request(&plan())?;
    let payload = 33 + session::plan_bytes(&wire).len();
    let [hmac, encrypt, text] = sealing_steps(payload, ROBOT.len());
    println!();
    println!(
        "Sealing one cursor ({payload} payload bytes): HMAC-SHA-256 nonce {:.2} µs, XChaCha20-Poly1305 {:.2} µs, base64url {:.2} µs (CPU time).",
        hmac.as_secs_f64() * 1e6,
        encrypt.as_secs_f64() * 1e6,
        text.as_secs_f64() * 1e6
    );
    println!();
    println!("load average at the end: {}", loadavg());

    drop((service, ceiling, channel));
    let _ = stop.send(());
    server.await??;
    Ok(())
}
