//! The command line: `patrol serve` (the default) and offline commands that
//! read the same JSON as the HTTP API and write any representation, through
//! the same code as the handlers.

use std::collections::BTreeMap;
use std::io::{Read as _, Write as _};
use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::config::{CONFIG_FILE_ENV, Config, ConfigLayer};
use crate::domain::Limits;
use crate::error::ServiceError;
use crate::render::{self, Format, Nav2Message, Rendered, Syntax};
use crate::service::{analyses, simulations};
use crate::startup::{Application, shutdown_signal};
use crate::wire::json::parse_json;

mod progress;

use patrol_core::{NoProgress, Progress};
use progress::ProgressBar;

/// Chaotic boundary-patrol path planning.
#[derive(Debug, Parser)]
#[command(name = "patrol", version, about, long_about = None)]
pub struct Cli {
    /// What to do; `serve` when omitted.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
// Parsed once per process: the size of the serve variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the HTTP API (the default).
    Serve(ServeArgs),
    /// Compute a finite plan from a JSON request (as for `POST /v1/plans`).
    Plan(OfflineArgs<PlanFormat>),
    /// Compute a fleet's finite plans from a JSON request (as for `POST
    /// /v1/fleet/plans`).
    Fleet(OfflineArgs<FleetFormat>),
    /// Simulate the robot following a plan (as for `POST /v1/simulations`).
    Simulate(OfflineArgs<SimulationFormat>),
    /// Run an analysis from a JSON request.
    Analyze {
        /// Which analysis.
        #[command(subcommand)]
        analysis: Analysis,
    },
    /// Print the OpenAPI document.
    Openapi,
    /// Regenerate the paper's figures and numbers (`docs/paper`).
    Paper(PaperArgs),
}

/// Options of `patrol paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// The folder to write the figures, `numbers.json` and `README.md` into.
    #[arg(long, default_value = "docs/paper")]
    pub out: PathBuf,
}

/// The analyses.
#[derive(Debug, Subcommand)]
pub enum Analysis {
    /// Lyapunov exponents (as for `POST /v1/analysis/lyapunov`).
    Lyapunov(OfflineArgs<AnalysisFormat>),
    /// A bifurcation diagram (as for `POST /v1/analysis/bifurcation`).
    Bifurcation(OfflineArgs<AnalysisFormat>),
    /// A vicinity sweep (as for `POST /v1/analysis/vicinity`).
    Vicinity(OfflineArgs<AnalysisFormat>),
    /// Boundary surveillance (as for `POST /v1/analysis/surveillance`).
    Surveillance(OfflineArgs<AnalysisFormat>),
    /// The observer attack against a plan (as for `POST
    /// /v1/analysis/predictability`).
    Predictability(OfflineArgs<AnalysisFormat>),
}

/// Options of `patrol serve`: a configuration file and per-setting flags,
/// over the `PATROL_*` environment.
#[derive(Debug, Default, Args)]
pub struct ServeArgs {
    /// A TOML (or `.json`) configuration file.
    #[arg(long, env = CONFIG_FILE_ENV)]
    pub config: Option<PathBuf>,
    /// Settings (each also `PATROL_<NAME>` in the environment).
    #[command(flatten)]
    pub settings: ConfigLayer,
}

/// Representations of a plan.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PlanFormat {
    /// The JSON response.
    Json,
    /// A GeoJSON FeatureCollection.
    Geojson,
    /// `index,x,y`.
    Csv,
    /// A plot.
    Svg,
    /// A Nav2 `nav_msgs/Path`, JSON.
    Nav2Path,
    /// A Nav2 `nav_msgs/Path`, YAML.
    Nav2PathYaml,
    /// A Nav2 `FollowWaypoints` goal, JSON.
    Nav2Waypoints,
    /// A Nav2 `FollowWaypoints` goal, YAML.
    Nav2WaypointsYaml,
    /// A Nav2 `FollowGPSWaypoints` goal, JSON (geographic plans).
    Nav2Gps,
    /// A Nav2 `FollowGPSWaypoints` goal, YAML (geographic plans).
    Nav2GpsYaml,
    /// A VDA 5050 2.1 order.
    Vda5050,
    /// A QGroundControl mission plan for a rover (geographic plans).
    Qgc,
    /// An MCAP recording for Foxglove.
    Mcap,
}

/// Representations of a fleet's plans: JSON and GeoJSON hold every robot,
/// the robot stacks' formats the one named by `export.robot`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum FleetFormat {
    /// The JSON response.
    Json,
    /// A GeoJSON FeatureCollection of every robot's path and waypoints.
    Geojson,
    /// One robot's Nav2 `nav_msgs/Path`, JSON.
    Nav2Path,
    /// One robot's Nav2 `nav_msgs/Path`, YAML.
    Nav2PathYaml,
    /// One robot's Nav2 `FollowWaypoints` goal, JSON.
    Nav2Waypoints,
    /// One robot's Nav2 `FollowWaypoints` goal, YAML.
    Nav2WaypointsYaml,
    /// One robot's Nav2 `FollowGPSWaypoints` goal, JSON (geographic plans).
    Nav2Gps,
    /// One robot's Nav2 `FollowGPSWaypoints` goal, YAML (geographic plans).
    Nav2GpsYaml,
    /// One robot's VDA 5050 2.1 order.
    Vda5050,
    /// One robot's QGroundControl mission plan (geographic plans).
    Qgc,
    /// One robot's MCAP recording for Foxglove.
    Mcap,
}

impl From<FleetFormat> for Format {
    fn from(f: FleetFormat) -> Self {
        let same = |plan: PlanFormat| Format::from(plan);
        match f {
            FleetFormat::Json => Format::Json,
            FleetFormat::Geojson => Format::GeoJson,
            FleetFormat::Nav2Path => same(PlanFormat::Nav2Path),
            FleetFormat::Nav2PathYaml => same(PlanFormat::Nav2PathYaml),
            FleetFormat::Nav2Waypoints => same(PlanFormat::Nav2Waypoints),
            FleetFormat::Nav2WaypointsYaml => same(PlanFormat::Nav2WaypointsYaml),
            FleetFormat::Nav2Gps => same(PlanFormat::Nav2Gps),
            FleetFormat::Nav2GpsYaml => same(PlanFormat::Nav2GpsYaml),
            FleetFormat::Vda5050 => Format::Vda5050Order,
            FleetFormat::Qgc => Format::QgcPlan,
            FleetFormat::Mcap => Format::Mcap,
        }
    }
}

/// Representations of a simulation.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SimulationFormat {
    /// The JSON response.
    Json,
    /// The trajectory and waypoints as a GeoJSON FeatureCollection.
    Geojson,
    /// `t,x,y,theta,v,omega,target_index`, then `omega_left,omega_right`
    /// when the wheel geometry is given.
    Csv,
    /// A plot.
    Svg,
    /// An MCAP recording for Foxglove.
    Mcap,
}

impl From<SimulationFormat> for Format {
    fn from(f: SimulationFormat) -> Self {
        match f {
            SimulationFormat::Json => Format::Json,
            SimulationFormat::Geojson => Format::GeoJson,
            SimulationFormat::Csv => Format::Csv,
            SimulationFormat::Svg => Format::Svg,
            SimulationFormat::Mcap => Format::Mcap,
        }
    }
}

/// Representations of an analysis.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum AnalysisFormat {
    /// The JSON response.
    Json,
    /// Rows of numbers.
    Csv,
    /// A plot.
    Svg,
}

impl From<PlanFormat> for Format {
    fn from(f: PlanFormat) -> Self {
        match f {
            PlanFormat::Json => Format::Json,
            PlanFormat::Geojson => Format::GeoJson,
            PlanFormat::Csv => Format::Csv,
            PlanFormat::Svg => Format::Svg,
            PlanFormat::Nav2Path => Format::Nav2(Nav2Message::Path, Syntax::Json),
            PlanFormat::Nav2PathYaml => Format::Nav2(Nav2Message::Path, Syntax::Yaml),
            PlanFormat::Nav2Waypoints => Format::Nav2(Nav2Message::FollowWaypoints, Syntax::Json),
            PlanFormat::Nav2WaypointsYaml => {
                Format::Nav2(Nav2Message::FollowWaypoints, Syntax::Yaml)
            }
            PlanFormat::Nav2Gps => Format::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Json),
            PlanFormat::Nav2GpsYaml => Format::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Yaml),
            PlanFormat::Vda5050 => Format::Vda5050Order,
            PlanFormat::Qgc => Format::QgcPlan,
            PlanFormat::Mcap => Format::Mcap,
        }
    }
}

impl From<AnalysisFormat> for Format {
    fn from(f: AnalysisFormat) -> Self {
        match f {
            AnalysisFormat::Json => Format::Json,
            AnalysisFormat::Csv => Format::Csv,
            AnalysisFormat::Svg => Format::Svg,
        }
    }
}

/// Input, output and format of an offline command.
#[derive(Debug, Args)]
pub struct OfflineArgs<F: ValueEnum + Clone + Send + Sync + 'static> {
    /// The JSON request; `-` reads standard input.
    pub file: PathBuf,
    /// The representation to write.
    #[arg(long, short, value_enum)]
    pub format: Option<F>,
    /// Where to write; standard output when omitted.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

/// Runs the command line.
///
/// # Errors
/// Start-up failures, unreadable files, invalid requests (printed as
/// problem details).
pub fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let env: BTreeMap<String, String> = std::env::vars().collect();
    match cli.command.unwrap_or(Command::Serve(ServeArgs::default())) {
        Command::Serve(args) => serve(args, &env),
        Command::Plan(args) => offline(
            &args.file,
            args.output.as_ref(),
            &env,
            |bytes, config, _| {
                plan_sealed(
                    bytes,
                    config,
                    args.format.map_or(Format::Json, Format::from),
                )
            },
        ),
        Command::Fleet(args) => offline(
            &args.file,
            args.output.as_ref(),
            &env,
            |bytes, config, _| {
                fleet_sealed(
                    bytes,
                    config,
                    args.format.map_or(Format::Json, Format::from),
                )
            },
        ),
        Command::Simulate(args) => with_limits(&args, &env, simulate),
        Command::Analyze { analysis } => match analysis {
            Analysis::Vicinity(args) => with_limits(&args, &env, vicinity),
            Analysis::Surveillance(args) => with_limits(&args, &env, surveillance),
            Analysis::Lyapunov(args) => with_limits(&args, &env, lyapunov),
            Analysis::Bifurcation(args) => with_limits(&args, &env, bifurcation),
            Analysis::Predictability(args) => with_limits(&args, &env, predictability),
        },
        Command::Openapi => {
            let doc = crate::startup::openapi_document()
                .to_pretty_json()
                .context("serialising the OpenAPI document")?;
            println!("{doc}");
            Ok(())
        }
        Command::Paper(args) => {
            let paper = crate::paper::build()?;
            paper
                .write(&args.out)
                .with_context(|| format!("writing {}", args.out.display()))?;
            for file in &paper.files {
                println!("{}", args.out.join(file.name).display());
            }
            Ok(())
        }
    }
}

fn serve(args: ServeArgs, env: &BTreeMap<String, String>) -> anyhow::Result<()> {
    let config = Config::load(args.config.as_deref(), env, args.settings)?;
    crate::telemetry::init(&config)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    runtime.block_on(async move {
        let app = Application::build(config).await?;
        app.run_until(shutdown_signal()).await
    })
}

/// An offline command that computes under the service's limits and reports
/// its progress: `simulate` and the analyses.
type LimitedCommand =
    fn(&[u8], &Limits, Format, &mut dyn Progress) -> Result<Rendered, ServiceError>;

/// Runs `command` on `args`, with the limits of the configuration.
fn with_limits<F>(
    args: &OfflineArgs<F>,
    env: &BTreeMap<String, String>,
    command: LimitedCommand,
) -> anyhow::Result<()>
where
    F: ValueEnum + Clone + Copy + Send + Sync + 'static,
    Format: From<F>,
{
    let format = args.format.map_or(Format::Json, Format::from);
    offline(
        &args.file,
        args.output.as_ref(),
        env,
        |bytes, config, progress| command(bytes, &cli_limits(config)?, format, progress),
    )
}

fn offline(
    file: &PathBuf,
    output: Option<&PathBuf>,
    env: &BTreeMap<String, String>,
    run: impl FnOnce(&[u8], &Config, &mut dyn Progress) -> Result<Rendered, ServiceError>,
) -> anyhow::Result<()> {
    let config_file = env.get(CONFIG_FILE_ENV).map(PathBuf::from);
    let config = Config::load(config_file.as_deref(), env, ConfigLayer::default())?;
    let mut bytes = Vec::new();
    if file.as_os_str() == "-" {
        std::io::stdin()
            .read_to_end(&mut bytes)
            .context("reading standard input")?;
    } else {
        bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
    }
    let bar = ProgressBar::start_if_interactive();
    let result = match &bar {
        Some(bar) => run(&bytes, &config, &mut bar.reporter()),
        None => run(&bytes, &config, &mut NoProgress),
    };
    drop(bar);
    match result {
        Ok(rendered) => {
            match output {
                Some(path) => std::fs::write(path, &rendered.body)
                    .with_context(|| format!("writing {}", path.display()))?,
                None => std::io::stdout()
                    .write_all(&rendered.body)
                    .context("writing standard output")?,
            }
            Ok(())
        }
        Err(e) => {
            let problem = serde_json::to_string_pretty(&e.problem()).unwrap_or_default();
            eprintln!("{problem}");
            Err(anyhow::anyhow!(e))
        }
    }
}

/// `patrol plan`: what `POST /v1/plans` computes, in `format`, without a
/// sealed cursor.
///
/// # Errors
/// As the handler's.
pub fn plan(bytes: &[u8], limits: &Limits, format: Format) -> Result<Rendered, ServiceError> {
    let body: serde_json::Value = parse_json(bytes)?;
    let (spec, out) =
        crate::service::plans::compute(body, limits, None, std::time::SystemTime::now())?;
    render::plan::render(format, &spec, &out)
}

/// `patrol plan` with the configuration: with cursor keys configured
/// (`PATROL_CURSOR_KEYS`), `next.cursor` is sealed exactly as a service
/// holding the same keys seals it.
///
/// # Errors
/// As the handler's.
pub fn plan_sealed(
    bytes: &[u8],
    config: &Config,
    format: Format,
) -> Result<Rendered, ServiceError> {
    let body: serde_json::Value = parse_json(bytes)?;
    let keys = config
        .cursor_key_ring()
        .map_err(|e| ServiceError::invalid("/cursor", e.to_string()))?;
    let (spec, out) = crate::service::plans::compute(
        body,
        &cli_limits(config)?,
        keys.as_ref(),
        std::time::SystemTime::now(),
    )?;
    render::plan::render(format, &spec, &out)
}

/// `patrol fleet`: what `POST /v1/fleet/plans` computes, in `format`; with
/// cursor keys configured (`PATROL_CURSOR_KEYS`), each robot's
/// `next.cursor` is sealed as the service seals it.
///
/// # Errors
/// As the handler's.
pub fn fleet_sealed(
    bytes: &[u8],
    config: &Config,
    format: Format,
) -> Result<Rendered, ServiceError> {
    let request: crate::wire::fleet::FleetPlanRequest = parse_json(bytes)?;
    let keys = config
        .cursor_key_ring()
        .map_err(|e| ServiceError::invalid("/cursor", e.to_string()))?;
    let (spec, outputs) = crate::service::fleets::plan(
        &request,
        &cli_limits(config)?,
        keys.as_ref(),
        std::time::SystemTime::now(),
    )?;
    render::fleet::render(format, &spec, &outputs)
}

/// `patrol simulate`: what `POST /v1/simulations` computes, in `format`.
///
/// # Errors
/// As the handler's.
pub fn simulate(
    bytes: &[u8],
    limits: &Limits,
    format: Format,
    progress: &mut dyn Progress,
) -> Result<Rendered, ServiceError> {
    let run = simulations::simulate(&parse_json(bytes)?, limits, progress)?;
    render::simulation::simulation(format, &run.spec, &run.output)
}

/// `patrol analyze vicinity`.
///
/// # Errors
/// As the handler's.
pub fn vicinity(
    bytes: &[u8],
    limits: &Limits,
    format: Format,
    progress: &mut dyn Progress,
) -> Result<Rendered, ServiceError> {
    let out = simulations::sweep(&parse_json(bytes)?, limits, progress)?;
    render::simulation::sweep(format, &out)
}

/// `patrol analyze surveillance`.
///
/// # Errors
/// As the handler's.
pub fn surveillance(
    bytes: &[u8],
    limits: &Limits,
    format: Format,
    progress: &mut dyn Progress,
) -> Result<Rendered, ServiceError> {
    let out = simulations::surveillance(&parse_json(bytes)?, limits, progress)?;
    render::simulation::surveillance(format, &out)
}

/// `patrol analyze lyapunov`.
///
/// # Errors
/// As the handler's.
pub fn lyapunov(
    bytes: &[u8],
    limits: &Limits,
    format: Format,
    progress: &mut dyn Progress,
) -> Result<Rendered, ServiceError> {
    let out = analyses::lyapunov(&parse_json(bytes)?, limits, progress)?;
    render::analysis::lyapunov(format, &out)
}

/// `patrol analyze bifurcation`.
///
/// # Errors
/// As the handler's.
pub fn bifurcation(
    bytes: &[u8],
    limits: &Limits,
    format: Format,
    progress: &mut dyn Progress,
) -> Result<Rendered, ServiceError> {
    let d = analyses::bifurcation(&parse_json(bytes)?, limits, progress)?;
    render::analysis::bifurcation(
        format,
        d.spec.spec.b,
        d.spec.composite.is_some(),
        &d.columns,
    )
}

/// The limits and chaos secrets of a validated configuration.
fn cli_limits(config: &crate::config::Config) -> Result<Limits, ServiceError> {
    Limits::from_config(config).map_err(ServiceError::Internal)
}

/// `patrol analyze predictability`.
///
/// # Errors
/// As the handler's.
pub fn predictability(
    bytes: &[u8],
    limits: &Limits,
    format: Format,
    progress: &mut dyn Progress,
) -> Result<Rendered, ServiceError> {
    let f = analyses::predictability(&parse_json(bytes)?, limits, progress)?;
    render::analysis::predictability(format, &f.spec, &f.report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn simulate_help_names_the_simulation_columns() {
        let mut command = Cli::command();
        let help = command
            .find_subcommand_mut("simulate")
            .expect("a simulate command")
            .render_long_help()
            .to_string();
        assert!(help.contains("t,x,y,theta,v,omega,target_index"), "{help}");
        assert!(!help.contains("index,x,y`"), "{help}");
    }

    #[test]
    fn command_line_is_consistent() {
        Cli::command().debug_assert();
        let cli = Cli::try_parse_from(["patrol"]).unwrap();
        assert!(cli.command.is_none());
        let cli = Cli::try_parse_from([
            "patrol",
            "serve",
            "--http-addr",
            "0.0.0.0:9999",
            "--max-count",
            "5",
        ])
        .unwrap();
        let Some(Command::Serve(args)) = cli.command else {
            panic!("not serve");
        };
        assert_eq!(args.settings.max_count, Some(5));
        assert_eq!(args.settings.http_addr.unwrap().port(), 9999);
    }

    #[test]
    fn offline_plan_matches_the_library() {
        let body = br#"{"contour":{"type":"circle","radius":5},"samples":40,"count":3}"#;
        let csv = plan(body, &Limits::default(), Format::Csv).unwrap();
        let text = String::from_utf8(csv.body).unwrap();
        assert_eq!(text.lines().count(), 4);
        assert!(text.starts_with("index,x,y\n0,6.086,0.03\n"), "{text}");
    }
}
