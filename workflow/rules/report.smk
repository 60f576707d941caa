# The reproduction report: printed against reproduced numbers, errata, what is not reproduced,
# the cross-check by direct collocation; and the figure captions of Snakemake's HTML report.


rule report:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
        crosscheck="results/crosscheck.parquet",
        mesh_study="results/mesh_study.json",
        sweep_link="results/sweep_link.json",
        sweep_audit=expand("results/sweep_audit/{sweep}.json", sweep=SWEEPS),
        figures=expand("paper_figures/{name}.png", name=FIGURE_NAMES),
        crosscheck_figure="paper_figures/crosscheck.png",
    output:
        md=report("paper_figures/REPORT.md", caption="../report/report_md.rst", category="report"),
        captions=expand(
            "results/captions/{name}.rst", name=(*FIGURE_NAMES, CROSSCHECK_FIGURE)
        ),
    log:
        "logs/report.log",
    params:
        captions_dir=lambda w, output: os.path.dirname(output.captions[0]),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto report --cases {input.cases} --sweeps {input.sweeps}"
        " --crosscheck {input.crosscheck} --mesh-study {input.mesh_study}"
        " --sweep-link {input.sweep_link} {input.sweep_audit}"
        " --out {output.md} --captions-dir {params.captions_dir} 2> {log}"
