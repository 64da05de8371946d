# JSON Schema (draft 2020-12, written as YAML) of a gsmtools study config.
# Every numeric knob is typed and ranged and states its unit. Unknown keys are errors.
# The same file is config/schema.yaml (a link), which Snakemake and `gsm` both validate against.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: gsmtools study
type: object
additionalProperties: false
required: [study, materials, contours, recognition, shapes, library, clumps, dem, samples, analysis]

$defs:
  sweep_range:
    type: object
    description: "values from, from + step, ... up to to (included)"
    additionalProperties: false
    required: [from, to, step]
    properties:
      from: {type: number, minimum: -1.0e+12, maximum: 1.0e+12, description: "first value, in the unit of the swept key"}
      to: {type: number, minimum: -1.0e+12, maximum: 1.0e+12, description: "last value (included), in the unit of the swept key"}
      step: {type: number, exclusiveMinimum: 0, maximum: 1.0e+12, description: "spacing, in the unit of the swept key"}
  shape_model:
    type: object
    description: Random outline model of the synthetic scenes (elongation, angularity, roughness).
    additionalProperties: false
    required: [size_mm_mean, size_mm_sd, elongation_mean, elongation_sd, angularity, roughness]
    properties:
      size_mm_mean: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "mean equivalent diameter of the outlines, mm"}
      size_mm_sd: {type: number, minimum: 0, maximum: 1000, description: "standard deviation of the equivalent diameter, mm"}
      elongation_mean: {type: number, exclusiveMinimum: 0, maximum: 1, description: "mean aspect ratio b/a of the outlines, dimensionless, (0, 1]"}
      elongation_sd: {type: number, minimum: 0, maximum: 0.5, description: "standard deviation of b/a, dimensionless"}
      angularity: {type: number, minimum: 0, maximum: 1, description: "corner sharpness, dimensionless: 0 fully rounded, 1 sharp polygon corners"}
      roughness: {type: number, minimum: 0, maximum: 0.1, description: "relative amplitude of high-frequency radial noise, dimensionless"}
  scenes:
    type: object
    description: Synthetic scenes of one material.
    additionalProperties: false
    required: [count, image_size_px, mm_per_px, particles_per_scene]
    properties:
      count: {type: integer, minimum: 1, maximum: 10000, description: "scenes generated for the material, count"}
      image_size_px: {type: integer, minimum: 64, maximum: 8192, description: "side of the square scene image, pixels"}
      mm_per_px: {type: number, exclusiveMinimum: 0, maximum: 100, description: "scale of the scene, mm per pixel"}
      particles_per_scene: {type: integer, minimum: 1, maximum: 100000, description: "particles drawn into each scene, count"}
      fines_cover: {type: number, minimum: 0, maximum: 0.9, description: "fraction of the ground under a bed of fines (ballast-sand, cobble-sand scenes), dimensionless; default 0"}
      fines_mm: {type: number, exclusiveMinimum: 0, maximum: 100, description: "diameter of a grain of that bed, mm; default 1.0"}
  material:
    type: object
    additionalProperties: false
    required: [library, class, scenes, shape]
    properties:
      library: {type: string, pattern: "^L_[A-Z]$", description: "name of the shape library, as in the paper (L_B, L_C, L_F)"}
      class: {enum: [coarse, sand], description: "body class in the DEM: coarse (gravel) or sand (fines)"}
      scenes: {$ref: "#/$defs/scenes"}
      shape: {$ref: "#/$defs/shape_model"}
  recipe:
    type: object
    description: How the detector and the U-Net are trained (gsmtools.recognition.training).
    additionalProperties: false
    required: [train_scenes, val_scenes, test_scenes, epochs, batch, lr, lr_decay_steps, lr_decay_factor, ema_decay, colour_jitter, grey_fraction]
    properties:
      train_scenes: {type: integer, minimum: 1, maximum: 100000, description: "training scenes per material, count (paper: 400)"}
      val_scenes: {type: integer, minimum: 1, maximum: 100000, description: "validation scenes (best epoch kept), count (paper: 100)"}
      test_scenes: {type: integer, minimum: 1, maximum: 100000, description: "held-out test scenes read only by bench/recognition.py, count (paper: 100)"}
      epochs: {type: integer, minimum: 1, maximum: 10000, description: "detector epochs, count (paper: 80)"}
      batch: {type: integer, minimum: 1, maximum: 1024, description: "detector images per step (the U-Net takes 4x as many windows), count (paper: 8)"}
      lr: {type: number, exclusiveMinimum: 0, maximum: 1, description: "initial learning rate of Adam, dimensionless (paper: 1e-3)"}
      lr_decay_steps: {type: integer, minimum: 1, maximum: 10000000, description: "optimiser steps between learning-rate decays, count (paper: 1000)"}
      lr_decay_factor: {type: number, exclusiveMinimum: 0, maximum: 1, description: "factor of each decay, dimensionless"}
      ema_decay: {type: number, minimum: 0, exclusiveMaximum: 1, description: "decay per optimiser step of the moving average of the detector's weights that is validated and kept, dimensionless; 0: no average (paper: none)"}
      colour_jitter: {type: number, minimum: 0, maximum: 2, description: "standard deviation of the log gain of each colour channel of the detector's training images, and of the U-Net's windows for unet.photometric_materials (the offset's is half of it), dimensionless; 0: none (paper: none)"}
      grey_fraction: {type: number, minimum: 0, maximum: 1, description: "fraction of the detector's training images, and of the U-Net's windows for unet.photometric_materials, shown in grey levels, dimensionless (paper: 0)"}
  box:
    type: object
    additionalProperties: false
    required: [width_m, height_m]
    properties:
      width_m: {type: number, exclusiveMinimum: 0, maximum: 100, description: "box width W, m"}
      height_m: {type: number, exclusiveMinimum: 0, maximum: 100, description: "box height H, m"}

properties:
  study:
    type: object
    additionalProperties: false
    required: [name, seed]
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_-]{1,64}$", description: "study name: letters, digits, _ and -"}
      seed: {type: integer, minimum: 0, maximum: 4294967295, description: "root seed; every random choice is derived from it"}
      replicates: {type: integer, minimum: 1, maximum: 100, description: "runs of every sample from independent packings (seeds derived from the study seed), count; the table and figures give their mean and 95 % confidence interval (default 1)"}

  materials:
    type: object
    description: "Materials of the study; keys are ballast, cobble and sand."
    additionalProperties: false
    minProperties: 1
    properties:
      ballast: {$ref: "#/$defs/material"}
      cobble: {$ref: "#/$defs/material"}
      sand: {$ref: "#/$defs/material"}

  contours:
    type: object
    additionalProperties: false
    required: [source, resample_points, min_area_px, smooth_px]
    properties:
      source: {enum: [ground_truth, unet, classical, grains], description: "where contours come from: unet (YOLO-style detector + U-Net), classical (threshold + distance transform + watershed), grains (the whole-image grain segmenter, recognition.grains), or ground_truth masks of the fully visible particles of the synthetic scenes"}
      resample_points: {type: integer, minimum: 16, maximum: 8192, description: "points per contour after arc-length resampling, count"}
      min_area_px: {type: integer, minimum: 1, maximum: 1000000, description: "particles with fewer mask pixels are skipped, pixels"}
      smooth_px: {type: number, minimum: 0, maximum: 10, description: "standard deviation of the Gaussian smoothing of a mask before its 0.5 iso-line is traced, pixels"}

  recognition:
    type: object
    description: Detector, U-Net and classical baseline (paper 2.2, DESIGN.md section 2).
    additionalProperties: false
    required: [retrain, recipe, recipes, detector, unet, classical, grains]
    properties:
      retrain: {type: boolean, description: "true: the rules train_detector and train_unet train the weights; false: the shipped weights are used (and trained only where missing)"}
      recipe: {type: string, description: "name of the entry of `recipes` that training follows"}
      recipes:
        type: object
        minProperties: 1
        additionalProperties: {$ref: "#/$defs/recipe"}
      detector:
        type: object
        additionalProperties: false
        required: [input_px, width, score_threshold, nms_iou, flip_tta]
        properties:
          input_px: {type: integer, minimum: 64, maximum: 4096, multipleOf: 32, description: "side of the square detector input, pixels (images are resized to it)"}
          width: {type: integer, minimum: 4, maximum: 256, description: "channels of the first backbone stage, count"}
          score_threshold: {type: number, minimum: 0, maximum: 1, description: "least detection score (objectness x class) kept, dimensionless"}
          nms_iou: {type: number, exclusiveMinimum: 0, maximum: 1, description: "box IoU above which non-maximum suppression drops the weaker box, dimensionless"}
          flip_tta: {type: boolean, description: "test-time augmentation: detect on each image and its three mirror images, one NMS over all boxes (4x the detector's cost; validation mAP@0.5 of ballast 0.915 -> 0.921, cobble 0.939 -> 0.949, sand 0.976 -> 0.969)"}
      unet:
        type: object
        additionalProperties: false
        required: [input_px, base, depth, margin, epochs, photometric_materials]
        properties:
          input_px: {type: integer, minimum: 16, maximum: 1024, description: "side of the square U-Net window, pixels (a multiple of 2**depth)"}
          base: {type: integer, minimum: 2, maximum: 256, description: "channels of the first U-Net level, count"}
          depth: {type: integer, minimum: 1, maximum: 6, description: "2x2 max-pools of the contracting path, count"}
          margin: {type: number, minimum: 0, maximum: 1, description: "growth of a detected box on each side before segmentation, fraction of its longer side"}
          epochs: {type: integer, minimum: 1, maximum: 10000, description: "U-Net training epochs (batch, lr and decay from the recipe), count"}
          photometric_materials: {type: array, uniqueItems: true, items: {enum: [ballast, cobble, sand]}, description: "materials whose U-Net trains with the recipe's photometric randomisation (colour_jitter, grey_fraction); chosen on validation IoU: with it cobble 0.960 -> 0.966, sand 0.970 -> 0.978, ballast 0.951 -> 0.914"}
      classical:
        type: object
        additionalProperties: false
        required: [blur_px, open_px, min_area_px, polarity]
        properties:
          blur_px: {type: number, minimum: 0, maximum: 50, description: "Gaussian smoothing before Otsu's threshold, pixels"}
          open_px: {type: integer, minimum: 0, maximum: 50, description: "radius of the opening that removes specks of fines, pixels"}
          min_area_px: {type: integer, minimum: 1, maximum: 10000000, description: "smallest region kept, pixels"}
          polarity: {enum: [lighter, darker, auto], description: "particles are lighter or darker than the ground, or auto: the side of Otsu's threshold holding two thirds of the border pixels is the ground (else lighter)"}
      grains:
        type: object
        description: "The whole-image grain segmenter (gsmtools.recognition.segmenter, grains, grain_training): gsm recognise --method grains, contours.source grains; docs/recognition.md, \"The grain segmenter\"."
        additionalProperties: false
        required: [arch, min_grain_px, tile_px, overlap_px, interior_threshold, foreground_threshold, recipe, synthetic, sets]
        properties:
          arch:
            type: object
            additionalProperties: false
            required: [base, depth]
            properties:
              base: {type: integer, minimum: 2, maximum: 128, description: "channels of the first U-Net level, count"}
              depth: {type: integer, minimum: 1, maximum: 5, description: "2x2 max-pools of the contracting path, count"}
          min_grain_px: {type: number, minimum: 4, maximum: 256, description: "view zoom: a photo is resampled so that the smallest grain of its size range (--size-mm MIN) is this many pixels across, in training and inference, pixels"}
          tile_px: {type: integer, minimum: 64, maximum: 4096, multipleOf: 32, description: "side of the square tiles a view is predicted in, pixels"}
          overlap_px: {type: integer, minimum: 0, maximum: 1024, description: "overlap of neighbouring tiles (below tile_px / 2), blended by a linear ramp, pixels"}
          interior_threshold: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "least interior probability of a grain's core, dimensionless"}
          foreground_threshold: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "least foreground probability (1 - background) of a pixel a core grows over, dimensionless"}
          recipe:
            type: object
            description: How the segmenter is trained (gsmtools.recognition.grain_training.GrainRecipe).
            additionalProperties: false
            required: [steps, batch, crop_px, lr, weight_decay, boundary_px, boundary_weight, zoom_jitter, colour_jitter, grey_fraction, ema_decay, val_every]
            properties:
              steps: {type: integer, minimum: 1, maximum: 10000000, description: "optimiser steps, count"}
              batch: {type: integer, minimum: 1, maximum: 1024, description: "training crops per step, count"}
              crop_px: {type: integer, minimum: 32, maximum: 2048, multipleOf: 32, description: "side of a training crop, view pixels"}
              lr: {type: number, exclusiveMinimum: 0, maximum: 1, description: "peak learning rate of AdamW (linear warm-up over 5 % of the steps, cosine decay), dimensionless"}
              weight_decay: {type: number, minimum: 0, maximum: 1, description: "AdamW's decoupled weight decay, dimensionless"}
              boundary_px: {type: integer, minimum: 1, maximum: 32, description: "width of the boundary band inside each grain's outline, view pixels"}
              boundary_weight: {type: number, exclusiveMinimum: 0, maximum: 100, description: "loss weight of the boundary class (background and interior weigh 1), dimensionless"}
              zoom_jitter: {type: number, minimum: 1, maximum: 4, description: "largest random zoom factor about a photo's view, dimensionless"}
              colour_jitter: {type: number, minimum: 0, maximum: 2, description: "spread of the random colour mixing, gamma, illumination gradient and saturation, dimensionless"}
              grey_fraction: {type: number, minimum: 0, maximum: 1, description: "fraction of the crops shown in grey levels, dimensionless"}
              ema_decay: {type: number, minimum: 0, exclusiveMaximum: 1, description: "decay per step of the moving average of the weights that is kept, dimensionless"}
              val_every: {type: integer, minimum: 1, maximum: 10000000, description: "steps between validations, count"}
          synthetic:
            type: object
            description: Synthetic scenes added to the training data (seeded from the study seed, 'grains').
            additionalProperties: false
            required: [material, train_scenes, val_scenes, size_mm, weight]
            properties:
              material: {enum: [ballast, cobble, sand], description: "whose scene settings (materials.<material>.scenes, shape) draw them"}
              train_scenes: {type: integer, minimum: 0, maximum: 100000, description: "training scenes, count; 0: none"}
              val_scenes: {type: integer, minimum: 0, maximum: 100000, description: "validation scenes, count"}
              size_mm: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 100000, description: "equivalent diameter, mm"}, description: "smallest and largest grain of the scenes (sets their view zoom), mm"}
              weight: {type: number, minimum: 0, maximum: 1000, description: "sampling weight of the scenes among the training sets, dimensionless"}
          sets:
            type: array
            description: Labelled real photos (gsmtools.recognition.realdata); at least one set with split train.
            minItems: 1
            items:
              type: object
              additionalProperties: false
              required: [name, split, folder, format, size_mm, partial]
              properties:
                name: {type: string, pattern: "^[A-Za-z0-9_.-]{1,64}$", description: "short name of the set (logs, weights)"}
                split: {enum: [train, val], description: "train: trained on; val: the validation split, never trained on"}
                weight: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "sampling weight of a training set, dimensionless (default 1)"}
                folder: {type: string, description: "folder of the photos (relative to the working directory)"}
                format: {enum: [label_image, coco], description: "label_image: <photo stem><suffix> integer label images next to the photos; coco: a COCO polygon file"}
                suffix: {type: string, description: "label_image: the label image of x.jpg is x<suffix> (default _mask.tif)"}
                coco: {type: string, description: "coco: the COCO instance file (JSON)"}
                grain_categories: {type: array, minItems: 1, items: {type: string}, description: "coco: category names that are grains"}
                background_categories: {type: array, items: {type: string}, description: "coco: category names that are known background (others are unknown)"}
                mm_per_px: {type: number, exclusiveMinimum: 0, maximum: 100, description: "scale of every photo, mm per pixel (or mm_per_px_csv)"}
                mm_per_px_csv: {type: string, description: "CSV of per-photo scales: columns name (photo stem) and mm_per_px or resolution, mm per pixel"}
                size_mm: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 100000, description: "equivalent diameter, mm"}, description: "smallest and largest grain the photos show (sets their view zoom, as --size-mm), mm"}
                partial: {type: boolean, description: "only some grains are labelled: unlabelled pixels are unknown (left out of the loss), not background"}
                photos: {type: array, items: {type: string}, description: "photo stems to use (default all)"}

  shapes:
    type: object
    description: Settings of the shape indexes (paper Eqs. 3-12).
    additionalProperties: false
    required: [resample_points, ai_harmonics, ai_increments, rg_harmonics]
    properties:
      resample_points: {type: integer, minimum: 32, maximum: 8192, description: "points per contour used for the Fourier series, count"}
      ai_harmonics: {type: integer, minimum: 2, maximum: 1024, description: "harmonics N of the Fourier series for AI (Eqs. 5-9), count"}
      ai_increments: {type: integer, minimum: 8, maximum: 65536, description: "increments w of the polar angle for AI (Eq. 11), count"}
      rg_harmonics: {type: integer, minimum: 2, maximum: 1024, description: "harmonics N of the smooth contour for Rg (paper: 16), count"}

  library:
    type: object
    additionalProperties: false
    required: [stats_bins]
    properties:
      stats_bins: {type: integer, minimum: 5, maximum: 500, description: "histogram bins of the probability densities (Fig. 11), count"}

  clumps:
    type: object
    description: Multisphere clump templates (DESIGN.md section 5; gsmtools.clumps.shape_error defines the errors).
    additionalProperties: false
    required: [max_ei_error_coarse, max_hausdorff_coarse, min_area_iou_coarse, max_ei_error_sand,
               max_hausdorff_sand, min_area_iou_sand, sand_as_discs, max_discs]
    properties:
      max_ei_error_coarse: {type: number, minimum: 0.005, maximum: 0.5, description: "shape tolerance of coarse bodies: largest |EI(disc union) - EI(contour)|, dimensionless"}
      max_hausdorff_coarse: {type: number, minimum: 0.01, maximum: 0.5, description: "shape tolerance of coarse bodies: largest Hausdorff distance between the disc union's outline and the contour (the corner measure), in units of the equivalent diameter d_eq"}
      min_area_iou_coarse: {type: number, minimum: 0.5, maximum: 0.99, description: "shape tolerance of coarse bodies: least area IoU of the disc union against the polygon, dimensionless"}
      max_ei_error_sand: {type: number, minimum: 0.005, maximum: 0.5, description: "as max_ei_error_coarse, for sand grains (a grain round within all three sand tolerances is one disc), dimensionless"}
      max_hausdorff_sand: {type: number, minimum: 0.01, maximum: 0.5, description: "as max_hausdorff_coarse, for sand grains, units of d_eq"}
      min_area_iou_sand: {type: number, minimum: 0.5, maximum: 0.99, description: "as min_area_iou_coarse, for sand grains, dimensionless"}
      sand_as_discs: {type: boolean, description: "make every sand grain one disc of equal area whatever its shape (a simplification the report names); the sand tolerances are then not applied"}
      max_discs: {type: integer, minimum: 1, maximum: 1000, description: "most discs per body; a body that needs more keeps the best found and is reported, count"}

  dem:
    type: object
    description: Biaxial test (DESIGN.md section 6, paper Tables 1-2). SI units.
    additionalProperties: false
    required: [scale, boxes, coarse_size_m, fine_size_m, density_kg_m3, kn_particle_N_m, kn_wall_N_m,
               kn_ks_ratio, local_damping, local_damping_frame, local_damping_conserves_momentum, contact_damping_ratio, friction_packing, friction_shearing, wall_friction_shearing,
               confining_stress_Pa, stress_tolerance, unbalanced_force_ratio, axial_strain_rate_per_s,
               max_inertial_number, final_axial_strain, timestep_factor, output_strain_interval,
               checkpoint_strain_interval, mpi_tasks, packed_solid_fraction, loose_factor, max_stage_steps,
               packing_fines_mass_scaling, shearing_fines_mass_scaling]
    properties:
      scale: {enum: [demo, paper], description: "which box of `boxes` the samples use"}
      boxes:
        type: object
        additionalProperties: false
        required: [demo, paper]
        properties:
          demo: {$ref: "#/$defs/box"}
          paper: {$ref: "#/$defs/box"}
      coarse_size_m: {type: number, exclusiveMinimum: 0, maximum: 1, description: "equivalent diameter of coarse bodies, m (paper: 7.5e-3)"}
      fine_size_m: {type: number, exclusiveMinimum: 0, maximum: 1, description: "equivalent diameter of sand bodies, m (paper: 1.5e-3)"}
      density_kg_m3: {type: number, exclusiveMinimum: 0, maximum: 100000, description: "solid density, kg/m^3 (paper: 2600)"}
      kn_particle_N_m: {type: number, exclusiveMinimum: 0, maximum: 1.0e+14, description: "particle normal stiffness, N/m (paper: 1e8)"}
      kn_wall_N_m: {type: number, exclusiveMinimum: 0, maximum: 1.0e+14, description: "wall normal stiffness, N/m (paper: 1e9)"}
      kn_ks_ratio: {type: number, exclusiveMinimum: 0, maximum: 100, description: "normal-to-shear stiffness ratio, dimensionless (paper: 1.25)"}
      local_damping: {type: number, minimum: 0, exclusiveMaximum: 1, description: "PFC local (Cundall) damping coefficient of every body, rigid clump or lone disc: F_d = -alpha |F| sign(v) on its net force and moment, dimensionless, [0, 1) (paper: 0.7)"}
      local_damping_frame: {enum: [lab, affine], description: "frame of the velocities local damping opposes: lab (PFC's: the damping then also drags on the sample's bulk deformation, measurable at the demo's rates) or affine (relative to the homogeneous deformation of the four walls; the two agree in the quasi-static limit)"}
      local_damping_conserves_momentum: {type: boolean, description: "true: the local damping forces' sum over all bodies, a net force that a non-affine deformation (a shear band) leaves on the sample and the top and bottom walls would carry as a difference, is taken back from every body in proportion to its mass (a uniform acceleration); false: PFC's law as is. The two agree in the quasi-static limit (docs/dem.md, Damping)"}
      contact_damping_ratio: {type: number, minimum: 0, exclusiveMaximum: 1, description: "viscous dashpots on every contact (particle and wall, normal and tangential) as a fraction of critical damping, the same ratio whatever the masses, dimensionless, [0, 1); 0 = none (the paper's PFC set-up)"}
      friction_packing: {type: number, minimum: 0, maximum: 10, description: "particle and wall friction during packing, dimensionless (paper: 0)"}
      friction_shearing: {type: number, minimum: 0, maximum: 10, description: "particle friction during shearing, dimensionless (paper: 0.5)"}
      wall_friction_shearing: {type: number, minimum: 0, maximum: 10, description: "wall friction during shearing, dimensionless"}
      confining_stress_Pa: {type: number, exclusiveMinimum: 0, maximum: 1.0e+9, description: "isotropic packing and lateral confining stress, Pa (paper: 2e5)"}
      stress_tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "relative tolerance of the wall stress against target, dimensionless"}
      unbalanced_force_ratio: {type: number, exclusiveMinimum: 0, maximum: 1, description: "equilibrium criterion: mean unbalanced force over mean contact force, dimensionless"}
      axial_strain_rate_per_s: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "axial strain rate of shearing, 1/s"}
      max_inertial_number: {type: number, exclusiveMinimum: 0, maximum: 1, description: "largest inertial number I = rate * d * sqrt(rho / p) accepted, dimensionless (quasi-static: 1e-3)"}
      final_axial_strain: {type: number, exclusiveMinimum: 0, maximum: 0.6, description: "axial strain at the end of shearing, dimensionless (paper: 0.30)"}
      timestep_factor: {type: number, exclusiveMinimum: 0, maximum: 1, description: "timestep as a fraction of the critical timestep 2 sqrt(m/k) of the lightest body on the stiffest contact; above 1 the integration is unstable, dimensionless"}
      output_strain_interval: {type: number, exclusiveMinimum: 0, maximum: 0.6, description: "axial strain between output frames, dimensionless"}
      checkpoint_strain_interval: {type: number, exclusiveMinimum: 0, maximum: 0.6, description: "axial strain between restart files, dimensionless"}
      mpi_tasks: {type: integer, minimum: 1, maximum: 100000, description: "MPI ranks of each LAMMPS run, count"}
      packed_solid_fraction: {type: number, exclusiveMinimum: 0.3, maximum: 0.95, description: "estimate of the solid area fraction after packing; sets the number of bodies for the box, dimensionless"}
      loose_factor: {type: number, minimum: 1.2, maximum: 10, description: "area of the generation box over W x H: bodies are placed loose, then the walls pack them, dimensionless"}
      packing_fines_mass_scaling: {type: boolean, description: "packing: sand bodies take the mass of the lightest coarse body, so that the timestep follows the gravel (the packed equilibrium does not depend on masses)"}
      shearing_fines_mass_scaling: {type: boolean, description: "shearing: the same density scaling of the sand bodies (a simplification: the timestep grows about 5x for sand of 1.5 mm among gravel of 7.5 mm; the sand's inertial number stays at or below the gravel's; bench/quasi_static.py measures what it changes)"}
      max_stage_steps: {type: integer, minimum: 1000, maximum: 1000000000, description: "most timesteps a packing or shearing stage may take before it is stopped as not converging, count"}

  samples:
    type: object
    description: "Samples of the study (paper Table 1); keys are sample names such as SC10B (not ending in _r and a number: replicates are named so)."
    minProperties: 1
    propertyNames: {pattern: "^(?![A-Za-z0-9_-]*_r[0-9]+$)[A-Za-z0-9_-]{1,64}$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [coarse, sand_content_percent]
      properties:
        coarse: {type: string, description: "material of the coarse bodies: a key of materials whose class is coarse"}
        sand_content_percent: {type: number, minimum: 0, maximum: 100, description: "sand content SC by solid area, percent"}
        dem:
          type: object
          description: "this sample's own values of dem knobs (e.g. friction_shearing: 0.3), over the dem section; not the knobs that make a sample (scale, boxes, sizes, density, packed_solid_fraction, loose_factor)"
          minProperties: 1

  sweeps:
    type: object
    description: "Sweeps: each expands into samples, one per combination of its values, named as the paper names its samples (SC25B; SC20C-friction_shearing-0p3 with a dem value). A grown sweep runs only its new samples (and what summarises the study). A point without dem values that samples already holds (same coarse material and sand content, e.g. the demo's SC30B) is that sample, with its own dem values."
    propertyNames: {pattern: "^[A-Za-z0-9_-]{1,32}$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [coarse, sand_content_percent]
      properties:
        coarse: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "coarse materials (keys of materials of class coarse)"}
        sand_content_percent:
          description: "sand contents, percent: a list, or a range {from, to, step} (both ends included)"
          oneOf:
            - {type: array, minItems: 1, uniqueItems: true, items: {type: number, minimum: 0, maximum: 100, description: "sand content, percent"}}
            - $ref: "#/$defs/sweep_range"
        dem:
          type: object
          description: "dem knobs swept too: knob -> a list of values, or a range {from, to, step}"
          additionalProperties:
            oneOf:
              - {type: array, minItems: 1, uniqueItems: true}
              - $ref: "#/$defs/sweep_range"

  analysis:
    type: object
    description: Macro- and micro-mechanical analysis (DESIGN.md section 7).
    additionalProperties: false
    required: [residual_window, sliding_threshold, dilatancy_window]
    properties:
      residual_window: {type: number, exclusiveMinimum: 0, maximum: 1, description: "last fraction of the axial-strain range averaged for the residual friction angle, dimensionless"}
      sliding_threshold: {type: number, exclusiveMinimum: 0, maximum: 1, description: "a contact slides when |f_t| / (mu f_n) exceeds this, dimensionless (paper Eq. 22: 0.9999)"}
      dilatancy_window: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "width in axial strain of the least-squares line that gives d eps_v / d eps_1 for the dilatancy angle (Eq. 19), dimensionless"}
