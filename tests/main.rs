//! The integration tests: physics against closed forms and published values, and the CLI end to end.
