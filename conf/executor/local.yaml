# joblib processes on this machine; n_jobs 0 = all cores.
kind: local
n_jobs: 0
backend: loky
