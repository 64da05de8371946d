# Multisphere clump templates of each shape library (DESIGN.md section 5).


rule clumps:
    input:
        "results/library/{material}.h5",
    output:
        templates="results/clumps/{material}.h5",
        figure="results/figures/clumps_{material}.png",
    log:
        "logs/clumps/{material}.log",
    benchmark:
        "benchmarks/clumps/{material}.tsv"
    params:
        clumps=config["clumps"],
        body_class=get_body_class,
    priority: UPSTREAM_PRIORITY
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/clumps.py"
