# Run files for OVITO and ParaView (gsmtools/dem/export.py): extended XYZ trajectories of the
# bodies and discs, VTU contacts with their forces. Not in `rule all` (ASCII text, many times the
# run file's size): `snakemake --cores 2 export`.


rule export_run:
    input:
        "results/runs/{sample}/shear.h5",
    output:
        directory("results/export/{sample}"),
    log:
        "logs/export/{sample}.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/export_run.py"


rule export:
    input:
        expand("results/export/{sample}", sample=RUNS),
