# Recognition (paper 2.2, DESIGN.md section 2): training the detector and the U-Net of each
# material on seeded synthetic scenes, and the grain segmenter on labelled real photos and
# synthetic scenes (recognition.grains), and detecting particles in the study's scenes.
# The demo uses the shipped weights (gsmtools/recognition/weights/) unless
# recognition.retrain is true or they are missing; then these rules train them.


rule train_detector:
    output:
        weights="results/weights/detector_{material}.pt",
        loss=report(
            "results/figures/detector_{material}_loss.png",
            caption="../report/detector_training.rst",
            category="Recognition",
            subcategory="Detector training",
            labels={"material": "{material}", "curves": "loss"},
        ),
        metrics=report(
            "results/figures/detector_{material}_map.png",
            caption="../report/detector_training.rst",
            category="Recognition",
            subcategory="Detector training",
            labels={"material": "{material}", "curves": "precision, recall, mAP@0.5"},
        ),
    log:
        "logs/train_detector/{material}.log",
    benchmark:
        "benchmarks/train_detector/{material}.tsv"
    priority: UPSTREAM_PRIORITY
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=180,
    params:
        material=get_material,
        recognition=get_detector_training,
        seed=get_recognition_seed,
    script:
        "../scripts/train_detector.py"


rule train_unet:
    output:
        weights="results/weights/unet_{material}.pt",
        curves=report(
            "results/figures/unet_{material}_loss.png",
            caption="../report/unet_training.rst",
            category="Recognition",
            subcategory="U-Net training",
            labels={"material": "{material}"},
        ),
    log:
        "logs/train_unet/{material}.log",
    benchmark:
        "benchmarks/train_unet/{material}.tsv"
    priority: UPSTREAM_PRIORITY
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=180,
    params:
        material=get_material,
        recognition=get_unet_training,
        seed=get_recognition_seed,
    script:
        "../scripts/train_unet.py"


rule train_grains:
    output:
        weights="results/weights/grains.pt",
        curves=report(
            "results/figures/grains_training.png",
            caption="../report/grains_training.rst",
            category="Recognition",
            subcategory="Grain segmenter training",
            labels={"figure": "training curves"},
        ),
    log:
        "logs/train_grains.log",
    benchmark:
        "benchmarks/train_grains.tsv"
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=6000,
        runtime=240,
    params:
        grains=config["recognition"]["grains"],
        materials=get_grain_scene_materials,
        seed=get_grains_seed,
    script:
        "../scripts/train_grains.py"


rule detections:
    input:
        scenes="results/scenes/{material}.h5",
        detector=get_detector_weights,
    output:
        "results/detections/{material}.h5",
    log:
        "logs/detections/{material}.log",
    benchmark:
        "benchmarks/detections/{material}.tsv"
    priority: UPSTREAM_PRIORITY
    conda:
        "../envs/gsmtools.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        detector=config["recognition"]["detector"],
    script:
        "../scripts/detections.py"


rule weights:
    input:
        expand(
            "results/weights/{kind}_{material}.pt",
            kind=["detector", "unet"],
            material=MATERIALS,
        ),
        "results/weights/grains.pt",
