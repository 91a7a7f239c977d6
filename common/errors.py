"""One error hierarchy for the project. Messages name the offending value."""


class BcpilotError(Exception):
    """Base of every error the project raises on purpose."""


class ConfigError(BcpilotError):
    """A config file is missing, malformed, has an unknown key or a bad value."""


class LinkError(BcpilotError):
    """The MAVLink link failed: no heartbeat, wrong peer, timeout."""


class LinkClosedError(LinkError):
    """The vehicle closed a stream link (TCP EOF or reset): nothing more can be sent or
    received on it. Raised once, where pymavlink would print and retry in a busy loop."""


class LogFormatError(BcpilotError):
    """A telemetry log is unreadable or lacks a message it needs."""


class CheckpointError(BcpilotError):
    """A checkpoint is unreadable or does not match this runtime."""
