//! The memory of many idle `Patrol` sessions, measured on a running server.
//!
//! `client` opens `--sessions` sessions over `--channels` HTTP/2 connections
//! to the server at `--addr`, each started with a window of `--window`
//! waypoints and left idle once its first batch has arrived, and reads the
//! server's resident set (`VmRSS` in `/proc/PID/status`) before connecting,
//! with the connections open, with every session open, and after closing them
//! all.
//!
//! `baseline` serves the framework's floor: a tonic server implementing the
//! same `PatrolPlanner` trait whose `Patrol` reads the first message, answers
//! with one pre-built batch of `--window` waypoints and a cursor of
//! `--cursor-len` characters, then holds the call open, reading and ignoring
//! what the robot sends, until the robot closes it. Its other methods are
//! unimplemented.
//!
//! Run by `bench/sessions.sh`, which starts each server as its own process.

use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use clap::{Parser, Subcommand};
use patrol::Config;
use patrol::grpc::pb;
use pb::patrol_planner_client::PatrolPlannerClient;
use pb::patrol_planner_server::{PatrolPlanner, PatrolPlannerServer};
use tokio::sync::{Semaphore, mpsc, watch};
use tokio::task::JoinSet;
use tokio_stream::Stream;
use tokio_stream::wrappers::{ReceiverStream, TcpListenerStream};
use tonic::transport::{Channel, Endpoint, Server};
use tonic::{Request, Response, Status, Streaming};

#[derive(Debug, Parser)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Opens the sessions and reads the server's memory.
    Client(ClientArgs),
    /// Serves the framework's floor: idle calls holding one batch's worth.
    Baseline(BaselineArgs),
}

#[derive(Debug, clap::Args)]
struct BaselineArgs {
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1:0")]
    listen: String,
    /// Waypoints in the batch each session is sent.
    #[arg(long, default_value_t = 16)]
    window: usize,
    /// Length of the batch's cursor, in characters (the service's own for
    /// the client's plan).
    #[arg(long, default_value_t = 515)]
    cursor_len: usize,
}

#[derive(Debug, clap::Args)]
struct ClientArgs {
    /// The server's gRPC address.
    #[arg(long)]
    addr: String,
    /// The server's process id, to read its memory.
    #[arg(long)]
    server_pid: u32,
    /// Sessions to open.
    #[arg(long, default_value_t = 10_000)]
    sessions: usize,
    /// HTTP/2 connections they share.
    #[arg(long, default_value_t = 10)]
    channels: usize,
    /// Window of each session, in waypoints (the size of its first batch).
    #[arg(long, default_value_t = 16)]
    window: u32,
    /// Sessions being opened at once: under the service's default
    /// `concurrency_limit` of 64, which opening calls count against.
    #[arg(long, default_value_t = 48)]
    opening: usize,
    /// Time the sessions are held idle before the measurement, in seconds.
    #[arg(long, default_value_t = 2)]
    settle_seconds: u64,
}

/// `(VmRSS, VmHWM)` of a process, in KiB.
fn memory_kib(pid: u32) -> anyhow::Result<(u64, u64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))
        .with_context(|| format!("reading /proc/{pid}/status"))?;
    let field = |name: &str| -> anyhow::Result<u64> {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .with_context(|| format!("no {name} in /proc/{pid}/status"))
    };
    Ok((field("VmRSS:")?, field("VmHWM:")?))
}

fn mib(kib: u64) -> f64 {
    kib as f64 / 1024.0
}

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
        robot_id: String::new(),
        ..Default::default()
    }
}

/// Opens one session, waits for its first batch, then holds it until
/// `close` changes.
async fn session(
    mut client: PatrolPlannerClient<Channel>,
    robot: usize,
    window: u32,
    opening: Arc<Semaphore>,
    opened: Arc<AtomicU64>,
    cursor_len: Arc<AtomicU64>,
    mut close: watch::Receiver<bool>,
) -> anyhow::Result<()> {
    let permit = opening.acquire_owned().await?;
    let (tx, outbound) = mpsc::channel(1);
    tx.send(pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Start(pb::PatrolStart {
            robot_id: format!("robot-{robot}"),
            plan: Some(plan()),
            window,
            ..Default::default()
        })),
    })
    .await?;
    let mut inbound = client
        .patrol(ReceiverStream::new(outbound))
        .await?
        .into_inner();
    let first = inbound
        .message()
        .await?
        .context("the session ended before its first batch")?;
    let batch = first.batch.context("a response without a batch")?;
    if batch.x.len() != window as usize || first.cursor.is_empty() {
        bail!(
            "robot {robot}: a first batch of {} waypoints",
            batch.x.len()
        );
    }
    drop(permit);
    cursor_len.store(first.cursor.len() as u64, Ordering::Relaxed);
    opened.fetch_add(1, Ordering::Relaxed);
    // Idle: no progress is reported, so the server has nothing to send.
    let _ = close.wait_for(|c| *c).await;
    drop(tx);
    drop(inbound);
    Ok(())
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Client(args) => client(args).await,
        Command::Baseline(args) => baseline(args).await,
    }
}

async fn client(args: ClientArgs) -> anyhow::Result<()> {
    let pid = args.server_pid;
    let (idle, _) = memory_kib(pid)?;

    let mut channels = Vec::with_capacity(args.channels);
    for _ in 0..args.channels {
        // One `connect` per channel: each is its own HTTP/2 connection.
        let channel = Endpoint::from_shared(format!("http://{}", args.addr))?
            .connect()
            .await
            .with_context(|| format!("connecting to {}", args.addr))?;
        channels.push(PatrolPlannerClient::new(channel));
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (connected, _) = memory_kib(pid)?;

    let opening = Arc::new(Semaphore::new(args.opening));
    let opened = Arc::new(AtomicU64::new(0));
    let cursor_len = Arc::new(AtomicU64::new(0));
    let (close, closed) = watch::channel(false);
    let mut tasks = JoinSet::new();
    let started = Instant::now();
    for robot in 0..args.sessions {
        tasks.spawn(session(
            channels[robot % args.channels].clone(),
            robot,
            args.window,
            Arc::clone(&opening),
            Arc::clone(&opened),
            Arc::clone(&cursor_len),
            closed.clone(),
        ));
    }
    // Every session has its first batch, or one has failed.
    while opened.load(Ordering::Relaxed) < args.sessions as u64 {
        if let Some(done) = tasks.try_join_next() {
            done??;
            bail!("a session ended before the measurement");
        }
        if started.elapsed() > Duration::from_secs(120) {
            bail!(
                "only {} sessions opened in 120 s",
                opened.load(Ordering::Relaxed)
            );
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let open_time = started.elapsed();
    tokio::time::sleep(Duration::from_secs(args.settle_seconds)).await;
    let (holding, peak) = memory_kib(pid)?;

    close.send_replace(true);
    while let Some(done) = tasks.join_next().await {
        done??;
    }
    drop(channels);
    tokio::time::sleep(Duration::from_secs(args.settle_seconds)).await;
    let (after, _) = memory_kib(pid)?;

    let n = args.sessions as f64;
    println!(
        "{} sessions over {} connections, window {}, cursors of {} characters, opened in {:.2} s",
        args.sessions,
        args.channels,
        args.window,
        cursor_len.load(Ordering::Relaxed),
        open_time.as_secs_f64()
    );
    println!();
    println!("| server VmRSS | MiB |");
    println!("|---|---:|");
    println!("| idle, before connecting | {:.1} |", mib(idle));
    println!(
        "| {} connections open | {:.1} |",
        args.channels,
        mib(connected)
    );
    println!(
        "| {} idle sessions open | {:.1} |",
        args.sessions,
        mib(holding)
    );
    println!("| peak (VmHWM) | {:.1} |", mib(peak));
    println!(
        "| every session and connection closed | {:.1} |",
        mib(after)
    );
    println!();
    println!(
        "sessions' cost: {:.1} MiB for {} sessions, {:.1} KiB each",
        mib(holding.saturating_sub(connected)),
        args.sessions,
        holding.saturating_sub(connected) as f64 / n
    );
    Ok(())
}

/// The framework's floor for an idle session.
struct Floor {
    first: pb::PatrolResponse,
}

/// Sends `first`, then polls the robot's messages, ignoring them, until the
/// robot ends the call.
struct Hold {
    first: Option<pb::PatrolResponse>,
    inbound: Streaming<pb::PatrolRequest>,
}

impl Stream for Hold {
    type Item = Result<pb::PatrolResponse, Status>;

    fn poll_next(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Self::Item>> {
        if let Some(first) = self.first.take() {
            return Poll::Ready(Some(Ok(first)));
        }
        loop {
            match Pin::new(&mut self.inbound).poll_next(cx) {
                Poll::Ready(Some(Ok(_))) => {}
                Poll::Ready(Some(Err(_)) | None) => return Poll::Ready(None),
                Poll::Pending => return Poll::Pending,
            }
        }
    }
}

type Unimplemented<T> = tokio_stream::Empty<Result<T, Status>>;

#[tonic::async_trait]
impl PatrolPlanner for Floor {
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

    type StreamWaypointsStream = Unimplemented<pb::StreamWaypointsResponse>;

    async fn stream_waypoints(
        &self,
        _: Request<pb::StreamWaypointsRequest>,
    ) -> Result<Response<Self::StreamWaypointsStream>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    type SimulateStream = Unimplemented<pb::SimulateResponse>;

    async fn simulate(
        &self,
        _: Request<pb::SimulateRequest>,
    ) -> Result<Response<Self::SimulateStream>, Status> {
        Err(Status::unimplemented("baseline server"))
    }

    type PatrolStream = Hold;

    async fn patrol(
        &self,
        request: Request<Streaming<pb::PatrolRequest>>,
    ) -> Result<Response<Self::PatrolStream>, Status> {
        let mut inbound = request.into_inner();
        inbound
            .message()
            .await?
            .ok_or_else(|| Status::failed_precondition("no first message"))?;
        Ok(Response::new(Hold {
            first: Some(self.first.clone()),
            inbound,
        }))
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

/// Serves [`Floor`] with the service's transport settings, logging its
/// address the way the service does, until SIGINT or SIGTERM.
async fn baseline(args: BaselineArgs) -> anyhow::Result<()> {
    let config = Config::default();
    let listener = tokio::net::TcpListener::bind(&args.listen).await?;
    let addr = listener.local_addr()?;
    let first = pb::PatrolResponse {
        batch: Some(pb::WaypointBatch {
            first_index: 0,
            x: (0..args.window).map(|i| i as f64 * 0.5).collect(),
            y: (0..args.window).map(|i| i as f64 * -0.25).collect(),
            ..Default::default()
        }),
        cursor: "A".repeat(args.cursor_len),
        ..Default::default()
    };
    let service = PatrolPlannerServer::new(Floor { first })
        .max_decoding_message_size(config.grpc_max_message_bytes)
        .max_encoding_message_size(config.grpc_max_message_bytes);
    eprintln!("serving gRPC local_addr={addr}");
    Server::builder()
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
        .serve_with_incoming_shutdown(
            TcpListenerStream::new(listener),
            patrol::startup::shutdown_signal(),
        )
        .await?;
    Ok(())
}
