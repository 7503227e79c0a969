"""Surveyless."""
