"""Benchmarks: measured and printed by `ballooncomp bench`, never asserted in tests."""
