//! `rg-ipc`: the contract between the controller, the plant (or a real servo driver) and the
//! harness, over iceoryx2 publish-subscribe in shared memory.
//!
//! * [`messages`]: the `#[repr(C)]` payloads, fixed capacity ([`MAX_JOINTS`], [`MAX_TASK`]) with
//!   explicit counts, a layout version, sequence numbers and CLOCK_MONOTONIC nanosecond stamps.
//!   The field-by-field layout, for a C or C++ peer, is documented there and tested with
//!   `core::mem::offset_of!`.
//! * [`names`]: service names `rg/<instance>/<topic>`.
//! * [`ports`]: node and port set-up with each service's settings fixed in one place, dead-node
//!   clean-up, and the allocation-free `newest` / `send` helpers the cycle uses.
//! * [`time`]: the contract's CLOCK_MONOTONIC instants and spans, typed.
#![deny(missing_docs)]

#[cfg(feature = "transport")]
pub mod layout;
pub mod messages;
pub mod names;
#[cfg(feature = "transport")]
pub mod ports;
pub mod time;

pub use messages::{ControllerTelemetry, JointReference, JointState, Setpoint, LAYOUT_VERSION, MAX_JOINTS, MAX_TASK};
pub use names::{EventTopic, InstanceError, ServiceNames, Topic};
