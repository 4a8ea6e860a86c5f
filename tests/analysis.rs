//! The analyses over a real socket: the core's numbers, bit for bit, in
//! every representation.

mod common;

use common::{TestApp, pointers, problem};
use patrol_core::analysis::bifurcation::{BifurcationSpec, count_distinct};
use patrol_core::analysis::{bifurcation_composite, fixed_frame_exponent, lyapunov_spectrum};
use patrol_core::contour::Sampling;
use patrol_core::{HenonParams, Plan, Vicinity, paper};
use serde_json::{Value, json};

fn paper_circle() -> patrol_core::contour::SampledContour {
    paper::circle().sample(Sampling::Count(40)).unwrap()
}

#[tokio::test]
async fn lyapunov_is_the_core_spectrum_and_fixed_frame_estimate() {
    let app = TestApp::spawn().await;
    let body = json!({
        "chaos": {"seed": {"x": 0.1, "y": 0.1}},
        "contour": {"type": "circle", "radius": 5},
        "samples": 40,
        "transient": 500,
        "iterations": 200000,
        "checkpoints": 12
    });
    let r = app.post("/v1/analysis/lyapunov", &body).await;
    assert_eq!(r.status(), 200);
    let got: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
    let want = lyapunov_spectrum(HenonParams::CLASSICAL, paper::SEED, 500, 200_000, 12).unwrap();
    for k in 0..2 {
        assert_eq!(
            got["exponents"][k].as_f64().unwrap().to_bits(),
            want.exponents[k].to_bits()
        );
    }
    assert_eq!(got["iterations"], 200_000);
    assert_eq!(got["transient"], 500);
    let convergence = got["convergence"].as_array().unwrap();
    assert_eq!(convergence.len(), want.convergence.len());
    for (g, &(n, l1, l2)) in convergence.iter().zip(&want.convergence) {
        assert_eq!(g["n"].as_u64().unwrap(), n);
        assert_eq!(g["lambda1"].as_f64().unwrap().to_bits(), l1.to_bits());
        assert_eq!(g["lambda2"].as_f64().unwrap().to_bits(), l2.to_bits());
    }
    let sum = got["sum"].as_f64().unwrap();
    assert!((sum - 0.3f64.ln()).abs() < 1e-9, "{sum}");
    let plan = Plan::new(paper_circle(), Vicinity::NONE, paper::chaos());
    let fixed = fixed_frame_exponent(&plan, 500, 200_000).unwrap();
    assert_eq!(
        got["fixed_frame"]["exponent"].as_f64().unwrap().to_bits(),
        fixed.exponent.to_bits()
    );
    // The paper's Lemma: the same exponent in both frames.
    assert!((fixed.exponent - want.exponents[0]).abs() < 0.02);
}

#[tokio::test]
async fn lyapunov_csv_and_svg() {
    let app = TestApp::spawn().await;
    let body = json!({"iterations": 50000, "checkpoints": 10});
    let csv = app
        .post_accept("/v1/analysis/lyapunov", &body, "text/csv")
        .await
        .text()
        .await
        .unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "n,lambda1,lambda2");
    assert!(rows.len() >= 2 && rows.len() <= 11, "{}", rows.len());
    assert!(rows.last().unwrap().starts_with("50000,"));
    let svg = app
        .post_accept("/v1/analysis/lyapunov", &body, "image/svg+xml")
        .await
        .text()
        .await
        .unwrap();
    assert!(svg.starts_with("<svg"));
    for label in ["λ1", "λ2", "iterations n", "λ1 reference 0.41922"] {
        assert!(svg.contains(label), "missing {label}");
    }
    let r = app
        .post_accept("/v1/analysis/lyapunov", &body, "application/geo+json")
        .await;
    assert_eq!(problem(r).await.0, 406);
}

#[tokio::test]
async fn lyapunov_refuses_escaping_orbits_and_excess_work() {
    let app = TestApp::spawn().await;
    let r = app
        .post(
            "/v1/analysis/lyapunov",
            &json!({"chaos": {"seed": {"x": 3, "y": 0}}}),
        )
        .await;
    let (status, p) = problem(r).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/chaos".to_owned()]));
    let r = app
        .post("/v1/analysis/lyapunov", &json!({"iterations": 20_000_000}))
        .await;
    let (status, p) = problem(r).await;
    assert_eq!(
        (status, pointers(&p)),
        (422, vec!["/iterations".to_owned()])
    );
    let r = app
        .post("/v1/analysis/lyapunov", &json!({"samples": 40}))
        .await;
    let (status, p) = problem(r).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/samples".to_owned()]));
}

#[tokio::test]
async fn composite_bifurcation_starts_with_21_branches() {
    let app = TestApp::spawn().await;
    let body = json!({
        "a_min": 0.1, "a_max": 1.4, "b": 0.3, "columns": 14, "transient": 2000, "points": 400,
        "contour": {"type": "circle", "radius": 5}, "samples": 40
    });
    let r = app.post("/v1/analysis/bifurcation", &body).await;
    assert_eq!(r.status(), 200);
    let got: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
    assert_eq!(got["composite"], true);
    let spec = BifurcationSpec {
        a_min: 0.1,
        a_max: 1.4,
        b: 0.3,
        columns: 14,
        transient: 2000,
        points: 400,
        seed: paper::SEED,
    };
    let want = bifurcation_composite(&spec, &paper_circle(), Vicinity::NONE).unwrap();
    let columns = got["columns"].as_array().unwrap();
    assert_eq!(columns.len(), 14);
    for (g, w) in columns.iter().zip(&want) {
        assert_eq!(g["a"].as_f64().unwrap().to_bits(), w.a.to_bits());
        let values: Vec<f64> = g["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(values.len(), w.values.len());
        assert!(
            values
                .iter()
                .zip(&w.values)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
    // Fig. 7: 21 branches at a = 0.1, chaos at a = 1.4.
    let first: Vec<f64> = want[0].values.clone();
    assert_eq!(count_distinct(&first, 1e-6), 21);
    assert!(count_distinct(&want[13].values, 1e-6) > 300);
}

#[tokio::test]
async fn bifurcation_csv_svg_and_limits() {
    let app = TestApp::spawn().await;
    let body = json!({"a_min": 1.0, "a_max": 1.4, "columns": 50, "points": 20});
    let csv = app
        .post_accept("/v1/analysis/bifurcation", &body, "text/csv")
        .await
        .text()
        .await
        .unwrap();
    let mut rows = csv.lines();
    assert_eq!(rows.next(), Some("a,x"));
    assert_eq!(rows.count(), 50 * 20);
    let svg = app
        .post_accept("/v1/analysis/bifurcation", &body, "image/svg+xml")
        .await
        .text()
        .await
        .unwrap();
    assert!(svg.contains("Bifurcation diagram of the Hénon map (b = 0.3)"));
    // An escaping column is marked, not an error.
    let r = app
        .post(
            "/v1/analysis/bifurcation",
            &json!({"a_min": 1.6, "a_max": 1.6, "columns": 1}),
        )
        .await;
    let got: Value = r.json().await.unwrap();
    assert_eq!(got["columns"][0]["escaped"], true);
    let r = app
        .post(
            "/v1/analysis/bifurcation",
            &json!({"columns": 10000, "points": 10000}),
        )
        .await;
    let (status, p) = problem(r).await;
    assert_eq!(status, 422);
    // Too many values and too much work: both reported.
    assert!(pointers(&p).contains(&"/points".to_owned()), "{p}");
    let r = app
        .post(
            "/v1/analysis/bifurcation",
            &json!({"a_min": 1.3, "a_max": 1.2}),
        )
        .await;
    let (status, p) = problem(r).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/a_max".to_owned()]));
}
