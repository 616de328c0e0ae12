"""trajectory subpackage."""
