"""jaxhsv.dynamics."""
