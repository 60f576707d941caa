# The reproduction report: printed against reproduced numbers, errata, what is not reproduced,
# the cross-check by direct collocation.


rule report:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
        crosscheck="results/crosscheck.parquet",
        figures=expand("paper_figures/{name}.png", name=FIGURE_NAMES),
        crosscheck_figure="paper_figures/crosscheck.png",
    output:
        "paper_figures/REPORT.md",
    log:
        "logs/report.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto report --cases {input.cases} --sweeps {input.sweeps}"
        " --crosscheck {input.crosscheck} --out {output} 2> {log}"
