"""jaxhsv.analysis."""
