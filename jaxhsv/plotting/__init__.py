"""jaxhsv.plotting."""
