"""Exporters to other engines' formats."""
