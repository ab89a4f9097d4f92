"""jaxhsv.fitting."""
