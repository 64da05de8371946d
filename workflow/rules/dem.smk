# Biaxial tests in LAMMPS (DESIGN.md section 6): sample -> packing -> shearing per sample.
# MPI rules start the driver through gsmtools.dem.launch with the launcher `resources.mpi`
# (checked there, never given to a shell) on `resources.tasks` ranks; profiles/slurm swaps the
# environment's mpirun for `srun --mpi=pmi2`.


rule sample:
    input:
        unpack(get_sample_clumps),
    output:
        sample="results/runs/{sample}/sample.h5",
        figure=report(
            "results/runs/{sample}/sample.png",
            caption="../report/sample.rst",
            category="DEM runs",
            subcategory="Samples as generated",
            labels={"sample": "{sample}"},
        ),
    log:
        "logs/sample/{sample}.log",
    priority: get_dem_priority
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        sample=get_sample_spec,
        knobs=get_sample_knobs,
        seed=get_sample_seed,
    script:
        "../scripts/sample.py"


rule pack_params:
    input:
        "results/runs/{sample}/sample.h5",
    output:
        "results/runs/{sample}/pack.json",
    log:
        "logs/pack_params/{sample}.log",
    priority: get_dem_priority
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        runtime=5,
    params:
        knobs=get_pack_knobs,
    script:
        "../scripts/stage_params.py"


rule shear_params:
    input:
        "results/runs/{sample}/sample.h5",
    output:
        "results/runs/{sample}/shear.json",
    log:
        "logs/shear_params/{sample}.log",
    priority: get_dem_priority
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        runtime=5,
    params:
        knobs=get_shear_knobs,
    script:
        "../scripts/stage_params.py"


rule pack:
    input:
        start="results/runs/{sample}/sample.h5",
        params="results/runs/{sample}/pack.json",
    output:
        "results/runs/{sample}/pack.h5",
    log:
        "logs/pack/{sample}.log",
    benchmark:
        "benchmarks/pack/{sample}.tsv"
    priority: get_dem_priority
    conda:
        "../envs/gsmtools.yaml"
    threads: config["dem"]["mpi_tasks"]
    resources:
        tasks=config["dem"]["mpi_tasks"],
        mpi=MPIRUN,
        mem_mb=4000,
        runtime=120,
    params:
        python=PYTHON,
        checkpoints="results/runs/{sample}/checkpoints",
    shell:
        "{params.python} -m gsmtools.dem.launch --mpi {resources.mpi:q} --tasks {resources.tasks} pack "
        "{input.start} {output} --params {input.params} --checkpoint {params.checkpoints} 2> {log}"


rule shear:
    input:
        start="results/runs/{sample}/pack.h5",
        params="results/runs/{sample}/shear.json",
    output:
        "results/runs/{sample}/shear.h5",
    log:
        "logs/shear/{sample}.log",
    benchmark:
        "benchmarks/shear/{sample}.tsv"
    priority: get_dem_priority
    conda:
        "../envs/gsmtools.yaml"
    threads: config["dem"]["mpi_tasks"]
    resources:
        tasks=config["dem"]["mpi_tasks"],
        mpi=MPIRUN,
        mem_mb=4000,
        runtime=240,
    params:
        python=PYTHON,
        checkpoints="results/runs/{sample}/checkpoints",
    shell:
        "{params.python} -m gsmtools.dem.launch --mpi {resources.mpi:q} --tasks {resources.tasks} shear "
        "{input.start} {output} --params {input.params} --checkpoint {params.checkpoints} 2> {log}"


rule run_figure:
    input:
        "results/runs/{sample}/shear.h5",
    output:
        report(
            "results/figures/run_{sample}.png",
            caption="../report/run.rst",
            category="DEM runs",
            subcategory="Wall stresses and volumetric strain",
            labels={"sample": "{sample}"},
        ),
    log:
        "logs/run_figure/{sample}.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        runtime=5,
    params:
        knobs=get_shear_knobs,  # what the caption states: the sample's own shearing values
    script:
        "../scripts/run_figure.py"
