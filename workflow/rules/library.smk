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
    priority: UPSTREAM_PRIORITY
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        shapes=config["shapes"],
        library_name=get_library_name,
    script:
        "../scripts/library.py"


rule library_sheet:
    input:
        "results/library/{material}.h5",
    output:
        report(
            "results/figures/library_{material}.png",
            caption="../report/library_sheet.rst",
            category="Shape libraries",
            subcategory="Library sheets",
            labels={"material": "{material}"},
        ),
    log:
        "logs/library_sheet/{material}.log",
    conda:
        "../envs/gsmtools.yaml"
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
        figure=report(
            "results/figures/fig11_shape_indexes.png",
            caption="../report/fig11_shape_indexes.rst",
            category="Shape libraries",
            subcategory="Shape indexes (Fig. 11)",
            labels={"result": "Fig. 11"},
        ),
        table=report(
            "results/library/stats.json",
            caption="../report/library_stats.rst",
            category="Shape libraries",
            subcategory="Shape indexes (Fig. 11)",
            labels={"result": "fits (JSON)"},
        ),
    log:
        "logs/library_stats.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        bins=config["library"]["stats_bins"],
    script:
        "../scripts/library_stats.py"
