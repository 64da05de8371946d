# Contours U_m of the fully visible particles, in mm (DESIGN.md section 2).


rule contours:
    input:
        "results/scenes/{material}.h5",
    output:
        "results/contours/{material}.h5",
    log:
        "logs/contours/{material}.log",
    params:
        contours=config["contours"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/contours.py"
