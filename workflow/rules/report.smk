# The reproduction report: printed against reproduced numbers, errata, what is not reproduced,
# the cross-check by direct collocation.


rule report:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
        crosscheck="results/crosscheck.parquet",
        sweep_link="results/sweep_link.json",
        figures=expand("paper_figures/{name}.png", name=FIGURE_NAMES),
        crosscheck_figure="paper_figures/crosscheck.png",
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
        " --crosscheck {input.crosscheck} --sweep-link {input.sweep_link}"
        " --tolerance {params.tolerance} --out {output} 2> {log}"
