"""Stand-in episode functions for the Ctrl-C tests (importable by workers)."""

from __future__ import annotations

from sweep_episodes import wait_at_gate
from test_collect import crafted_episode


def gated_crafted(spec):
    """`test_collect.crafted_episode`, held at the environment's gate when there is one
    (`sweep_episodes.wait_at_gate`): a collection interrupted while episodes are in flight."""
    wait_at_gate()
    return crafted_episode(spec)
