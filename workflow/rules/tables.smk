# JSON records -> parquet tables (schemas: sto.io.tables); the cases' time histories are
# written by rule case (sto case --history).


rule table_cases:
    input:
        expand("results/cases/{case}.json", case=CASES),
    output:
        report("results/cases.parquet", caption="../report/cases_table.rst", category="tables"),
    log:
        "logs/tables/cases.log",
    params:
        config_hash=CONFIG_HASH,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto table cases --in {input} --config-hash {params.config_hash} --out {output} 2> {log}"


rule table_sweeps:
    input:
        expand("results/sweeps/{sweep}.json", sweep=SWEEPS),
    output:
        report("results/sweeps.parquet", caption="../report/sweeps_table.rst", category="tables"),
    log:
        "logs/tables/sweeps.log",
    params:
        config_hash=CONFIG_HASH,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "sto table sweeps --in {input} --config-hash {params.config_hash} --out {output} 2> {log}"

