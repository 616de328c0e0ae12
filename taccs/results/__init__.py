"""Results: the paper's tables and figures from planner runs (formatting and plotting only)."""
