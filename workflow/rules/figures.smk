# One figure, one plotting function (sto.plots), one rule. `sto figure` writes the PDF beside
# the PNG.


# Fig. 3: fixed end points, theta_e(tf) = 0 and -360 deg (cases 3a, 3b)
rule fig03:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig03a.parquet", "results/histories/fig03b.parquet"],
    output:
        png="paper_figures/fig03.png",
        pdf="paper_figures/fig03.pdf",
    log:
        "logs/figures/fig03.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig03 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 4: tf against D, mu = 1, by regime
rule fig04:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
    output:
        png="paper_figures/fig04.png",
        pdf="paper_figures/fig04.pdf",
    log:
        "logs/figures/fig04.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig04 --cases {input.cases} --sweeps {input.sweeps}"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 5: D/L = 1.4
rule fig05:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig05.parquet"],
    output:
        png="paper_figures/fig05.png",
        pdf="paper_figures/fig05.pdf",
    log:
        "logs/figures/fig05.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig05 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 6: D/L = 1.5
rule fig06:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig06.parquet"],
    output:
        png="paper_figures/fig06.png",
        pdf="paper_figures/fig06.pdf",
    log:
        "logs/figures/fig06.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig06 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 7: D/L = 2.6, singular arc
rule fig07:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig07.parquet"],
    output:
        png="paper_figures/fig07.png",
        pdf="paper_figures/fig07.pdf",
    log:
        "logs/figures/fig07.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig07 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 8: D/L = 2.7, shortest symmetric
rule fig08:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig08.parquet"],
    output:
        png="paper_figures/fig08.png",
        pdf="paper_figures/fig08.pdf",
    log:
        "logs/figures/fig08.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig08 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 9: D/L = 3.9
rule fig09:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig09.parquet"],
    output:
        png="paper_figures/fig09.png",
        pdf="paper_figures/fig09.pdf",
    log:
        "logs/figures/fig09.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig09 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 10: mu = 1 against mu = 2
rule fig10:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
    output:
        png="paper_figures/fig10.png",
        pdf="paper_figures/fig10.pdf",
    log:
        "logs/figures/fig10.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig10 --cases {input.cases} --sweeps {input.sweeps}"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 11: mu = 2, D/L = 3.8, suboptimal
rule fig11:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig11.parquet"],
    output:
        png="paper_figures/fig11.png",
        pdf="paper_figures/fig11.pdf",
    log:
        "logs/figures/fig11.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig11 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 12: mu = 2, D/L = 3.8, optimal
rule fig12:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig12.parquet"],
    output:
        png="paper_figures/fig12.png",
        pdf="paper_figures/fig12.pdf",
    log:
        "logs/figures/fig12.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig12 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 13: us_max = 0.5 against 1
rule fig13:
    input:
        cases="results/cases.parquet",
        sweeps="results/sweeps.parquet",
    output:
        png="paper_figures/fig13.png",
        pdf="paper_figures/fig13.pdf",
    log:
        "logs/figures/fig13.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig13 --cases {input.cases} --sweeps {input.sweeps}"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 14: us_max = 0.5, D/L = 3.8
rule fig14:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig14.parquet"],
    output:
        png="paper_figures/fig14.png",
        pdf="paper_figures/fig14.pdf",
    log:
        "logs/figures/fig14.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig14 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"

# Fig. 15: time-optimal against conventional
rule fig15:
    input:
        cases="results/cases.parquet",
        histories=["results/histories/fig15opt.parquet", "results/histories/fig15conv.parquet"],
    output:
        png="paper_figures/fig15.png",
        pdf="paper_figures/fig15.pdf",
    log:
        "logs/figures/fig15.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure fig15 --cases {input.cases} --histories-dir results/histories"
        " --out {output.png} --dpi {params.dpi} 2> {log}"
