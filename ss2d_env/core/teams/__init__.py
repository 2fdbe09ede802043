"""Scripted team behaviours."""
