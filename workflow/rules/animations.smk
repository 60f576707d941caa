# The animations of the printed cases (sto.paper.animations): the arm moving with its tip path
# and a cursor running along the controls, GIFs in Snakemake's HTML report, linked from
# REPORT.md. One job draws them all: a job of its own per case paid ~1.1 s of start-up
# (matplotlib, pandas) for ~1.2 s of drawing (benchmarks/bench_rule_startup.py;
# benchmarks/RESULTS.md, issue 34).


rule animations:
    input:
        cases="results/cases.parquet",
        histories=expand("results/histories/{case}.parquet", case=CASES),
    output:
        [
            report(
                f"paper_figures/animations/{case}.gif",
                caption="../report/animation.rst",
                category="animations",
                labels={"case": case},
            )
            for case in CASES
        ],
    log:
        "logs/animations/animations.log",
    params:
        cases=" ".join(CASES),
        histories=lambda w, input: os.path.dirname(input.histories[0]),
        out_dir=lambda w, output: os.path.dirname(output[0]),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    shell:
        "sto animate {params.cases} --cases {input.cases} --histories-dir {params.histories}"
        " --out-dir {params.out_dir} 2> {log}"
