# Reproduction of Meier & Bryson (1990): every printed trajectory, the D sweeps of
# Figs 4, 10 and 13, the paper's figures, a cross-check by direct collocation and the
# reproduction report.
#
#   snakemake -j2                                  # the paper's full run (config/config.yaml)
#   snakemake -j2 --configfile config/smoke.yaml   # the tiny CI run
#   snakemake --report report.html                 # after a run: Snakemake's HTML report
#   snakemake -j2 atlas --configfile config/atlas.yaml  # the regime atlas (own target)
#   snakemake -j2 --configfile config/robots.yaml  # robot arms (target robots, robots.smk)
#   snakemake -j2 robots_map --configfile config/robots.yaml  # three-link regime map (own target)
#
# All logic lives in the package; every rule calls the `sto` command line.
#
# Scheduling on 2 cores: the chain seed -> case -> sweep -> sweep_link -> sweep_audit ->
# crosscheck_part is the critical path (the audit and the cross-check need every case and
# sweep), so its rules carry `priority: 10`; the animations and the figures fill the cores
# that the chain leaves free.
import os

from snakemake.utils import min_version, validate

from sto.cli.pipeline import check_config, seed_flags
from sto.io.tables import config_hash
from sto.paper.catalog import CROSSCHECK_FIGURE, FIGURE_NAMES

min_version("8.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


validate(config, "workflow/schemas/config.schema.yaml")
check_config(config)  # what the schema cannot express (d_stop >= d_start, case names)

CONFIG_HASH = config_hash(config)
CASES = sorted(config["cases"])
SWEEPS = sorted(config["sweeps"])


wildcard_constraints:
    case=r"fig[0-9]{2}[a-z]*",
    sweep=r"[A-Za-z0-9_]+",


include: "workflow/rules/cases.smk"
include: "workflow/rules/sweeps.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/crosscheck.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/animations.smk"
include: "workflow/rules/atlas.smk"
include: "workflow/rules/robots.smk"


rule all:
    input:
        "results/cases.parquet",
        "results/sweeps.parquet",
        expand("results/histories/{case}.parquet", case=CASES),
        expand("paper_figures/{name}.{ext}", name=FIGURE_NAMES, ext=("png", "pdf")),
        expand("paper_figures/animations/{case}.gif", case=CASES),
        "results/crosscheck.parquet",
        expand("paper_figures/crosscheck.{ext}", ext=("png", "pdf")),
        "paper_figures/REPORT.md",
    # the paper's run, unless the config has a robots section (config/robots.yaml)
    default_target: not ROBOT_MOVES


# robot arms (workflow/rules/robots.smk); here, not in the include: Snakemake ignores a
# default_target set inside an included file
rule robots:
    input:
        "results/robots.parquet",
        expand("paper_figures/robots/{move}.{ext}", move=ROBOT_MOVES, ext=("png", "pdf", "gif")),
        "paper_figures/ROBOTS.md",
    default_target: bool(ROBOT_MOVES)
