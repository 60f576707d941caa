# Snakemake profile for SLURM (snakemake-executor-plugin-slurm, a dependency of sto):
#
#   snakemake --workflow-profile workflow/profiles/slurm
#
# One SLURM job per rule job; each rule declares threads: 1 and its mem_mb / runtime
# (minutes), which override the defaults below. Set your account and partition here or on
# the command line, e.g. --default-resources slurm_account=myacct slurm_partition=short
# (a command-line --default-resources replaces this whole list).
#
# Tested on a real single-node cluster by tests/slurm/run.sh (Debian's slurm-wlm, accounting
# off, MinJobAge one day).
executor: slurm
jobs: 60
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true
# Status polling. The plugin waits init-seconds before its first squeue/sacct, then after
# every poll that finds no finished job waits 10 s longer (at most 180 s), back to
# init-seconds when one finishes. Its default of 40 s made the smoke run (about 40 jobs of
# a few seconds) spend most of its time waiting; 5 s keeps the controller load at one
# squeue per 5 s at worst. squeue (one call for all jobs of the run) needs MinJobAge
# >= 3 x init-seconds in slurm.conf (default 300 s: fine); with a smaller MinJobAge the
# plugin itself falls back to sacct.
slurm-init-seconds-before-status-checks: 5
slurm-status-command: squeue
# Job groups: the many short jobs (a few seconds each) go to SLURM bundled, one
# submission running several of them one after another. Each SLURM job costs a submission,
# a Snakemake start inside the allocation and a status poll, often more than the job
# itself (the figures and the animations are one rule job each already: figures.smk,
# animations.smk). Groups only act on a cluster
# ("Group jobs: inactive (local execution)"): `snakemake -j2` is unchanged. A group
# component is one connected piece (e.g. one case's seed -> case chain); group-components
# puts that many components in one submission. Long jobs (sweeps, audits, cross-check
# parts) stay one SLURM job each, so they run in parallel.
# Size of a group job: `cores` does not limit the run on a cluster (`jobs` does), but
# Snakemake sizes each group job by it, running the members of a group one after another
# on one core instead of asking SLURM for one core per member.
cores: 1
groups:
  - seed=cases
  - case=cases
  - crosscheck=crosscheck_outputs
  - crosscheck_figure=crosscheck_outputs
  # the robots workflow (config/robots.yaml): each move's solve is one SLURM job; its
  # figure and animation, and the table with the report, go in groups
  - robot_figure=robot_outputs
  - robot_animation=robot_outputs
  - robot_table=robot_summary
  - robot_report=robot_summary
  # the regime map (target robots_map): each part and the merge one SLURM job each (minutes);
  # the figure and the report, seconds each, one submission (two components: both need
  # only the merge's tables)
  - robot_map_figure=robot_map_outputs
  - robot_map_report=robot_map_outputs
group-components:
  - cases=6
  - robot_outputs=6
  - robot_map_outputs=2
default-resources:
  mem_mb: 1000
  runtime: 30
  # slurm_account: myacct
  # slurm_partition: short
