# The robots workflow (sto.robots.moves, config/robots.yaml): one job per move (STO without
# a guess, then the collocation warm from STO's answer and its mesh error), one table, one
# figure and one animation per move, the report's robots section.
#
#   snakemake -j2 --configfile config/robots.yaml   # target `robots` (the Snakefile)
#
# The regime map of a planar arm (robots.map; sto.robots.regime_map), its own target as the
# atlas is, not part of `robots`: one job per part of the D grid (no-guess anchors,
# continuation, polish), one merge job (the parts' edge solutions followed across the
# cuts, the polish and step searches on the whole grid, the boundaries), the figure and
# the map's section of the robots report.
#
#   snakemake -j2 robots_map --configfile config/robots.yaml
from sto.cli.robot_map import robot_map_flags, robot_map_part_files
from sto.cli.robots import robot_flags

ROBOTS = config.get("robots", {})
ROBOT_MOVES = sorted(ROBOTS.get("moves", {}))
ROBOT_NAMES = "|".join(ROBOT_MOVES) or "__none__"
ROBOT_MAP = ROBOTS.get("map", {})
ROBOT_MAP_PARTS = robot_map_part_files(ROBOT_MAP) if ROBOT_MAP else []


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



rule robot_map_part:
    output:
        "results/robots_map/part{part}.json",
    log:
        "logs/robots_map/part{part}.log",
    wildcard_constraints:
        part=r"[0-9]+",
    params:
        flags=robot_map_flags(ROBOT_MAP),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    shell:
        "sto robot map-part {params.flags} --part {wildcards.part} --out {output} 2> {log}"


rule robot_map_merge:
    input:
        ROBOT_MAP_PARTS,
    output:
        points=report(
            "results/robots_map.parquet",
            caption="../report/robots_map_table.rst",
            category="robots",
            subcategory="regime map",
        ),
        boundaries="results/robots_map_boundaries.parquet",
    log:
        "logs/robots_map/merge.log",
    params:
        config_hash=CONFIG_HASH,
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    shell:
        "sto robot map-merge --in {input} --config-hash {params.config_hash}"
        " --out {output.points} --boundaries-out {output.boundaries} 2> {log}"


rule robot_map_figure:
    input:
        points="results/robots_map.parquet",
        boundaries="results/robots_map_boundaries.parquet",
    output:
        png=report(
            "paper_figures/robots_map.png",
            caption="../report/robots_map_figure.rst",
            category="robots",
            subcategory="regime map",
        ),
        pdf="paper_figures/robots_map.pdf",
    log:
        "logs/robots_map/figure.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto robot map-figure --table {input.points} --boundaries {input.boundaries}"
        " --dpi {params.dpi} --out {output.png} 2> {log}"


rule robot_map_report:
    input:
        points="results/robots_map.parquet",
        boundaries="results/robots_map_boundaries.parquet",
    output:
        report(
            "paper_figures/ROBOTS_MAP.md",
            caption="../report/robots_map_md.rst",
            category="robots",
            subcategory="regime map",
        ),
    log:
        "logs/robots_map/report.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto robot map-report --table {input.points} --boundaries {input.boundaries}"
        " --figure robots_map.png --out {output} 2> {log}"


# the regime map's target (not part of `robots`: the map costs several minutes of both cores)
rule robots_map:
    input:
        "results/robots_map.parquet",
        "results/robots_map_boundaries.parquet",
        expand("paper_figures/robots_map.{ext}", ext=("png", "pdf")),
        "paper_figures/ROBOTS_MAP.md",
