"""Diagrams, parameter files and the paper's scenarios (YAML), shipped as package data."""
