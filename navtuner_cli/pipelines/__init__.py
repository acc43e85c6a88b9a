"""Whole jobs, start to finish: collection, static search, DQN and supervised
training, greedy evaluation, report publishing and the staged study (reproduce).

A command parses its arguments, calls one function here and prints its result;
everything below (learn, analysis, experiment, tuners, ...) never imports this layer.
"""
