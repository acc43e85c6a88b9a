"""What a tuner's learned or measured knowledge is made of, below both the tuners
that apply it (`tuners/`) and the code that learns or measures it (`learn/`,
`analysis/`), so that imports point one way:

- `networks`: model inputs, the supervised and branching-Q networks, and their
  inference (greedy policy, supervised predictions);
- `checkpoint`: model and training files (tensors + plain metadata);
- `bestvalues`: the best_values.json format; `static_best`: static_best.json's;
  `library`: library.json's (the chooser tuners' members); `jsonfile`: reading and
  writing those files;
- `shipped`: the trained files shipped with the package (navtuner_cli/shipped/).
"""
