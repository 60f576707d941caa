# One figure, one plotting function (sto.paper.figures), one rule, generated from the one
# list of figures (sto.paper.catalog.FIGURES). `sto figure` writes the PDF beside the PNG.
# The PNG goes into Snakemake's HTML report (snakemake --report report.html) with the
# caption `sto report --captions-dir` writes: the printed numbers beside ours.
from sto.paper.catalog import FIGURES


def figure_inputs(fig):
    inputs = {"cases": "results/cases.parquet"}
    if fig.sweeps:
        inputs["sweeps"] = "results/sweeps.parquet"
    else:
        inputs["histories"] = [f"results/histories/{c}.parquet" for c in fig.cases]
    return inputs


def figure_flags(fig):
    if fig.sweeps:
        return "--sweeps results/sweeps.parquet"
    return "--histories-dir results/histories"


for fig in FIGURES:

    rule:
        name:
            fig.name
        input:
            **figure_inputs(fig),
        output:
            png=report(
                f"paper_figures/{fig.name}.png",
                caption=f"../../results/captions/{fig.name}.rst",
                category="sweeps" if fig.sweeps else "cases",
            ),
            pdf=f"paper_figures/{fig.name}.pdf",
        log:
            f"logs/figures/{fig.name}.log",
        params:
            dpi=config["figures"]["dpi"],
            name=fig.name,
            flags=figure_flags(fig),
        threads: 1
        resources:
            mem_mb=1000,
            runtime=5,
        shell:
            "sto figure {params.name} --cases {input.cases} {params.flags}"
            " --out {output.png} --dpi {params.dpi} 2> {log}"
