//! Service names: `rg/<instance>/<topic>`, the instance from the configuration, so that tests
//! and several robots run side by side on one machine.
use core::fmt;

/// The four topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    /// Harness (or planner) → controller: [`crate::Setpoint`].
    Setpoint,
    /// Controller → plant / servo driver: [`crate::JointReference`].
    Reference,
    /// Plant / servo driver → controller: [`crate::JointState`].
    State,
    /// Controller → anyone: [`crate::ControllerTelemetry`].
    Telemetry,
}

impl Topic {
    /// All topics.
    pub const ALL: [Topic; 4] = [Topic::Setpoint, Topic::Reference, Topic::State, Topic::Telemetry];

    /// The last path element.
    pub fn as_str(self) -> &'static str {
        match self {
            Topic::Setpoint => "setpoint",
            Topic::Reference => "reference",
            Topic::State => "state",
            Topic::Telemetry => "telemetry",
        }
    }
}

/// The two event services (wake-ups that go with the publish-subscribe topics).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventTopic {
    /// Notified by the setpoint publisher after each setpoint (wakes a `triggered` controller).
    SetpointReady,
    /// Notified by the controller after each reference.
    ReferenceReady,
}

impl EventTopic {
    /// The last path element.
    pub fn as_str(self) -> &'static str {
        match self {
            EventTopic::SetpointReady => "setpoint_ready",
            EventTopic::ReferenceReady => "reference_ready",
        }
    }
}

/// Why an instance name was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InstanceError {
    /// Empty name.
    #[error("instance name is empty")]
    Empty,
    /// Longer than [`ServiceNames::MAX_INSTANCE_LEN`].
    #[error("instance name is {0} bytes; at most {max} allowed", max = ServiceNames::MAX_INSTANCE_LEN)]
    TooLong(usize),
    /// A character outside `[A-Za-z0-9_.-]`.
    #[error("instance name contains {0:?}; allowed are letters, digits, '_', '-' and '.'")]
    BadChar(char),
}

/// The service names of one instance.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ServiceNames {
    instance: String,
}

impl ServiceNames {
    /// Longest instance name (iceoryx2 allows 255 bytes for the whole service name).
    pub const MAX_INSTANCE_LEN: usize = 200;

    /// Names for `instance`, which must be `[A-Za-z0-9_.-]{1,200}`.
    pub fn new(instance: &str) -> Result<Self, InstanceError> {
        if instance.is_empty() {
            return Err(InstanceError::Empty);
        }
        if instance.len() > Self::MAX_INSTANCE_LEN {
            return Err(InstanceError::TooLong(instance.len()));
        }
        if let Some(c) = instance.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))) {
            return Err(InstanceError::BadChar(c));
        }
        Ok(Self { instance: instance.to_owned() })
    }

    /// The instance.
    pub fn instance(&self) -> &str {
        &self.instance
    }

    /// `rg/<instance>/<topic>`.
    pub fn service(&self, topic: Topic) -> String {
        format!("rg/{}/{}", self.instance, topic.as_str())
    }

    /// `rg/<instance>/<event>`.
    pub fn event(&self, event: EventTopic) -> String {
        format!("rg/{}/{}", self.instance, event.as_str())
    }
}

impl fmt::Display for ServiceNames {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "rg/{}", self.instance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_have_the_documented_shape() {
        let n = ServiceNames::new("arm-1").expect("valid");
        assert_eq!(n.service(Topic::Setpoint), "rg/arm-1/setpoint");
        assert_eq!(n.service(Topic::Telemetry), "rg/arm-1/telemetry");
        assert_eq!(ServiceNames::new(""), Err(InstanceError::Empty));
        assert_eq!(ServiceNames::new("a/b"), Err(InstanceError::BadChar('/')));
        assert!(matches!(ServiceNames::new(&"x".repeat(201)), Err(InstanceError::TooLong(201))));
    }
}
