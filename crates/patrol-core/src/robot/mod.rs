//! Robot simulation and patrol-quality metrics (the paper's §5).
//!
//! A differential-drive robot, modelled as a unicycle ([`unicycle`]), follows
//! a plan's waypoints under the Lee et al. (2000) control law ([`control`],
//! eqs. 11–12), integrated by fixed-step RK4 with optional actuator limits
//! ([`limits`]) and wheel speeds ([`wheels`]); [`params`] validates what a
//! request states about the robot.
//!
//! Pure and synchronous, like the rest of the core.

pub mod control;
pub mod error;
pub mod limits;
pub mod params;
pub mod unicycle;
pub mod wheels;

pub use control::{Command, LeeGains, TrackingError, wrap_angle};
pub use error::{SimulationError, SweepError};
pub use limits::Limits;
pub use params::{InitialPose, RobotConfig, RobotParams};
pub use unicycle::{Pose, Rk4Step, Unicycle};
pub use wheels::{WheelGeometry, WheelSpeeds};
