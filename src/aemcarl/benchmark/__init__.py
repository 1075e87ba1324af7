"""Benchmark harness: suites as data, parallel (local or Ray) episodes, tables, figures, comparisons."""

from aemcarl.benchmark.compare import compare, format_comparison, load_summary
from aemcarl.benchmark.execute import EpisodeLog, play
from aemcarl.benchmark.report import write_report, write_results_page
from aemcarl.benchmark.suite import Cell, Suite, load_suite

__all__ = ["Cell", "EpisodeLog", "Suite", "compare", "format_comparison", "load_suite", "load_summary", "play",
           "write_report", "write_results_page"]
