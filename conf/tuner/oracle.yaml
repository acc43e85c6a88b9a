# BV oracle: applies the best-value curves at the true local density rho.
# best_values: path of best_values.json; empty = the newest under paths.runs_dir.
name: oracle
kind: oracle
best_values: ""
