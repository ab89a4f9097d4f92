"""jaxhsv.vehicle."""
