"""jaxhsv.data."""
