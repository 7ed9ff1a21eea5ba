# A local sweep on n_jobs processes (hydra-joblib-launcher, a dependency of a plain install).
# Each job limits torch to its share of the cores (cores // n_jobs threads, see run.py):
# threads oversubscribing the cores make every job many times slower.
defaults:
  - joblib

n_jobs: 2
backend: loky
