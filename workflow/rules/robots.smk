# The robots workflow (sto.robots.moves, config/robots.yaml): one job per move (STO without
# a guess, then the collocation warm from STO's answer and its mesh error), one table, one
# figure and one animation per move, the report's robots section.
#
#   snakemake -j2 --configfile config/robots.yaml   # target `robots` (the Snakefile)
from sto.cli.robots import robot_flags

ROBOTS = config.get("robots", {})
ROBOT_MOVES = sorted(ROBOTS.get("moves", {}))
ROBOT_NAMES = "|".join(ROBOT_MOVES) or "__none__"


rule robot_solve:
    output:
        record="results/robots/{move}.json",
        history="results/robots/histories/{move}.parquet",
    log:
        "logs/robots/{move}.log",
    wildcard_constraints:
        move=ROBOT_NAMES,
    params:
        flags=lambda w: robot_flags(w.move, ROBOTS["moves"][w.move]),
        N=ROBOTS.get("N", 200),
        config_hash=CONFIG_HASH,
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    shell:
        "sto robot solve {params.flags} --N {params.N} --config-hash {params.config_hash}"
        " --out {output.record} --history {output.history} 2> {log}"


rule robot_table:
    input:
        expand("results/robots/{move}.json", move=ROBOT_MOVES),
    output:
        report("results/robots.parquet", caption="../report/robots_table.rst", category="robots"),
    log:
        "logs/robots/table.log",
    params:
        config_hash=CONFIG_HASH,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto robot table --in {input} --config-hash {params.config_hash} --out {output} 2> {log}"


rule robot_figure:
    input:
        record="results/robots/{move}.json",
        history="results/robots/histories/{move}.parquet",
    output:
        png=report(
            "paper_figures/robots/{move}.png",
            caption="../report/robot_figure.rst",
            category="robots",
            subcategory="figures",
        ),
        pdf="paper_figures/robots/{move}.pdf",
    log:
        "logs/robots/{move}_figure.log",
    wildcard_constraints:
        move=ROBOT_NAMES,
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto robot figure --record {input.record} --history {input.history}"
        " --dpi {params.dpi} --out {output.png} 2> {log}"


rule robot_animation:
    input:
        record="results/robots/{move}.json",
        history="results/robots/histories/{move}.parquet",
    output:
        report(
            "paper_figures/robots/{move}.gif",
            caption="../report/robot_animation.rst",
            category="robots",
            subcategory="animations",
        ),
    log:
        "logs/robots/{move}_animation.log",
    wildcard_constraints:
        move=ROBOT_NAMES,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto robot animate --record {input.record} --history {input.history}"
        " --out {output} 2> {log}"


rule robot_report:
    input:
        "results/robots.parquet",
    output:
        report("paper_figures/ROBOTS.md", caption="../report/robots_md.rst", category="robots"),
    log:
        "logs/robots/report.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto robot report --table {input} --out {output} 2> {log}"

