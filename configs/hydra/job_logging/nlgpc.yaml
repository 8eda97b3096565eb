# The console shows the messages alone; run.log (opened only when there is something to log,
# so a refused run leaves none) holds the same lines with their time.
version: 1
formatters:
  console:
    format: "%(message)s"
  file:
    format: "[%(asctime)s][%(levelname)s] %(message)s"
handlers:
  console:
    # a StreamHandler for which a closed pipe (`| head`) is one line at the end, no traceback
    class: ${nlgpc_app:}.app.console.ConsoleHandler
    formatter: console
    stream: ext://sys.stdout
  file:
    class: logging.FileHandler
    formatter: file
    filename: ${hydra.runtime.output_dir}/run.log
    delay: true
root:
  level: INFO
  handlers: [console, file]
disable_existing_loggers: false
