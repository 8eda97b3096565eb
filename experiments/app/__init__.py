"""The application: the CLI, composing and validating configs, running one config or a
batch, sweeps and their callbacks, IO, provenance."""
