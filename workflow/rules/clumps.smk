# Multisphere clump templates of each shape library (DESIGN.md section 5).


rule clumps:
    input:
        "results/library/{material}.h5",
    output:
        templates="results/clumps/{material}.h5",
        figure=report(
            "results/figures/clumps_{material}.png",
            caption="../report/clumps.rst",
            category="Clumps",
            subcategory="Templates",
            labels={"material": "{material}"},
        ),
    log:
        "logs/clumps/{material}.log",
    benchmark:
        "benchmarks/clumps/{material}.tsv"
    priority: UPSTREAM_PRIORITY
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        knobs=get_clump_knobs,
    script:
        "../scripts/clumps.py"


rule clump_errors:
    input:
        get_clump_files,
    output:
        report(
            "results/figures/clump_errors.png",
            caption="../report/clump_errors.rst",
            category="Clumps",
            subcategory="Shape errors",
            labels={"figure": "per-body errors, every library"},
        ),
    log:
        "logs/clump_errors.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        runtime=5,
    script:
        "../scripts/clump_errors.py"
