"""description subpackage."""
