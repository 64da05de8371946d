# Contours U_m in mm (DESIGN.md section 2): from the U-Net on the detected boxes, from the
# classical baseline, or from the ground-truth masks (contours.source).


rule contours:
    input:
        unpack(get_contour_inputs),
    output:
        "results/contours/{material}.h5",
    log:
        "logs/contours/{material}.log",
    benchmark:
        "benchmarks/contours/{material}.tsv"
    priority: UPSTREAM_PRIORITY
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        contours=config["contours"],
        recognition=get_contour_recognition,
        body_class=get_body_class,
    script:
        "../scripts/contours.py"
