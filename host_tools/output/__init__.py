"""The output layer: where a command writes (folders it owns, by content), strict JSON, and
the errors a user is shown in one line."""
