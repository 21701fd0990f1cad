"""Benchmark building blocks: numbers the ``benchmark`` executable prints, never asserts."""
