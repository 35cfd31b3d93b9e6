"""Benchmarks behind ``genmos bench``: never run as timed tests."""
