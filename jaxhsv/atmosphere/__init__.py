"""jaxhsv.atmosphere."""
