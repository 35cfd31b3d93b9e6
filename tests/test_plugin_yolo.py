"""Runs plugins/yolo/tests (genmos-yolo) in the main pytest run (see plugin_shim.py)."""

from plugin_shim import plugin_tests

globals().update(plugin_tests("yolo"))
