# The demo study of gsmtools: `snakemake --cores 2` runs it on a laptop, no downloads.
# It shears at 0.2 /s (I = 1.7e-4): at 0.35 /s (I = 3.0e-4, its rate until 01e0b68) about one run in 16
# had a frame whose contact stress was more than 5 % off the walls' (README, "Quick start"); at 0.2 /s
# the trade's 12 runs below stayed within 3.5 %.
# Its error, measured against the converged reference (bench/results/trade.md, loading_rate "the config's";
# reference: config/reference.yaml), demo minus reference (+- the demo's 95 % CI, 3 packings a sample);
# every one lies within the 95 % band of the difference:
#   SC0B:  phi_p +0.2 +- 1.5 deg, phi_c +1.3 +- 1.2 deg, eps_v end +1.0 +- 2.6 %, Z_cs +0.03 +- 0.20
#   SC20B: phi_p -0.1 +- 1.0 deg, phi_c +0.7 +- 1.4 deg, eps_v end -0.5 +- 0.4 %, Z_cs -0.01 +- 0.10
#   SC0C:  phi_p +0.6 +- 7.2 deg, phi_c -0.4 +- 3.1 deg, eps_v end +1.1 +- 1.8 %, Z_cs +0.08 +- 0.09
#   SC20C: phi_p -1.3 +- 0.9 deg, phi_c +0.5 +- 0.7 deg, eps_v end -0.3 +- 0.2 %, Z_cs -0.01 +- 0.07
# at about 475, 2050, 360 and 1910 core-seconds a run, 1.8-2.4 times less than the reference's. At 0.35 /s
# (the trade's base) it cost 245, 1270, 170 and 1320 and SC0B's phi_c (+1.5 +- 0.1, band +-1.0) and
# SC20B's eps_v end (-0.6 +- 0.2 %, band +-0.6) lay outside.
# `make demo` from a fresh clone on two cores: 89 min 9 s (c9be0d6; shearing 8,102 CPU-seconds, packing 1,673),
# every sample quasi-static (largest frame 1.4-3.8 %); this machine's speed varies ~1.5x between sessions.
# Its sand grains are clumps, as the library shapes them: as one disc each (clumps.sand_as_discs: true)
# SC20B and SC20C ran 2.5 and 2.6 times faster but peaked 3.7 and 4.4 deg short, outside the band
# (bench/results/trade.md, sand_shape). For results within the reference's bands use
# config/accurate.yaml (overnight); for the paper's box, config/paper.yaml (a cluster).
# Every key is described, with its unit and allowed range, in config/schema.yaml.
# Runtime settings (cores, partitions, accounts) live in profiles/, not here.

study:
  name: demo
  seed: 20261214                 # root seed: scenes, shapes and samples are all derived from it
  replicates: 1                  # runs of every sample from independent packings; the table gives mean and 95 % CI

materials:                       # one shape library per material (paper 2.3: L_B, L_C, L_F)
  ballast:                       # angular crushed rock, elongated
    library: L_B
    class: coarse
    scenes: {count: 6, image_size_px: 512, mm_per_px: 0.5, particles_per_scene: 30, fines_cover: 0.35}
    shape: {size_mm_mean: 40.0, size_mm_sd: 8.0, elongation_mean: 0.70, elongation_sd: 0.10, angularity: 0.92, roughness: 0.015}
  cobble:                        # rounded river gravel (paper: mean EI 0.8807)
    library: L_C
    class: coarse
    scenes: {count: 6, image_size_px: 512, mm_per_px: 0.4, particles_per_scene: 30, fines_cover: 0.35}
    shape: {size_mm_mean: 30.0, size_mm_sd: 7.0, elongation_mean: 0.88, elongation_sd: 0.07, angularity: 0.35, roughness: 0.006}
  sand:                          # fines (paper: mean EI 0.9183)
    library: L_F
    class: sand
    scenes: {count: 6, image_size_px: 512, mm_per_px: 0.02, particles_per_scene: 40}
    shape: {size_mm_mean: 1.0, size_mm_sd: 0.25, elongation_mean: 0.92, elongation_sd: 0.05, angularity: 0.25, roughness: 0.008}

contours:
  source: unet                   # detector + U-Net (shipped weights); classical: OpenCV baseline; grains: the grain segmenter; ground_truth: the scenes' masks
  resample_points: 256
  min_area_px: 20
  smooth_px: 0.7                 # Gaussian smoothing of the mask before the 0.5 iso-line, pixels

recognition:                     # paper 2.2; DESIGN.md section 2; docs/recognition.md
  retrain: false                 # false: use the weights shipped in gsmtools/recognition/weights/ (inference only)
  recipe: demo                   # which of `recipes` the rules train_detector and train_unet follow
  recipes:
    paper: {train_scenes: 400, val_scenes: 100, test_scenes: 100, epochs: 80, batch: 8, lr: 1.0e-3, lr_decay_steps: 1000, lr_decay_factor: 0.1, ema_decay: 0.0, colour_jitter: 0.0, grey_fraction: 0.0}
    demo: {train_scenes: 48, val_scenes: 12, test_scenes: 40, epochs: 60, batch: 8, lr: 2.0e-3, lr_decay_steps: 150, lr_decay_factor: 0.5, ema_decay: 0.99, colour_jitter: 0.25, grey_fraction: 0.3}
  detector: {input_px: 256, width: 12, score_threshold: 0.3, nms_iou: 0.45, flip_tta: true}
  unet: {input_px: 64, base: 8, depth: 3, margin: 0.15, epochs: 30, photometric_materials: [cobble, sand]}   # epochs at the recipe's batch, lr and decay
  classical: {blur_px: 1.5, open_px: 3, min_area_px: 60, polarity: lighter}
  grains:                        # whole-image grain segmenter: gsm recognise --method grains; docs/recognition.md, "The grain segmenter"
    arch: {base: 8, depth: 4}    # 0.49 M parameters, 1 MB shipped
    min_grain_px: 16             # a photo is seen with its smallest grain (--size-mm MIN) 16 px across (FH: zoom 0.99)
    tile_px: 384                 # views are predicted in tiles of 384 px ...
    overlap_px: 64               # ... overlapping by 64 px, blended by a linear ramp
    interior_threshold: 0.5      # least interior probability of a grain's core (bench/results/real_photos.md sweeps it)
    foreground_threshold: 0.5    # least foreground probability of the pixels a core grows over
    recipe: {steps: 2000, batch: 8, crop_px: 128, lr: 4.0e-3, weight_decay: 1.0e-4, boundary_px: 2, boundary_weight: 3.0, zoom_jitter: 1.3, colour_jitter: 0.2, grey_fraction: 0.2, ema_decay: 0.995, val_every: 500}   # docs/recognition.md, "The grain segmenter": how it was chosen
    synthetic: {material: cobble, train_scenes: 16, val_scenes: 4, size_mm: [18.0, 60.0], weight: 0.1}   # touching grains with exact outlines
    sets:                        # the real photos are not in the repository: ../shared/data/real/README.md
      # FH photo 3_P1060343_3 is held out: the shipped weights' test photo (bench/real_photos.py, fold 3)
      - {name: imagegrains_FH, split: train, weight: 0.8, photos: [1_P1060330_1, 2_P1060338_0], folder: ../shared/data/real/imagegrains_FH, format: label_image, suffix: _mask.tif, mm_per_px_csv: ../shared/data/real/imagegrains_FH/FH_resolutions.csv, size_mm: [6.3, 63.0], partial: false}
      - {name: rocks_coco_train, split: train, weight: 0.1, folder: ../shared/data/real/rocks_coco/images, format: coco, coco: ../shared/data/real/rocks_coco/train.json, grain_categories: [roca], mm_per_px: 1.0, size_mm: [15.0, 80.0], partial: true}   # no scale: nominal 1 mm/px, grains 15-80 px by eye
      - {name: rocks_coco_val, split: val, folder: ../shared/data/real/rocks_coco/images, format: coco, coco: ../shared/data/real/rocks_coco/val.json, grain_categories: [roca], mm_per_px: 1.0, size_mm: [15.0, 80.0], partial: true}

shapes:                          # shape indexes, paper Eqs. 3-12
  resample_points: 256
  ai_harmonics: 10               # N for AI; why 10: gsmtools.shapes.indexes.ShapeIndexSettings
  ai_increments: 640             # w for AI: 64 samples per period of the 10th harmonic
  rg_harmonics: 16               # the paper's N for the smooth contour

library:
  stats_bins: 20

clumps:                          # multisphere bodies (DESIGN.md 5); bench/results/clump_fidelity.md measures the trade
  max_ei_error_coarse: 0.03      # |EI(disc union) - EI(contour)|, dimensionless
  max_hausdorff_coarse: 0.05     # corner measure: Hausdorff distance of the outlines, in d_eq (0.375 mm at 7.5 mm)
  min_area_iou_coarse: 0.90      # area IoU of the disc union and the polygon
  max_ei_error_sand: 0.05        # sand: looser, it is most of the discs of a sample
  max_hausdorff_sand: 0.08
  min_area_iou_sand: 0.85
  sand_as_discs: false           # true: every sand grain one disc (2.6-2.8x faster; phi_p 4 deg short, bench/results/trade.md)
  max_discs: 24                  # a body that needs more keeps the best 24 found, with a warning

dem:                             # paper Tables 1-2, SI units
  scale: demo
  boxes:
    demo: {width_m: 0.17, height_m: 0.34}    # >= 1,000 bodies in every sample: 1,047 coarse at SC = 0, ~8,600 bodies at SC = 30 %
    paper: {width_m: 0.60, height_m: 1.20}
  coarse_size_m: 7.5e-3
  fine_size_m: 1.5e-3
  density_kg_m3: 2600.0
  kn_particle_N_m: 1.0e+8
  kn_wall_N_m: 1.0e+9
  kn_ks_ratio: 1.25
  local_damping: 0.7             # PFC local damping of every body's net force and moment (the paper's 0.7)
  local_damping_frame: affine    # damp velocities relative to the walls' homogeneous deformation (docs/dem.md, Damping: why)
  local_damping_conserves_momentum: true   # its net force on the sample taken back: the axial walls agree (docs/dem.md, Damping: why)
  contact_damping_ratio: 0.0     # viscous dashpots, same ratio on every contact; 0: none, as in the paper
  friction_packing: 0.0
  friction_shearing: 0.5
  wall_friction_shearing: 0.0
  confining_stress_Pa: 2.0e+5
  stress_tolerance: 0.01
  unbalanced_force_ratio: 1.0e-3
  axial_strain_rate_per_s: 0.2   # demo: I = 1.7e-4; at 0.35 /s (I = 3.0e-4) about one run in 16 had a frame past 5 % (docs/dem.md, "Loading rate")
  max_inertial_number: 1.0e-3    # the quasi-static limit
  final_axial_strain: 0.30
  timestep_factor: 0.2
  output_strain_interval: 0.01
  checkpoint_strain_interval: 0.05
  mpi_tasks: 1                   # laptop: two samples at once on two cores beat one sample on two ranks (bench/results/dem_throughput.md)
  packed_solid_fraction: 0.80
  loose_factor: 1.8
  max_stage_steps: 3000000
  packing_fines_mass_scaling: true   # packing: fines as heavy as the lightest gravel body, 5x larger timestep
  shearing_fines_mass_scaling: true  # shearing too (a simplification; bench/results/quasi_static.md measures it)

samples:                         # paper Table 1
  SC0B:  {coarse: ballast, sand_content_percent: 0}
  SC10B: {coarse: ballast, sand_content_percent: 10}
  SC20B: {coarse: ballast, sand_content_percent: 20}
  SC30B: {coarse: ballast, sand_content_percent: 30}
  SC0C:  {coarse: cobble, sand_content_percent: 0}
  SC10C: {coarse: cobble, sand_content_percent: 10}
  SC20C: {coarse: cobble, sand_content_percent: 20}
  SC30C: {coarse: cobble, sand_content_percent: 30}

analysis:
  residual_window: 0.2           # last 20 % of the axial-strain range (here 24-30 %)
  sliding_threshold: 0.9999      # paper Eq. 22
  dilatancy_window: 0.01         # fit d eps_v / d eps_1 over 1 % of axial strain (the servo jitters over shorter spans)
