# @package hydra.sweeper
# Hydra's basic sweeper, but a job whose directory already holds its complete outputs
# (.complete.json for the same config) is not launched: a complete sweep run again
# submits nothing (experiments/app/resume.py).
_target_: hydra_plugins.nlgpc_resume.resume_sweeper.ResumeSweeper
max_batch_size: null
params: null
