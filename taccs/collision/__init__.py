"""collision subpackage."""
