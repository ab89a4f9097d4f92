"""jaxhsv.gas."""
