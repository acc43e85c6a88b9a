"""Episode running, grid expansion, executors and the run ledger."""
