# Snakemake profile for SLURM (snakemake-executor-plugin-slurm, a dependency of sto):
#
#   snakemake --workflow-profile workflow/profiles/slurm
#
# One SLURM job per rule job; each rule declares threads: 1 and its mem_mb / runtime
# (minutes), which override the defaults below. Set your account and partition here or on
# the command line, e.g. --default-resources slurm_account=myacct slurm_partition=short
# (a command-line --default-resources replaces this whole list).
executor: slurm
jobs: 60
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  mem_mb: 1000
  runtime: 30
  # slurm_account: myacct
  # slurm_partition: short
