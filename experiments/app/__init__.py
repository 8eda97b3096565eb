"""The application: the CLI, composing and validating configs, running one config or a
batch, sweeps and their callbacks, IO, provenance, and :mod:`~experiments.app.settings`,
a run's config read as typed values (the only reader of config keys outside the
builders)."""
