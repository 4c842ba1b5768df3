"""Bundled assemblies, installed with the package so that relative paths can fall back on them."""
