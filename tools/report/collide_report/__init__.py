"""Turns collide-lab's benchmark JSON (Google Benchmark's format) into tables, plots and a report."""
