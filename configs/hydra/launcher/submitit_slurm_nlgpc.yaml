# @package hydra.launcher
# A Slurm cluster through submitit: one Slurm array task per sweep job.
#   python -m experiments.run -m hydra/launcher=submitit_slurm_nlgpc \
#       hydra.launcher.partition=<your partition> hydra.sweep.dir=<shared folder> \
#       controller.lam=1e-4,1e-2,1 seed='range(0,100)'
# Every key of submitit_slurm can be overridden the same way (account, qos, mem_gb …);
# docs/replication.md lists the steps.
defaults:
  - submitit_slurm
  - _self_

partition: null  # sbatch --partition; null: the cluster's default partition
timeout_min: 20  # sbatch --time, minutes per job (one closed-loop run takes well under 1 s)
cpus_per_task: 1  # sbatch --cpus-per-task: a run is single-threaded numpy
mem_gb: 2  # sbatch --mem, GB per job
nodes: 1
tasks_per_node: 1
array_parallelism: 64  # at most this many jobs of the sweep's array run at once (%64)
max_num_timeout: 0  # no requeue on timeout: a rerun of the sweep resumes instead
setup:  # shell lines run in the job before Python: one thread per job
  - export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
