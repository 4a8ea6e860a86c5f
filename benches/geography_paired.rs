//! Issue 14's ratio, lon/lat plan against metres plan, measured in pairs.
//!
//! The two plans of `geography/plan` and `geography/planning` (the yard's
//! polygon in WGS 84 and in its local metres, 10,000 waypoints) are timed
//! one right after the other, in alternating order, round after round. Each
//! round gives one ratio of their waypoints/s, taken over a few
//! milliseconds in which the machine's speed barely moves; the median over
//! the rounds is reported with its quartiles. On a shared machine whose
//! speed drifts between criterion's groups, the ratio of two separate
//! criterion figures moves far more than this one.
//!
//! `cargo bench --bench geography_paired` (`PAIRED_ROUNDS`, default 101)

use std::hint::black_box;
use std::time::{Duration, Instant};

use patrol::domain::Limits;

#[path = "common/yard.rs"]
mod yard;

/// Waypoints in each plan.
const COUNT: u64 = 10_000;
/// Plans of each kind in one timing of a round.
const REPEATS: u32 = 4;
/// How long both plans run, alternating, before the rounds.
const WARM_UP: Duration = Duration::from_secs(2);

fn main() {
    let rounds: usize = std::env::var("PAIRED_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(101);
    let limits = Limits::default();
    let metres = yard::metric(COUNT).to_string();
    let lon_lat = yard::geographic(COUNT).to_string();
    let (metres, lon_lat) = (metres.as_bytes(), lon_lat.as_bytes());

    let plan = |body: &[u8]| {
        black_box(yard::plan_json(black_box(body), &limits));
    };
    let planning = |body: &[u8]| {
        black_box(yard::plan_points(black_box(body), &limits));
    };
    report("geography/paired/plan", rounds, metres, lon_lat, &plan);
    report(
        "geography/paired/planning",
        rounds,
        metres,
        lon_lat,
        &planning,
    );
}

/// Times `run` on both bodies `rounds` times in alternating order and
/// prints the median ratio of lon/lat's waypoints/s to metres'.
fn report(name: &str, rounds: usize, metres: &[u8], lon_lat: &[u8], run: &dyn Fn(&[u8])) {
    let start = Instant::now();
    while start.elapsed() < WARM_UP {
        run(metres);
        run(lon_lat);
    }
    let time = |body: &[u8]| {
        let start = Instant::now();
        for _ in 0..REPEATS {
            run(body);
        }
        start.elapsed().as_secs_f64() / f64::from(REPEATS)
    };
    let (mut ratios, mut metres_s, mut lon_lat_s) = (vec![], vec![], vec![]);
    for round in 0..rounds {
        let (m, g) = if round % 2 == 0 {
            let m = time(metres);
            (m, time(lon_lat))
        } else {
            let g = time(lon_lat);
            (time(metres), g)
        };
        ratios.push(m / g);
        metres_s.push(m);
        lon_lat_s.push(g);
    }
    let rate = |seconds: &mut [f64]| COUNT as f64 / quantile(seconds, 0.5) / 1e6;
    println!(
        "{name}: lon/lat ÷ metres {:.3} (quartiles {:.3}–{:.3}, {rounds} rounds); \
         metres {:.2} M waypoints/s, lon/lat {:.2} M waypoints/s",
        quantile(&mut ratios, 0.5),
        quantile(&mut ratios, 0.25),
        quantile(&mut ratios, 0.75),
        rate(&mut metres_s),
        rate(&mut lon_lat_s),
    );
}

/// The `q` quantile of `values` (nearest rank).
fn quantile(values: &mut [f64], q: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    let rank = (q * (values.len() - 1) as f64).round() as usize;
    values[rank]
}
