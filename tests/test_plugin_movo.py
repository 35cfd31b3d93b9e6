"""Runs plugins/movo/tests (genmos-movo) in the main pytest run (see plugin_shim.py)."""

from plugin_shim import plugin_tests

globals().update(plugin_tests("movo"))
