# Shape libraries L_B, L_C, L_F and their statistics (paper 2.3, Fig. 11).


rule library:
    input:
        "results/contours/{material}.h5",
    output:
        "results/library/{material}.h5",
    log:
        "logs/library/{material}.log",
    benchmark:
        "benchmarks/library/{material}.tsv"
    params:
        shapes=config["shapes"],
        library_name=get_library_name,
    priority: UPSTREAM_PRIORITY
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/library.py"


rule library_sheet:
    input:
        "results/library/{material}.h5",
    output:
        "results/figures/library_{material}.png",
    log:
        "logs/library_sheet/{material}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/library_sheet.py"


rule library_stats:
    input:
        get_libraries,
    output:
        figure="results/figures/fig11_shape_indexes.png",
        table="results/library/stats.json",
    log:
        "logs/library_stats.log",
    params:
        bins=config["library"]["stats_bins"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/library_stats.py"
