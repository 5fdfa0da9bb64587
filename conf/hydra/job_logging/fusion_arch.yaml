# Job logging of fusion-arch: every job writes its own log file, job.log in its folder, under every
# launcher (basic, joblib, submitit, Ray); the console gets the same lines on stderr as
# "fusion-arch: …", only warnings and errors when the environment variable CI is set.
version: 1
formatters:
  console:
    format: 'fusion-arch: %(message)s'
  file:
    format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
handlers:
  console:
    class: logging.StreamHandler
    formatter: console
    stream: ext://sys.stderr
    level: ${console_log_level:}
  file:
    class: logging.FileHandler
    formatter: file
    filename: ${hydra.runtime.output_dir}/job.log
root:
  level: INFO
  handlers: [console, file]
disable_existing_loggers: false
