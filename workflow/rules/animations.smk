# One animation per printed case (sto.paper.animations): the arm moving with its tip path and
# a cursor running along the controls, a GIF in Snakemake's HTML report, linked from REPORT.md.


rule animation:
    input:
        cases="results/cases.parquet",
        history="results/histories/{case}.parquet",
    output:
        report(
            "paper_figures/animations/{case}.gif",
            caption="../report/animation.rst",
            category="animations",
        ),
    log:
        "logs/animations/{case}.log",
    params:
        histories=lambda w, input: os.path.dirname(input.history),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto animate {wildcards.case} --cases {input.cases} --histories-dir {params.histories}"
        " --out {output} 2> {log}"
