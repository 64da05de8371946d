# Macro- and micro-mechanical analysis (DESIGN.md section 7), figures and the study report.
# One analysis job per sample; the table, the study figures and the report depend on all.
# Outputs flagged report() are what `snakemake --report report.zip` gathers (captions: workflow/report/).


rule analysis:
    input:
        shear="results/runs/{sample}/shear.h5",
        pack="results/runs/{sample}/pack.h5",
    output:
        "results/analysis/{sample}.h5",
    log:
        "logs/analysis/{sample}.log",
    benchmark:
        "benchmarks/analysis/{sample}.tsv"
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        sample=get_sample,
        settings=get_analysis_settings,
    script:
        "../scripts/analysis.py"


rule analysis_table:
    input:
        get_analysis_files,
    output:
        csv=report(
            "results/analysis/table.csv",
            caption="../report/study_table.rst",
            category="Analysis",
            subcategory="Study table",
            labels={"format": "CSV"},
        ),
        md=report(
            "results/analysis/table.md",
            caption="../report/study_table.rst",
            category="Analysis",
            subcategory="Study table",
            labels={"format": "Markdown"},
        ),
    log:
        "logs/analysis_table.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        runtime=5,
    script:
        "../scripts/analysis_table.py"


rule study_figures:
    input:
        get_analysis_files,
    output:
        **get_study_figure_outputs(),
    log:
        "logs/study_figures.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/study_figures.py"


rule sample_figures:
    input:
        "results/runs/{sample}/shear.h5",
    output:
        rose=report(
            "results/figures/rose_{sample}.png",
            caption="../report/rose.rst",
            category="Analysis",
            subcategory="Rose diagrams",
            labels={"sample": "{sample}"},
        ),
        chains=report(
            "results/figures/force_chains_{sample}.png",
            caption="../report/force_chains.rst",
            category="Analysis",
            subcategory="Force chains",
            labels={"sample": "{sample}"},
        ),
    log:
        "logs/sample_figures/{sample}.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        runtime=5,
    script:
        "../scripts/sample_figures.py"


rule report:
    input:
        analysis=get_analysis_files,
        clumps=get_clump_files,
        figures=get_report_figures,
        table="results/analysis/table.csv",
        table_md="results/analysis/table.md",
        measured=get_measured_files,
    output:
        report(
            "results/report/index.html",
            caption="../report/report_page.rst",
            category="Study",
            subcategory="Study page",
            labels={"page": "gsmtools study page"},
        ),
    log:
        "logs/report.log",
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        runtime=5,
    params:
        config=config,
    script:
        "../scripts/report.py"
