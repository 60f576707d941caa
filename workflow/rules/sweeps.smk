# Minimum tf against the given distance D (Figs 4, 10, 13), one job per sweep set.


rule sweep:
    output:
        "results/sweeps/{sweep}.json",
    log:
        "logs/sweep/{sweep}.log",
    params:
        s=lambda w: config["sweeps"][w.sweep],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=240,
    shell:
        "sto sweep --mu {params.s[mu]} --us-max {params.s[us_max]} --ue-max {params.s[ue_max]}"
        " --d-start {params.s[d_start]} --d-stop {params.s[d_stop]} --d-step {params.s[d_step]}"
        " --out {output} 2> {log}"
