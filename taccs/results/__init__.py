"""Results: the paper's tables and figures from planner runs (formatting and plotting only).

Modules: :mod:`~taccs.results.records` (one run's numbers), :mod:`~taccs.results.stats` (the paper's
statistics), :mod:`~taccs.results.paper_tables` (the paper's published numbers), :mod:`~taccs.results.tables`
(Tables 3 and 4), :mod:`~taccs.results.figures` (Figs. 9-14).
"""
