# The printed trajectories: a Seed guess (Eqs 31-32), then STO from it plus the global search.


rule seed:
    output:
        "results/seeds/{case}.json",
    log:
        "logs/seed/{case}.log",
    params:
        flags=lambda w: seed_flags(config["cases"][w.case]),
    priority: 10  # the critical path (see the Snakefile)
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    shell:
        "sto seed {params.flags} --out {output} 2> {log}"


rule case:
    input:
        "results/seeds/{case}.json",
    output:
        record="results/cases/{case}.json",
        # the time history (`sto history`) in the same job: a separate job per case
        # spent ~2 s of its 2 s on imports
        history="results/histories/{case}.parquet",
    log:
        "logs/case/{case}.log",
    params:
        figure=lambda w: config["cases"][w.case]["figure"],
    priority: 10  # the critical path (see the Snakefile)
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    shell:
        "sto case {params.figure} --seed {input} --out {output.record}"
        " --history {output.history} 2> {log}"
