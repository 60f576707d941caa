# The reproduction report: printed against reproduced numbers, errata, what is not reproduced.


rule report:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
        figures=expand("paper_figures/{name}.png", name=FIGURE_NAMES),
    output:
        "paper_figures/REPORT.md",
    log:
        "logs/report.log",
    params:
        tolerance=config["report"]["tolerance"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto report --cases {input.cases} --sweeps {input.sweeps}"
        " --tolerance {params.tolerance} --out {output} 2> {log}"
