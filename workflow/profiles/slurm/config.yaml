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
default-resources:
  mem_mb: 1000
  runtime: 30
  # slurm_account: myacct
  # slurm_partition: short
