# Overlay of config/config.yaml that retrains the recognition networks instead of using the
# shipped weights:  snakemake --cores 2 --configfile config/config.yaml config/retrain.yaml -- weights
# (`make weights` runs that and copies the results into gsmtools/recognition/weights/).
recognition:
  retrain: true
