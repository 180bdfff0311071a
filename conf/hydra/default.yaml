# outputs/<task>/runs/<stamp>/ and outputs/<task>/multiruns/<stamp>/<n>/ ; hydra.run.dir=DIR puts all of a run in DIR
run:
  dir: ${paths.log_dir}/${task_name}/runs/${now:%Y-%m-%d}_${now:%H-%M-%S}
sweep:
  dir: ${paths.log_dir}/${task_name}/multiruns/${now:%Y-%m-%d}_${now:%H-%M-%S}
  subdir: ${hydra.job.num}
job:
  chdir: false
job_logging:
  loggers:
    # Lightning prints its own console lines; don't print them twice through Hydra's root handler
    lightning.pytorch:
      propagate: false
  handlers:
    file:
      filename: ${hydra.runtime.output_dir}/${task_name}.log
