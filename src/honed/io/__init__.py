"""File input/output: CSV tables, X3P and optional instrument formats (no numerics here)."""

from honed.io.tables import Column, read_table, write_table

__all__ = ["Column", "read_table", "write_table"]
