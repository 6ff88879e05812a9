//! What `rg-harness run` is asked to do: the command line's choices.
use std::path::PathBuf;

/// What `rg-harness run` was asked to do.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// System configuration file.
    pub config: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// Override `harness.duration_s`.
    pub duration_s: Option<f64>,
    /// Override `instance` (for parallel runs).
    pub instance: Option<String>,
    /// Where `rg-controller` and `rg-plant` are (default: next to this executable).
    pub bin_dir: Option<PathBuf>,
    /// Spawn nothing: stream to the controller and plant already running on the instance.
    pub attach: bool,
    /// The controller runs on another host, reached through `rg-tunnel` (implies `attach`):
    /// ready when its first reference arrives (no joint state crosses); references lost on the
    /// way are reported, not a failure.
    pub remote: bool,
    /// Fault-injection schedule ([`crate::live::inject`]).
    pub inject: Option<String>,
    /// How the setpoints are streamed.
    pub stream: StreamOptions,
}

/// Command-line choices of the setpoint stream.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StreamOptions {
    /// Setpoints per second (default `harness.setpoint_rate_hz`); the motion is the same.
    pub setpoint_rate_hz: Option<f64>,
    /// Send the path's velocity with `FLAG_FEED_FORWARD`.
    pub feed_forward: bool,
    /// Each setpoint is sent up to this much after its nominal time (uniform), µs.
    pub jitter_us: f64,
}
