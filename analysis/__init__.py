"""Analysis of run ledgers: loading, metrics, tables, figures and reports."""
