# The trainer's defaults are the schema's (config/schema.py::TrainerConfig, typed through the
# root schema). No schema here on purpose: an env's protocol (the tabular MDPs, composed
# before this file) may set trainer values, and re-merging the schema would reset them.
