# Synthetic scenes with exact ground truth (DESIGN.md section 2).


rule scenes:
    output:
        scenes="results/scenes/{material}.h5",
        preview=report(
            "results/scenes/{material}_preview.png",
            caption="../report/scene_preview.rst",
            category="Recognition",
            subcategory="Synthetic scenes",
            labels={"material": "{material}"},
        ),
    log:
        "logs/scenes/{material}.log",
    benchmark:
        "benchmarks/scenes/{material}.tsv"
    priority: UPSTREAM_PRIORITY
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        material=get_material,
        seed=get_scene_seed,
    script:
        "../scripts/scenes.py"
