"""Learning: batch collection and best values, supervised training, DQN."""
