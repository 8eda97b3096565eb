# One closed-loop experiment: python -m experiments.run [group=option] [key=value ...]
defaults:
  - base_config
  - _self_
  - plant: model1
  - controller: nlgpc
  - estimator: rls
  - experiment: null

hydra:
  run:
    dir: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:  # completion markers (resume) and summary.csv at the sweep's root
    sweep:
      _target_: experiments.callbacks.SweepCallback
