# The regime atlas (sto.arm.atlas): one job per row, one merge job per atlas (continuation
# across rows, boundary bisection, tables), one figure per atlas, the report's atlas section.
#
#   snakemake -j2 atlas --configfile config/atlas.yaml
from sto.cli.atlas import atlas_row_files, atlas_row_flags

ATLAS = config.get("atlas", {})
ATLAS_MAPS = sorted(ATLAS.get("maps", {}))
ATLAS_NAMES = "|".join(ATLAS_MAPS) or "__none__"


rule atlas_row:
    output:
        "results/atlas/{atlas}/row{row}.json",
    log:
        "logs/atlas/{atlas}/row{row}.log",
    wildcard_constraints:
        atlas=ATLAS_NAMES,
        row=r"[0-9]+",
    params:
        flags=lambda w: atlas_row_flags(ATLAS, w.atlas, int(w.row)),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=60,
    shell:
        "sto atlas row {params.flags} --out {output} 2> {log}"


rule atlas_merge:
    input:
        lambda w: atlas_row_files(ATLAS, w.atlas),
    output:
        points="results/atlas_{atlas}.parquet",
        boundaries="results/atlas_{atlas}_boundaries.parquet",
    log:
        "logs/atlas/{atlas}/merge.log",
    wildcard_constraints:
        atlas=ATLAS_NAMES,
    params:
        tol=ATLAS.get("bisect_tol", 1e-3),
        config_hash=CONFIG_HASH,
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    shell:
        "sto atlas merge --in {input} --bisect-tol {params.tol} --config-hash"
        " {params.config_hash} --out {output.points} --boundaries-out {output.boundaries}"
        " 2> {log}"


rule atlas_figure:
    input:
        points="results/atlas_{atlas}.parquet",
        boundaries="results/atlas_{atlas}_boundaries.parquet",
    output:
        png="paper_figures/atlas_{atlas}.png",
        pdf="paper_figures/atlas_{atlas}.pdf",
    log:
        "logs/atlas/{atlas}/figure.log",
    wildcard_constraints:
        atlas=ATLAS_NAMES,
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto atlas figure --table {input.points} --boundaries {input.boundaries}"
        " --dpi {params.dpi} --out {output.png} 2> {log}"


rule atlas_report:
    input:
        points=expand("results/atlas_{atlas}.parquet", atlas=ATLAS_MAPS),
        boundaries=expand("results/atlas_{atlas}_boundaries.parquet", atlas=ATLAS_MAPS),
        sweeps="results/sweeps.parquet" if ATLAS.get("compare_sweeps") else [],
    output:
        "paper_figures/ATLAS.md",
    log:
        "logs/atlas/report.log",
    params:
        sweeps="--sweeps results/sweeps.parquet" if ATLAS.get("compare_sweeps") else "",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto atlas report --tables {input.points} {params.sweeps} --out {output} 2> {log}"


rule atlas:
    input:
        expand("results/atlas_{atlas}.parquet", atlas=ATLAS_MAPS),
        expand("results/atlas_{atlas}_boundaries.parquet", atlas=ATLAS_MAPS),
        expand("paper_figures/atlas_{atlas}.{ext}", atlas=ATLAS_MAPS, ext=("png", "pdf")),
        "paper_figures/ATLAS.md",
