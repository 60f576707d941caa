# The paper's figures, one plotting function each (sto.paper.figures), from the one list of
# figures (sto.paper.catalog.FIGURES), drawn by two jobs: the trajectory figures (they need
# the cases' time histories) and the sweep figures (they need the sweeps, which finish
# later). A job of its own per figure paid ~1.1 s of start-up (matplotlib, pandas) for
# ~1.1 s of drawing (benchmarks/bench_rule_startup.py; benchmarks/RESULTS.md, issue 34).
# `sto figure` writes the PDF beside the PNG. The PNG goes into Snakemake's HTML report
# (snakemake --report report.html) with the caption `sto report --captions-dir` writes: the
# printed numbers beside ours.
from sto.paper.catalog import FIGURES

TRAJECTORY_FIGURES = [f for f in FIGURES if not f.sweeps]
SWEEP_FIGURES = [f for f in FIGURES if f.sweeps]


rule trajectory_figures:
    input:
        cases="results/cases.parquet",
        histories=sorted(
            {f"results/histories/{c}.parquet" for f in TRAJECTORY_FIGURES for c in f.cases}
        ),
    output:
        [
            report(f"paper_figures/{f.name}.png", caption=f"../../results/captions/{f.name}.rst", category="cases")
            for f in TRAJECTORY_FIGURES
        ],
        [f"paper_figures/{f.name}.pdf" for f in TRAJECTORY_FIGURES],
    log:
        "logs/figures/trajectory_figures.log",
    params:
        dpi=config["figures"]["dpi"],
        names=" ".join(f.name for f in TRAJECTORY_FIGURES),
        histories=lambda w, input: os.path.dirname(input.histories[0]),
        out_dir=lambda w, output: os.path.dirname(output[0]),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=20,
    shell:
        "sto figure {params.names} --cases {input.cases} --histories-dir {params.histories}"
        " --out-dir {params.out_dir} --dpi {params.dpi} 2> {log}"


rule sweep_figures:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
    output:
        [
            report(f"paper_figures/{f.name}.png", caption=f"../../results/captions/{f.name}.rst", category="sweeps")
            for f in SWEEP_FIGURES
        ],
        [f"paper_figures/{f.name}.pdf" for f in SWEEP_FIGURES],
    log:
        "logs/figures/sweep_figures.log",
    params:
        dpi=config["figures"]["dpi"],
        names=" ".join(f.name for f in SWEEP_FIGURES),
        out_dir=lambda w, output: os.path.dirname(output[0]),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    shell:
        "sto figure {params.names} --cases {input.cases} --sweeps {input.sweeps}"
        " --out-dir {params.out_dir} --dpi {params.dpi} 2> {log}"
