"""Tests of placement.evaluate, one file per module of the package."""
