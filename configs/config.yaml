# One closed-loop experiment: python -m experiments.run [group=option] [key=value ...]
defaults:
  - base_config
  - _self_
  - plant: model1
  - controller: nlgpc
  - estimator: rls
  - experiment: null
  - override hydra/job_logging: nlgpc
  # Hydra's basic sweeper that launches only the jobs not yet complete (a rerun resumes)
  - override hydra/sweeper: nlgpc_resume

hydra:
  run:
    # unique per run: the time to the second, then the process id and a random tag (run_id),
    # so runs started in the same second never share a directory
    dir: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}_${run_id:}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}_${run_id:}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  # no .hydra/ folder: each run writes its resolved config.yaml itself, and a directory that
  # already holds a run's results is refused before anything is written into it
  output_subdir: null
  # ${nlgpc_app:} is the app's package: experiments in a checkout, nlgpc_experiments installed
  callbacks:
    report_failures:
      _target_: ${nlgpc_app:}.app.failures.ReportFailures
    # completion markers (resume) and summary.csv at the sweep's root; Hydra runs the end
    # hooks in reverse order, so the summary is written before report_failures exits
    sweep:
      _target_: ${nlgpc_app:}.app.callbacks.SweepCallback
