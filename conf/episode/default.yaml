# Episode limits: simulated time limit, tuner call period, stuck timeout, trace kept.
timeout: 300.0
tuner_period: 2.0
no_progress_timeout: 0.0
record_trace: true
