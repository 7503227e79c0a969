"""Pydantic schemas of the interfaces (JSON API and page forms share them)."""
