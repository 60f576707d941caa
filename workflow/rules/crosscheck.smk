# Independent cross-check: every case and every K-th sweep point solved again by direct
# collocation (CasADi + IPOPT, sto.arm.collocation), in one job for the cases and one per
# sweep set (each starts when its own set is audited), joined into one table, and the
# figure comparing it with STO.


CROSSCHECK_PARTS = ["cases", *SWEEPS]  # one job for the cases, one per sweep set
CASE_MULTISTART = config["crosscheck"].get("case_multistart", True)
# the collocation solvers compiled by CasADi's JIT once per machine, kept beside the
# audit's (SOLVER_DIR, sweeps.smk); parallel parts compile each solver once (a file lock)
XC_COMPILED = config["crosscheck"].get("compiled", True)


rule crosscheck_part:
    input:
        lambda w: (
            expand("results/cases/{case}.json", case=CASES)
            if w.part == "cases"
            else f"results/sweeps/{w.part}.json"
        ),
    output:
        "results/crosscheck/{part}.parquet",
    log:
        "logs/crosscheck/{part}.log",
    wildcard_constraints:
        part="|".join(CROSSCHECK_PARTS),
    params:
        N=config["crosscheck"]["N"],
        sweep_every=config["crosscheck"]["sweep_every"],
        compiled=f"--compiled-solvers {SOLVER_DIR}" if XC_COMPILED else "",
        config_hash=CONFIG_HASH,
        # sweep points: warm only where the every-point audit (sweeps.smk) already ran
        # the default collocation multistart at every point
        # cases: also from the default multistart unless the config says warm only
        # (crosscheck.case_multistart: false, the smoke runs)
        flag=lambda w: (
            ("--cases" if CASE_MULTISTART else "--no-case-multistart --cases")
            if w.part == "cases"
            else ("--no-sweep-multistart --sweeps" if AUDIT_N > 0 else "--sweeps")
        ),
    priority: 10  # the critical path (see the Snakefile)
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    shell:
        "sto crosscheck {params.flag} {input}"
        " --sweep-every {params.sweep_every} --N {params.N} {params.compiled}"
        " --config-hash {params.config_hash} --out {output} 2> {log}"


# The parts, joined in the order cases, then the sweep sets (sorted): the table of one job.
rule crosscheck:
    input:
        expand("results/crosscheck/{part}.parquet", part=CROSSCHECK_PARTS),
    output:
        report(
            "results/crosscheck.parquet",
            caption="../report/crosscheck_table.rst",
            category="tables",
        ),
    log:
        "logs/crosscheck/merge.log",
    params:
        config_hash=CONFIG_HASH,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto crosscheck --merge {input} --config-hash {params.config_hash} --out {output} 2> {log}"


# STO's bang-bang controls of Figs 7 and 9 with the collocation controls overlaid; tf of
# both methods for every cross-checked record
rule crosscheck_figure:
    input:
        cases="results/cases.parquet",
        crosscheck="results/crosscheck.parquet",
    output:
        png=report(
            "paper_figures/crosscheck.png",
            caption="../../results/captions/crosscheck.rst",
            category="cross-check",
        ),
        pdf="paper_figures/crosscheck.pdf",
    log:
        "logs/figures/crosscheck.log",
    params:
        dpi=config["figures"]["dpi"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto figure crosscheck --cases {input.cases} --crosscheck {input.crosscheck}"
        " --out {output.png} --dpi {params.dpi} 2> {log}"


# The resolved singular arcs of the cases (Fig. 7) against a mesh-converged collocation:
# N = 200, 400, 800 warm from the STO record, Richardson-extrapolated (issue 11); for the
# report's "Singular arcs, resolved".
rule mesh_study:
    input:
        expand("results/cases/{case}.json", case=CASES),
    output:
        "results/mesh_study.json",
    log:
        "logs/crosscheck/mesh_study.log",
    params:
        N=config["crosscheck"].get("mesh_study_N", 200),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    shell:
        "sto crosscheck --cases {input} --mesh-study {output} --mesh-study-N {params.N}"
        " 2> {log}"
