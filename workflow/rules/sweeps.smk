# Minimum tf against the given distance D (Figs 4, 10, 13): one job per sweep set, one job
# linking the sets (continuation across parameters, cases), then one job per set for the
# collocation audit and the singular forms.


rule sweep:
    output:
        "results/sweeps_own/{sweep}.json",
    log:
        "logs/sweep/{sweep}.log",
    params:
        s=lambda w: config["sweeps"][w.sweep],
    priority: 10  # the critical path (see the Snakefile)
    threads: 1
    resources:
        mem_mb=1000,
        runtime=240,
    shell:
        "sto sweep --mu {params.s[mu]} --us-max {params.s[us_max]} --ue-max {params.s[ue_max]}"
        " --d-start {params.s[d_start]} --d-stop {params.s[d_stop]} --d-step {params.s[d_step]}"
        " --out {output} 2> {log}"


rule sweep_link:
    input:
        sweeps=expand("results/sweeps_own/{sweep}.json", sweep=SWEEPS),
        cases=expand("results/cases/{case}.json", case=CASES),
    output:
        sweeps=expand("results/sweeps_linked/{sweep}.json", sweep=SWEEPS),
        summary="results/sweep_link.json",
    log:
        "logs/sweep_link.log",
    priority: 10  # the critical path (see the Snakefile)
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    shell:
        "sto sweep-link --link-only --in {input.sweeps} --cases {input.cases}"
        " --out {output.sweeps} --summary {output.summary} 2> {log}"


# The audit's IPOPT solver compiled once to machine code (CasADi JIT; same results, about
# 3x faster solves), loaded by the three audit jobs: off the critical path, it runs beside
# the seeds and sweeps. Config sweep_link.compiled: false (or audit_N: 0) skips it.
# The compiled file lives in the user's cache ($STO_CACHE, default ~/.cache/sto, beside
# the compiled RK4 step kernels of sto.core.second_order), keyed by a hash of the NLP, the
# options and the CasADi version (sto.arm.collocation._compiled_solver): a clean rerun
# loads it (milliseconds) instead of compiling it again (about 8 s of gcc); any change
# of the NLP rebuilds it. results/solvers/audit.json records which files were used.
AUDIT_N = config["sweep_link"]["audit_N"]
AUDIT_COMPILED = AUDIT_N > 0 and config["sweep_link"].get("compiled", True)
SOLVER_DIR = os.path.join(
    os.environ.get("STO_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "sto")), "solvers"
)


rule audit_solver:
    output:
        "results/solvers/audit.json",
    log:
        "logs/audit_solver.log",
    params:
        audit_N=AUDIT_N,
        dir=SOLVER_DIR,
    priority: 10  # the audit jobs wait for it
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    shell:
        "sto compile-solvers --audit-N {params.audit_N} --dir {params.dir} --out {output}"
        " 2> {log}"


# The per-set steps, one job per set (they are independent): the every-point collocation
# audit (config sweep_link.audit_N; 0: none) and the singular forms.
rule sweep_audit:
    input:
        sweep="results/sweeps_linked/{sweep}.json",
        solvers="results/solvers/audit.json" if AUDIT_COMPILED else [],
    output:
        sweep="results/sweeps/{sweep}.json",
        summary="results/sweep_audit/{sweep}.json",
    log:
        "logs/sweep_audit/{sweep}.log",
    params:
        audit_N=AUDIT_N,
        compiled=f"--compiled-solvers {SOLVER_DIR}" if AUDIT_COMPILED else "",
    priority: 10  # the critical path (see the Snakefile)
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    shell:
        "sto sweep-audit --in {input.sweep} --audit-N {params.audit_N} {params.compiled}"
        " --out {output.sweep} --summary {output.summary} 2> {log}"
