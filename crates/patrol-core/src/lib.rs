//! # patrol-core
//!
//! Chaotic boundary-patrol path planning after Curiac & Volosencu, *A 2D
//! chaotic path planning for mobile robots accomplishing boundary
//! surveillance missions in adversarial conditions* (Commun Nonlinear Sci
//! Numer Simulat, 2014).
//!
//! A Hénon map ([`henon`], eq. 1) evolves in a frame whose origin slides
//! along a closed contour ([`contour`]); its state, fitted to a vicinity of
//! diameter d ([`vicinity`], eq. 10), is added to the contour sample
//! ([`plan`], eqs. 3 and 13). The waypoints are deterministic for whoever
//! knows the seed, stay within the vicinity, and keep the map's positive
//! Lyapunov exponent ([`analysis`], eqs. 4–7). A differential-drive robot
//! follows them under the Lee et al. control law ([`robot`], §5, eqs.
//! 11–12), with lap and surveillance metrics and vicinity sweeps (Fig. 11).
//!
//! Pure and synchronous: no I/O, no global state, no async.
//!
//! ```
//! use nalgebra::Point2;
//! use patrol_core::contour::{Contour, Polygon, Sampling};
//! use patrol_core::{Adaptation, ChaosSpec, Orientation, Plan, Vicinity};
//!
//! let polygon = Polygon::new(vec![Point2::new(-4.0, -4.0), Point2::new(-2.0, 4.0), Point2::new(4.0, 4.0)])?;
//! let contour = Contour::Polygon(polygon).sample(Sampling::Spacing(0.5))?;
//! let vicinity = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed)?;
//! let plan = Plan::new(contour, vicinity, ChaosSpec::from_key("north-fence")?);
//! for waypoint in plan.waypoints().take(100) {
//!     let w = waypoint?;
//!     let c = plan.contour().sample_for_index(w.index).point;
//!     assert!(((w.x - c.x).powi(2) + (w.y - c.y).powi(2)).sqrt() <= 0.8);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod analysis;
pub mod chaos;
pub mod contour;
pub mod error;
pub mod fleet;
pub mod geometry;
pub mod henon;
pub mod keyed;
/// The paper's case studies (§5), defined once.
pub mod paper;
pub mod plan;
pub mod progress;
pub mod robot;
pub mod trapping;
pub mod vicinity;

pub use chaos::{BoundingCircle, ChaosSpec, ValidatedSeeds, seed_from_key};
pub use error::{ChaosError, ContourError, PlanError, VicinityError};
pub use henon::{HenonParams, HenonState, Orbit};
pub use keyed::{ChaosSecret, Reseeding};
pub use plan::{Plan, PlanState, Planner, Waypoint};
pub use progress::{NoProgress, Progress, Stopped};
pub use robot::{RobotConfig, RobotParams, Simulation, SimulationError, SweepError};
pub use vicinity::{Adaptation, Orientation, Vicinity};
