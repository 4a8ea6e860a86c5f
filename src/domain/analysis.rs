//! Validated analysis requests, and their results from the core.

use patrol_core::analysis::bifurcation::BifurcationSpec;
use patrol_core::analysis::predictability::{
    Observer, PredictabilityReport, predictability_with_progress,
};
use patrol_core::analysis::{
    AnalysisError, AnalysisField, BifurcationColumn, FixedFrameEstimate, LyapunovSpectrum,
    bifurcation_composite_with_progress, bifurcation_map, bifurcation_map_with_progress,
    fixed_frame_exponent_with_progress, lyapunov_spectrum_with_progress,
};
use patrol_core::contour::SampledContour;
use patrol_core::{HenonParams, HenonState, NoProgress, Plan, Progress, Vicinity};

use super::{DEFAULT_SEED, Limits, Problems, chaos_parts, chaos_spec, geometry};
use crate::error::{FieldError, ServiceError};
use crate::wire::analysis::{
    BifurcationRequest, LyapunovRequest, ObserverWire, PredictabilityRequest,
};

/// Maps an analysis error to the request member at fault; `seed_at` is the
/// pointer of the map and seed (`/chaos` or `/seed`).
fn analysis_error(e: &AnalysisError, seed_at: &str) -> ServiceError {
    match e {
        AnalysisError::Stopped(_) => ServiceError::Cancelled,
        other => ServiceError::Invalid(vec![analysis_field_error(other, seed_at)]),
    }
}

/// The request member an analysis setting comes from. The Lyapunov request
/// carries the transient and the iterations (which the fixed-frame estimate
/// takes as its steps) and the checkpoints; the bifurcation request the rest
/// of the map's settings; the predictability request the observer's grid.
/// `count` is a plan request's.
fn analysis_pointer(field: AnalysisField) -> &'static str {
    match field {
        AnalysisField::Transient => "/transient",
        AnalysisField::Iterations | AnalysisField::Steps => "/iterations",
        AnalysisField::Checkpoints => "/checkpoints",
        AnalysisField::Count => "/count",
        AnalysisField::Columns => "/columns",
        AnalysisField::Points => "/points",
        AnalysisField::AMin => "/a_min",
        AnalysisField::AMax => "/a_max",
        AnalysisField::B => "/b",
        AnalysisField::SeedX => "/seed/x",
        AnalysisField::SeedY => "/seed/y",
        AnalysisField::Noise => "/observer/noise",
        AnalysisField::Observations => "/observer/observations",
        AnalysisField::Tolerance => "/observer/tolerance",
        AnalysisField::Trials => "/observer/trials",
        AnalysisField::HorizonCap => "/observer/horizon_cap",
    }
}

/// The field error of [`analysis_error`], for a caller that collects several.
fn analysis_field_error(e: &AnalysisError, seed_at: &str) -> FieldError {
    let pointer = match e {
        AnalysisError::CountOutOfRange { field, .. }
        | AnalysisError::InvalidNumber { field, .. } => analysis_pointer(*field).to_owned(),
        // A non-classical orbit left the region it was validated in.
        AnalysisError::Escapes { .. } | AnalysisError::Plan(_) => seed_at.to_owned(),
        // Only a running analysis is stopped; `analysis_error` maps it.
        AnalysisError::Stopped(_) => String::new(),
    };
    FieldError::new(pointer, e.to_string())
}

/// A Lyapunov request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct LyapunovSpec {
    /// The map.
    pub params: HenonParams,
    /// The seed.
    pub seed: HenonState,
    /// Steps discarded.
    pub transient: u64,
    /// Steps averaged over.
    pub iterations: u64,
    /// Convergence samples kept.
    pub checkpoints: usize,
    /// With a contour: the plan whose waypoints are measured.
    pub plan: Option<Plan>,
}

/// The results of a Lyapunov request.
#[derive(Debug, Clone)]
pub struct LyapunovOutput {
    /// The spectrum.
    pub spectrum: LyapunovSpectrum,
    /// Steps discarded.
    pub transient: u64,
    /// The map.
    pub params: HenonParams,
    /// The fixed-frame estimate, with a contour.
    pub fixed_frame: Option<FixedFrameEstimate>,
}

impl LyapunovSpec {
    /// Parses a request against the service limits.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(req: &LyapunovRequest, limits: &Limits) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        let transient = req.transient.unwrap_or(1000);
        let iterations = req.iterations.unwrap_or(100_000);
        let checkpoints = req.checkpoints.unwrap_or(20);
        if iterations == 0 {
            problems.push("/iterations", "iterations must be at least 1");
        }
        if transient.saturating_add(iterations) > limits.max_iterations {
            problems.push(
                if req.iterations.is_some() {
                    "/iterations"
                } else {
                    "/transient"
                },
                format!(
                    "transient + iterations = {} is more than the {} allowed here",
                    transient.saturating_add(iterations),
                    limits.max_iterations
                ),
            );
        }
        if checkpoints > 1000 {
            problems.push(
                "/checkpoints",
                format!("checkpoints = {checkpoints} is out of range: expected 0 to 1000"),
            );
        }
        for (pointer, given) in [
            ("/samples", req.samples.is_some()),
            ("/spacing", req.spacing.is_some()),
            ("/vicinity", req.vicinity.is_some()),
        ] {
            if given && req.contour.is_none() {
                problems.push(pointer, "only used with a `contour`");
            }
        }
        let parts = problems.part("/chaos", chaos_parts(req.chaos.as_ref()));
        let plan = match &req.contour {
            None => None,
            Some(contour) => {
                let geometry = geometry(
                    contour,
                    req.samples,
                    req.spacing,
                    req.vicinity.as_ref(),
                    limits,
                    &mut problems,
                );
                let chaos = if parts.is_some() {
                    problems.part("/chaos", chaos_spec(req.chaos.as_ref(), limits))
                } else {
                    None
                };
                geometry
                    .zip(chaos)
                    .map(|((_, sampled, vicinity), chaos)| Plan::new(sampled, vicinity, chaos))
            }
        };
        if !problems.is_empty() {
            return problems.finish(None);
        }
        problems.finish(parts.map(|(params, seed)| Self {
            params,
            seed,
            transient,
            iterations,
            checkpoints: checkpoints as usize,
            plan,
        }))
    }

    /// Runs the analyses. CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] at `/chaos` when the orbit escapes.
    pub fn compute(&self) -> Result<LyapunovOutput, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`LyapunovSpec::compute`], reporting each analysis as a stage.
    ///
    /// # Errors
    /// As [`LyapunovSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<LyapunovOutput, ServiceError> {
        let spectrum = lyapunov_spectrum_with_progress(
            self.params,
            self.seed,
            self.transient,
            self.iterations,
            self.checkpoints,
            progress,
        )
        .map_err(|e| analysis_error(&e, "/chaos"))?;
        let fixed_frame = match &self.plan {
            None => None,
            Some(plan) => {
                let estimate = fixed_frame_exponent_with_progress(
                    plan,
                    self.transient,
                    self.iterations,
                    progress,
                )
                .map_err(|e| analysis_error(&e, "/chaos"))?;
                // Waypoints millions of metres out lose the nearby orbit's
                // separation to rounding: no finite estimate is returned.
                if !estimate.exponent.is_finite() {
                    return Err(ServiceError::invalid(
                        "/contour",
                        "the fixed-frame exponent cannot be estimated on this contour: the \
                         separation of nearby waypoints is lost to rounding so far from the \
                         origin; move the contour nearer to it",
                    ));
                }
                Some(estimate)
            }
        };
        Ok(LyapunovOutput {
            spectrum,
            transient: self.transient,
            params: self.params,
            fixed_frame,
        })
    }
}

/// A bifurcation request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct BifurcationDiagramSpec {
    /// The core's settings.
    pub spec: BifurcationSpec,
    /// With a contour: the composite system's geometry.
    pub composite: Option<(SampledContour, Vicinity)>,
}

impl BifurcationDiagramSpec {
    /// Parses a request against the service limits.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(req: &BifurcationRequest, limits: &Limits) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        let seed = req
            .seed
            .map(|s| HenonState::new(s.x, s.y))
            .unwrap_or(DEFAULT_SEED);
        let spec = BifurcationSpec {
            a_min: req.a_min.unwrap_or(1.0),
            a_max: req.a_max.unwrap_or(1.4),
            b: req.b.unwrap_or(0.3),
            columns: req.columns.unwrap_or(200),
            transient: req.transient.unwrap_or(1000),
            points: req.points.unwrap_or(100),
            seed,
        };
        let values = spec.columns.saturating_mul(spec.points);
        if values > limits.max_count {
            problems.push(
                if req.points.is_some() {
                    "/points"
                } else {
                    "/columns"
                },
                format!(
                    "columns × points = {values} is more than the {} allowed here",
                    limits.max_count
                ),
            );
        }
        let work = spec
            .columns
            .saturating_mul(spec.transient.saturating_add(spec.points));
        if work > limits.max_iterations {
            problems.push(
                if req.transient.is_some() { "/transient" } else { "/columns" },
                format!(
                    "columns × (transient + points) = {work} iterations is more than the {} allowed here",
                    limits.max_iterations
                ),
            );
        }
        for (pointer, given) in [
            ("/samples", req.samples.is_some()),
            ("/spacing", req.spacing.is_some()),
            ("/vicinity", req.vicinity.is_some()),
        ] {
            if given && req.contour.is_none() {
                problems.push(pointer, "only used with a `contour`");
            }
        }
        let composite = match &req.contour {
            None => None,
            Some(contour) => geometry(
                contour,
                req.samples,
                req.spacing,
                req.vicinity.as_ref(),
                limits,
                &mut problems,
            )
            .map(|(_, sampled, vicinity)| (sampled, vicinity)),
        };
        if !problems.is_empty() {
            return problems.finish(None);
        }
        let parsed = Self { spec, composite };
        // The core's own range checks (a, b, seed, counts), without the work.
        if let Err(e) = bifurcation_map(&BifurcationSpec {
            columns: 1,
            transient: 0,
            points: 1,
            ..parsed.spec
        }) {
            return Err(analysis_error(&e, "/seed"));
        }
        for (pointer, value) in [("/columns", spec.columns), ("/points", spec.points)] {
            if value == 0 {
                return Err(ServiceError::invalid(pointer, "must be at least 1"));
            }
        }
        Ok(parsed)
    }

    /// Computes the diagram. CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] for settings the core refuses.
    pub fn compute(&self) -> Result<Vec<BifurcationColumn>, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`BifurcationDiagramSpec::compute`], reporting the columns done.
    ///
    /// # Errors
    /// As [`BifurcationDiagramSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<Vec<BifurcationColumn>, ServiceError> {
        match &self.composite {
            None => bifurcation_map_with_progress(&self.spec, progress),
            Some((contour, vicinity)) => {
                bifurcation_composite_with_progress(&self.spec, contour, *vicinity, progress)
            }
        }
        .map_err(|e| analysis_error(&e, "/seed"))
    }
}

/// The robot speed horizons are converted at when the request gives none,
/// m/s: the paper's mean speed (§5, the spline case study).
pub const DEFAULT_ROBOT_SPEED: f64 = 0.3;

/// Largest robot speed accepted, m/s.
pub const MAX_ROBOT_SPEED: f64 = 1_000.0;

/// Smallest robot speed accepted, m/s: slower, a horizon in seconds of the
/// longest contours would not be a finite number.
pub const MIN_ROBOT_SPEED: f64 = 1e-3;

/// A predictability request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct PredictabilitySpec {
    /// The plan attacked.
    pub plan: Plan,
    /// What the observer sees.
    pub observer: Observer,
    /// For horizons in seconds, m/s.
    pub robot_speed: f64,
}

/// The observer a request describes, each member it leaves out at the
/// default grid's value ([`Observer::default_grid`]); not yet validated.
pub fn observer_of(wire: Option<&ObserverWire>) -> Observer {
    let defaults = Observer::default_grid();
    wire.map_or(defaults.clone(), |o| Observer {
        noise: o.noise.clone().unwrap_or(defaults.noise.clone()),
        observations: o
            .observations
            .clone()
            .unwrap_or(defaults.observations.clone()),
        tolerance: o.tolerance.unwrap_or(defaults.tolerance),
        trials: o.trials.unwrap_or(defaults.trials),
        horizon_cap: o.horizon_cap.unwrap_or(defaults.horizon_cap),
        seed: o.seed.unwrap_or(defaults.seed),
    })
}

impl PredictabilitySpec {
    /// Parses a request against the service limits; the bound on the
    /// attack's work ([`Observer::cost_for`]) counts against
    /// `max_attack_cost`.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`], every problem with its pointer.
    pub fn parse(req: &PredictabilityRequest, limits: &Limits) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        let geometry = geometry(
            &req.contour,
            req.samples,
            req.spacing,
            req.vicinity.as_ref(),
            limits,
            &mut problems,
        );
        let chaos = problems.part("/chaos", chaos_spec(req.chaos.as_ref(), limits));
        let observer = observer_of(req.observer.as_ref());
        let observer_valid = match observer.validate() {
            Ok(()) => true,
            Err(e) => {
                let error = analysis_field_error(&e, "/chaos");
                problems.push(error.pointer, error.detail);
                false
            }
        };
        let robot_speed = req.robot_speed.unwrap_or(DEFAULT_ROBOT_SPEED);
        if !(MIN_ROBOT_SPEED..=MAX_ROBOT_SPEED).contains(&robot_speed) {
            problems.push(
                "/robot_speed",
                format!(
                    "robot_speed = {robot_speed} is not allowed: expected a speed in \
                     [{MIN_ROBOT_SPEED}, {MAX_ROBOT_SPEED}] m/s"
                ),
            );
        }
        let plan = geometry
            .zip(chaos)
            .map(|((_, sampled, vicinity), chaos)| Plan::new(sampled, vicinity, chaos));
        if let (Some(plan), true) = (&plan, observer_valid) {
            let cost = observer.cost_for(plan);
            if cost > limits.max_attack_cost {
                problems.push(
                    "/observer",
                    format!(
                        "this grid may cost up to {cost} map steps, beyond the {} allowed here \
                         (max_attack_cost): fewer trials or observations, or a smaller horizon_cap",
                        limits.max_attack_cost
                    ),
                );
            }
        }
        if !problems.is_empty() {
            return problems.finish(None);
        }
        problems.finish(plan.map(|plan| Self {
            plan,
            observer,
            robot_speed,
        }))
    }

    /// Runs the attack. CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] at `/chaos` if a non-classical orbit leaves
    /// the region it was validated in.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<PredictabilityReport, ServiceError> {
        predictability_with_progress(&self.plan, &self.observer, progress)
            .map_err(|e| analysis_error(&e, "/chaos"))
    }

    /// As [`PredictabilitySpec::compute_with_progress`], reporting nowhere.
    ///
    /// # Errors
    /// As [`PredictabilitySpec::compute_with_progress`].
    pub fn compute(&self) -> Result<PredictabilityReport, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_analysis_field_points_into_the_request() {
        for field in AnalysisField::ALL {
            let pointer = analysis_pointer(field);
            assert!(
                pointer.starts_with('/') && pointer.len() > 1,
                "{field:?}: {pointer:?}"
            );
        }
        assert_eq!(analysis_pointer(AnalysisField::SeedY), "/seed/y");
        assert_eq!(
            analysis_pointer(AnalysisField::HorizonCap),
            "/observer/horizon_cap"
        );
    }

    #[test]
    fn lyapunov_defaults_and_limits() {
        let req: LyapunovRequest = serde_json::from_str(r#"{"iterations": 20000}"#).unwrap();
        let out = LyapunovSpec::parse(&req, &Limits::default())
            .unwrap()
            .compute()
            .unwrap();
        assert!((out.spectrum.exponents[0] - 0.42).abs() < 0.02);
        assert!(out.fixed_frame.is_none());
        let req: LyapunovRequest = serde_json::from_str(r#"{"iterations": 100000000}"#).unwrap();
        let err = LyapunovSpec::parse(&req, &Limits::default()).unwrap_err();
        assert!(matches!(err, ServiceError::Invalid(ref e) if e[0].pointer == "/iterations"));
    }

    #[test]
    fn bifurcation_checks_the_range_of_a() {
        let req: BifurcationRequest =
            serde_json::from_str(r#"{"a_min": 1.2, "a_max": 1.0}"#).unwrap();
        let err = BifurcationDiagramSpec::parse(&req, &Limits::default()).unwrap_err();
        assert!(
            matches!(err, ServiceError::Invalid(ref e) if e[0].pointer == "/a_max"),
            "{err:?}"
        );
    }
}
